"""The paper's studies, each one command: DIF vs strain rate (``dif``)."""

from .dif import dif_study

__all__ = ["dif_study"]
