"""Names and defaults the command line needs before any heavy import (no JAX here): the
loading directions, the strut protocols' defaults, the single strut's geometry and the
bounds of what is physically meaningful to ask for."""

import math

DIRECTIONS = {
    "tension": math.pi / 2,
    "tension-shear": math.pi / 4,
    "shear": 0.0,
    "compression-shear": -math.pi / 4,
    "compression": -math.pi / 2,
}
"""Named coupling angles ω (rad)."""

DEFAULT_ALPHA = 0.25
"""α used to map effective strain to components when none is given (the paper's)."""
DEFAULT_MAX_STRAIN = 5e-3
"""Default end effective strain of monotonic loading: ~8 e-folds of tensile softening
of the default strut with the paper's parameters, well past every peak."""
DEFAULT_STRAIN_STEP = 2e-6
"""Default effective strain increment per step: ~30 steps to the tensile peak."""

DEFAULT_LENGTH_MM = 10.0
"""Default strut length, mm: a typical centre distance of the 4-16 mm Dilger aggregate."""
DEFAULT_DIAMETER_MM = 6.0
"""Default particle diameter, mm (both ends): l_a = 6 mm, l_c = 4 mm at the default length."""

SECONDS_PER_DAY = 86400.0

MAX_RATE_PER_S = 1e4
"""Largest strain rate a run accepts, 1/s: beyond the paper's range (10/s) by three decades,
past which the explicit step would need billions of steps and the strut law's rate factor
leaves any measured range."""
MAX_STRAIN = 1.0
"""Largest end strain a run accepts (-): a strut or specimen strained beyond 100 % is outside
the small-strain kinematics of the model."""
MIN_ROWS = 10
"""Fewest rows a lattice run may record: a peak or a curve read from fewer is not one
(``--record-every`` that leaves fewer is refused before the run)."""
MAX_STRUT_STEPS = 10**6
"""Most steps a strut run may take (one row each: about 200 MB of table); ``--strain-step`` or
``--steps-per-segment`` that asks for more is refused before the run."""
MAX_LOAD_STEPS = 10**5
"""Most load steps (``--steps`` × ``--refine``) a load-stepped lattice run may take: each is one or
more sparse solves, so 10⁵ is days on a CPU for the smallest prisms."""
MAX_REFINE = 1000
"""Largest ``--refine`` K on the command line: K multiplies every run's steps, and a convergence
study halves and quarters the resolution; 1000 × a default run's steps is past the bounds above
(the command says so before the run) or hours for a strut."""
REFINE_WHY = "it multiplies the run's steps"
"""Why ``MAX_REFINE`` bounds ``--refine``, in its error message."""
MAX_SNAPSHOTS = 1000
"""Most VTK snapshots a lattice run may write (a file each)."""
MAX_SEED = 2**63 - 1
"""Largest placement seed: a run writes its seed into ``spec.toml``, and TOML's integers are
signed 64-bit (a larger one is a file that other TOML readers refuse)."""
SEED_WHY = "spec.toml holds it, and TOML's integers are 64-bit"
"""Why ``MAX_SEED`` bounds a seed, in its error message."""
MAX_PER_DECADE = 10**4
"""Most time steps per decade of a creep run (one row each)."""
CREEP_FIRST_HELD_DAYS = 1e-6
"""First recorded time after loading of a strut's creep and relaxation runs, days: a run must
hold its load longer (``--duration-days``)."""
MAX_STUDY_RUNS = 1000
"""Most lattice runs a study may ask for (``--rates`` × ``--seeds``): each is seconds to hours, so
more is a typo, not a study; a cluster's user splits a larger sweep into studies."""
MAX_WORKERS = 256
"""Most workers of a local Dask cluster (``--workers``): each a process with its own JAX, so more
than a machine's cores is a typo; a bigger sweep goes to a running scheduler (``--scheduler``)."""
WORKERS_WHY = "each worker is a process of its own"
"""Why ``MAX_WORKERS`` bounds the workers, in their error message."""
MAX_FIT_ITERATIONS = 1000
"""Most evaluations of the targets a calibration may ask for (``--max-iter``): each is one or more
lattice runs, and a fit that has not met its targets in 1000 will not."""
EXIT_BAD_INPUT = 2
EXIT_PHYSICS = 3
EXIT_INTERRUPTED = 130
"""Exit codes: bad input; the physics refuses or the run cannot go on; interrupted (SIGINT,
SIGTERM) with the rows so far written."""

WORK_OF_FRACTURE_END = 0.01
"""A notched run for its work of fracture goes on until the load has fallen to this fraction of
its peak (``studies.notched``, the calibration's ``work_of_fracture_N_per_m``): the complete
separation, as the paper's 47.46 N/m is measured to it."""
NOTCHED_MAX_STRAIN = 1e-2
"""End nominal strain of a notched run for its work of fracture; where the run reaches it above
``WORK_OF_FRACTURE_END`` of its peak, the tail beyond is extrapolated
(``studies.notched.fracture_energy``)."""

LATTICE_CREEP_RAMP_S = 1.0
"""Loading ramp of a lattice creep test, s (linear)."""
LATTICE_CREEP_FIRST_HELD_S = 100.0
"""First log-spaced time after loading of a lattice creep test, s: the creep coefficient's
reference time (the ramp's effect on the compliance there is of order ramp / this = 1 %)."""
SPEC_KINDS = ("lattice", "strut", "compare", "creep", "lattice-creep")
"""The ``[test] kind`` of a spec file (``spec.files.KINDS`` maps each to its spec class)."""
