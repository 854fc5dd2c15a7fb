"""The load-stepped relaxation of benchmarks/stepped_relaxation.py finds the static
equilibrium: on an elastic bar it reproduces the sparse linear solve."""

import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import scipy.sparse.linalg as spla

import materials
from cslbench.lattice.loading import uniaxial
from integrators.explicit import stable_time_step
from integrators.relaxation import loading_frequency

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import stepped_relaxation  # noqa: E402


def test_stepped_relaxation_reaches_the_linear_solution(bar):
    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    load = uniaxial(data, 0.2, 1e-4 / 0.2, gauge=60.0)
    mass = np.asarray(load.mass, dtype=float)
    p = mass.shape[0]
    presc = np.asarray(load.prescribed)
    free = stepped_relaxation.free_mask(load)
    q0 = np.zeros((p, 6))
    q0[presc[:, 0], presc[:, 1]] = np.asarray(load.prescribed_velocity) * float(load.duration)
    dt = 0.8 * stable_time_step(spec, law, mass)
    q, f, _, it, r = stepped_relaxation.relax_step(
        law, spec, law.init_state(spec.struts), jnp.asarray(q0), jnp.asarray(load.duration),
        jnp.asarray(float(load.duration)), jnp.asarray(free), jnp.asarray(mass), dt,
        2.0 * loading_frequency(spec, law, load), 1e-9, 200_000)
    assert float(r) <= 1e-9 and 0 < int(it) < 200_000
    # independent truth: K_ff q_f = −K_fp q_p with the law's elastic stiffness
    K = spec.stiffness_matrix(np.asarray(law.elastic_stiffness(spec.struts))).tocsc()
    fd, pd = np.flatnonzero(free.ravel()), np.flatnonzero(~free.ravel())
    exact = q0.ravel().copy()
    exact[fd] = spla.spsolve(K[fd][:, fd], -(K[fd][:, pd] @ exact[pd]))
    got = np.asarray(q).ravel()
    assert np.max(np.abs(got - exact)) < 1e-5 * np.max(np.abs(exact))
