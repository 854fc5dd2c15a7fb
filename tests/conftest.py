import os
import shutil
import tempfile

# One JAX compilation cache for this test session's processes, set before JAX is imported:
# the command-line tests start many `cslbench` processes that compile the same jitted loops,
# and each of them (and each xdist worker) loads what the first compiled. The controller
# makes it; the workers and the commands they start inherit it.
if "CSLBENCH_TEST_JAX_CACHE" not in os.environ:
    os.environ["CSLBENCH_TEST_JAX_CACHE"] = tempfile.mkdtemp(prefix="cslbench-tests-jax-cache-")
    _OWN_CACHE = True
else:
    _OWN_CACHE = False
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", os.environ["CSLBENCH_TEST_JAX_CACHE"])
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "-1")
# Compiling, not running, is most of this suite's time: XLA's CPU backend without its LLVM
# optimisation passes compiles the lattice loops in about half the time and runs these small
# cases as fast (measured: 46 s -> 20 s for a 3-block explicit loop, its 196 steps 4.0 s either
# way). The same semantics, IEEE float64 throughout; a user's own XLA_FLAGS are kept.
os.environ.setdefault("XLA_FLAGS", "--xla_backend_optimization_level=0")

import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

import materials  # noqa: E402


def pytest_unconfigure(config):
    if _OWN_CACHE and not hasattr(config, "workerinput"):
        shutil.rmtree(os.environ["CSLBENCH_TEST_JAX_CACHE"], ignore_errors=True)


# CI profile: derandomised, bounded, no deadline (the machine is shared and jit
# compiles on first use).  Select another with HYPOTHESIS_PROFILE=dev.
settings.register_profile(
    "ci",
    derandomize=True,
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile("dev", max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def paper():
    """The paper's parameter set."""
    return materials.load_parameters()


@pytest.fixture(scope="session")
def bar():
    """A 30 x 30 x 120 mm bar of the Dilger mix (≈ 700 particles): the lattice-dynamics
    tests' specimen.  Returns (LatticeData, LatticeSpecimen)."""
    from cslbench.lattice import MixDesign, Shape, build_lattice
    from cslbench.specimens import LatticeSpecimen

    data = build_lattice(Shape((30.0, 30.0, 120.0)), MixDesign.from_toml(), seed=1)
    return data, LatticeSpecimen.from_data(data)
