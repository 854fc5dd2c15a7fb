"""Small helpers shared by the tests: independent restatements of Eq 2 and a driver."""

import math

import numpy as np

import cslbench
import materials
from integrators import StrutControl


def series_modulus(l, d1, d2, E_a, E_c):
    """Eq 2 in plain floats: E0 = E_c l/(r l_a + l_c), r = E_c/E_a."""
    l_a = 0.5 * (d1 + d2)
    return E_c * l / ((E_c / E_a) * l_a + (l - l_a))


def tiny_lattice_run(**inputs) -> dict:
    """The inputs of a lattice_run of a few seconds (small prism, two Newton steps), for sweeps."""
    return {
        "specimen": "prism",
        "mode": "tension",
        "rate": 1e-3,
        "particles_scale": 0.15,
        "max_strain": 5e-5,
        "snapshots": 0,
        "integrator": "newton",
        "steps": 2,
        **inputs,
    }


def run_strut(law, protocol, length=10.0, d1=6.0, d2=6.0):
    return cslbench.run(cslbench.SingleStrut(length, d1, d2), law, StrutControl(), protocol, progress=False).data


def trapezoid(y, x):
    y, x = np.asarray(y), np.asarray(x)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def char_lengths(E0, p):
    return 2 * E0 * p.G_t / p.sigma_t**2, 2 * p.alpha * E0 * p.G_s / p.sigma_s**2


def rate_factor(rate, l, p):
    """Eq 10 in plain floats."""
    return 1.0 + p.c1 * math.asinh(l * abs(rate) / p.c0)


def assert_clapeyron(out, area):
    """A linear elastic load-stepped run: external work = stored elastic energy = ½ F δ
    (Clapeyron's theorem, F = σ_A × ``area`` at the driven end, δ its displacement), nothing
    dissipated, no kinetic energy."""
    clapeyron = 0.5 * out["sigma_A_MPa"] * area * out["end_displacement_mm"]
    np.testing.assert_allclose(out["external_work_Nmm"], clapeyron, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(out["elastic_energy_Nmm"], clapeyron, rtol=1e-6, atol=1e-12)
    assert np.max(np.abs(out["dissipated_energy_Nmm"])) < 1e-6 * clapeyron.max()
    assert not np.any(out["kinetic_energy_Nmm"]) and not np.any(out["damping_energy_Nmm"])


def strut_chain(areas, length=10.0, diameter=6.0, rate=1e-3, max_strain=1e-2):
    """A chain of struts in series along z (particle 0 held, the last one pulled at ``rate`` ×
    the chain's length, mm/s, to ``max_strain`` × that length), one strut per entry of
    ``areas`` (mm²), each ``length`` mm between particles of ``diameter`` mm.  Only the
    interior particles' z translations are free: each strut is in pure tension, and the
    chain's equilibrium is one force through every strut.  Returns (LatticeSpecimen,
    LatticeProtocol) observing ``load_N`` (the driven end's force) and ``strain_1`` (the
    first strut's strain)."""
    from types import SimpleNamespace

    from cslbench.lattice.build import LatticeData
    from cslbench.protocols.lattice import LatticeProtocol
    from cslbench.specimens import LatticeSpecimen

    n = len(areas)
    p = n + 1
    z = length * np.arange(p)
    positions = np.stack([np.zeros(p), np.zeros(p), z], axis=1)
    ends = np.stack([np.arange(n), np.arange(1, p)], axis=1)
    frames = np.repeat(np.array([[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]]), n, axis=0)
    data = LatticeData(
        shape=SimpleNamespace(size=(length, length, length * n)),
        positions=positions,
        diameters=np.full(p, diameter),
        n_aggregate=p,
        ends=ends,
        length=np.full(n, length),
        area=np.asarray(areas, dtype=float),
        l1=np.full(n, 0.5 * length),
        frames=frames,
        centres=0.5 * (positions[:-1] + positions[1:]),
        mass=np.full(p, 1e-6),
        inertia=np.repeat(1e-6 * np.eye(3)[None], p, axis=0),
        tet_volume=0.0,
        surface_diameter=diameter,
        surface_spacing=length,
        seed=0,
        mix=None,
    )
    held = [(k, d) for k in range(p) for d in range(6) if k in (0, n) or d != 2]
    prescribed = np.array(held)
    velocity = np.where((prescribed[:, 0] == n) & (prescribed[:, 1] == 2), rate * length * n, 0.0)
    none = (np.zeros((0, 2), int), np.zeros(0))
    observations = {
        "load_N": (np.array([[n, 2]]), np.ones(1), *none),
        "strain_1": (*none, np.array([[1, 2]]), np.array([1.0 / length])),
        "end_displacement_mm": (*none, np.array([[n, 2]]), np.ones(1)),
    }
    protocol = LatticeProtocol(prescribed, velocity, max_strain / rate, 0.0, observations, {"kind": "chain"})
    return LatticeSpecimen.from_data(data), protocol


def exponential_softening(p, E0, length, strain):
    """The CSL tensile boundary of Eq 4 in plain NumPy, with its dissipation: (σ (MPa), energy
    dissipated per unit volume by monotonic straining to ``strain`` and elastic unloading,
    MPa).  σ = E0 ε up to ε0 = σ_t/E0, then σ_t exp(−k (ε − ε0)), k = 2E0/(l_t/l − 1)/σ_t,
    l_t = 2 E0 G_t/σ_t²; the dissipation tends to G_t / l at complete separation."""
    l_t = 2 * E0 * p.G_t / p.sigma_t**2
    k = 2 * E0 / (l_t / length - 1) / p.sigma_t
    e0 = p.sigma_t / E0
    strain = np.asarray(strain, dtype=float)
    past = np.maximum(strain - e0, 0.0)
    sigma = np.where(strain <= e0, E0 * strain, p.sigma_t * np.exp(-k * past))
    work = np.where(strain <= e0, 0.5 * E0 * strain**2, 0.5 * p.sigma_t * e0 + p.sigma_t * (1 - np.exp(-k * past)) / k)
    return sigma, work - sigma**2 / (2 * E0)


class WrappedLaw(materials.AbstractMaterial):
    """A law that delegates to ``inner`` all but what a subclass changes in ``update``: the
    tests' stand-ins for laws that fail, or are stiffer than they report."""

    inner: materials.AbstractMaterial

    @property
    def alpha(self):
        return self.inner.alpha

    def init_state(self, struts):
        return self.inner.init_state(struts)

    def elastic_stiffness(self, struts):
        return self.inner.elastic_stiffness(struts)

    def update(self, state, strain, t, dt, struts):
        return self.inner.update(state, strain, t, dt, struts)


def replays_byte_for_byte(entry, out) -> bool:
    """Whether ``cslbench run ENTRY/spec.toml --out OUT`` exits 0 and writes the same
    ``results.csv``, byte for byte, as the run that wrote ``entry`` (a study's cache entry)."""
    from pathlib import Path

    from cslbench.cli import main

    entry, out = Path(entry), Path(out)
    rc = main(["run", str(entry / "spec.toml"), "--out", str(out)])
    return rc == 0 and (out / "results.csv").read_bytes() == (entry / "results.csv").read_bytes()
