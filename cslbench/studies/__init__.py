"""The paper's studies, each one command: DIF vs strain rate (``dif``) and the notched
specimen's rate effect and rate jumps (``notched``)."""

from .dif import dif_study
from .notched import notched_study

__all__ = ["dif_study", "notched_study"]
