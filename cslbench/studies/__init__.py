"""The paper's studies, each one command: DIF vs strain rate (``dif``), the notched
specimen's rate effect and rate jumps (``notched``), and lattice creep under sustained
compression against B3 (``creep``)."""

from .creep import creep_study
from .dif import dif_study
from .notched import notched_study

__all__ = ["creep_study", "dif_study", "notched_study"]
