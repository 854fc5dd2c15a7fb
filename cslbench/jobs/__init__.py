"""The bench's jobs, each a thin composition over ``cslbench.run``: single-strut law
comparisons (``compare``, the main job ``demo``), strut creep (``creep_test``), uniaxial
lattice runs (``lattice_run``), lattice creep (``lattice_creep``) and the replay of a
lattice failure on one strut (``replay_failure``)."""

from .compare import Case as Case
from .compare import demo as demo
from .compare import run_cases as run_cases
from .lattice import lattice_creep as lattice_creep
from .lattice import lattice_run as lattice_run
from .replay import replay_failure as replay_failure
from .strut_creep import creep_test as creep_test
