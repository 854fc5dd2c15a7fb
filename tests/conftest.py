import os

import pytest
from hypothesis import HealthCheck, settings

import materials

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
