"""Loading of a lattice specimen for the dynamic integrators: supports, prescribed
velocities, lumped masses and the observed quantities."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lattice import LatticeData
from .specimens import GAUGE_LENGTH_MM, face_nodes, supports


@dataclass(frozen=True)
class LatticeLoading:
    """What ``integrators.ExplicitDynamics`` reads.

    Attributes:
        mass: (p, 6) lumped masses (t) and the diagonal of the rotational inertia (t·mm²).
        prescribed: (k, 2) (particle, dof) pairs whose velocity is prescribed.
        prescribed_velocity: (k,) their velocities (mm/s), reached after ``ramp``.
        duration: loading time (s); ramp: half-cosine start (s, 0 = sudden).
        observations: name -> (force (j, 2), weights (j,), displacement (j, 2), weights (j,)):
            each recorded value is Σ w f_int + Σ w q.
        description: JSON-ready.
    """

    mass: np.ndarray
    prescribed: np.ndarray
    prescribed_velocity: np.ndarray
    duration: float
    ramp: float
    observations: dict
    description: dict = field(default_factory=dict)
    stop: object = None
    """Optional callable on the recorded rows (dict of lists) that ends the run early."""
    jump: object = None
    """Optional callable on the recorded rows returning a rate factor once (a rate jump)."""
    times: object = None
    """Optional step times (s, increasing from 0 to ``duration``) for ``QuasiStatic``."""
    control: object = None
    """Optional load control ``(observation name, target(t))`` for ``QuasiStatic``: the
    prescribed DOFs move as ``prescribed_velocity`` × u with u solved per step."""

    def describe(self) -> dict:
        return {**self.description, "duration_s": self.duration, "ramp_s": self.ramp}


def post_peak_stop(fraction: float, key: str = "sigma_A_MPa"):
    """A stop criterion: end the run once |rows[key]| has fallen below ``fraction`` of its
    peak on the descending branch (e.g. 0.5: at 50 % of the peak)."""
    if not 0 < fraction < 1:
        raise ValueError(f"fraction = {fraction!r} must lie in (0, 1)")

    def stop(rows) -> bool:
        v = np.abs(np.asarray(rows[key]))
        k = int(np.argmax(v))
        return k < len(v) - 1 and v[-1] < fraction * v[k]

    return stop


def rate_jump(fraction: float, factor: float, key: str = "sigma_A_MPa"):
    """A rate jump on the descending branch: once |rows[key]| has fallen below ``fraction``
    of its peak, the loading rate is multiplied by ``factor`` (e.g. 1000 or 1e-3)."""
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"factor = {factor!r} must be finite and > 0")
    past = post_peak_stop(fraction, key)
    return lambda rows: float(factor) if past(rows) else None


def lumped_mass(data: LatticeData) -> np.ndarray:
    """(p, 6): cell mass on the translations, the cell inertia's diagonal on the rotations."""
    return np.concatenate([np.repeat(data.mass[:, None], 3, axis=1), np.einsum("pii->pi", data.inertia)], axis=1)


def uniaxial(data: LatticeData, strain_rate: float, duration: float, *, axis: int = 2, end: str = "free",
             ramp: float = 0.0, gauge: float = GAUGE_LENGTH_MM, slab: float = 5.0,
             stop_fraction: float | None = None, jump: tuple | None = None) -> LatticeLoading:
    """Face axis = 0 held, the opposite face moved at ``strain_rate``·L (1/s; negative =
    compression), observing σ_A, σ_R (MPa, tension positive) and the gauge strain; with
    ``stop_fraction`` the run ends at that fraction of the peak σ_A on the descending branch;
    ``jump = (fraction, factor)`` multiplies the rate by factor once σ_A has fallen to that
    fraction of its peak (quasi-static integrator only).  Also observed: the driven end's
    displacement ``end_displacement_mm`` (the nominal strain is it over L, rate jumps or not)."""
    if not np.isfinite(strain_rate) or strain_rate == 0:
        raise ValueError(f"strain_rate = {strain_rate!r} 1/s must be finite and non-zero")
    if not duration > 0:
        raise ValueError(f"duration = {duration!r} s must be > 0")
    if ramp < 0 or ramp > duration:
        raise ValueError(f"ramp = {ramp!r} s must lie in [0, duration]")
    prescribed, driven, obs = _uniaxial_supports(data, axis, end, gauge, slab)
    vel = np.where(driven, strain_rate * data.shape.size[axis], 0.0)
    return LatticeLoading(lumped_mass(data), prescribed, vel, float(duration), float(ramp), obs,
                          {"kind": "uniaxial", "axis": axis, "end": end, "strain_rate_per_s": strain_rate,
                           "gauge_mm": gauge, "stop_fraction": stop_fraction,
                           "jump": None if jump is None else {"fraction": jump[0], "factor": jump[1]}},
                          None if stop_fraction is None else post_peak_stop(stop_fraction),
                          None if jump is None else rate_jump(*jump))


def sustained(data: LatticeData, stress_MPa: float, duration: float, *, axis: int = 2, end: str = "free",
              ramp: float = 1.0, start: float = 100.0, per_decade: int = 5, gauge: float = GAUGE_LENGTH_MM,
              slab: float = 5.0) -> LatticeLoading:
    """A creep test: the nominal stress ``stress_MPa`` (negative = compression) applied on
    face axis = max through its rigid platen over ``ramp`` s (linearly) and held to
    ``duration`` s, the opposite face held; step times log-spaced from ``start`` s,
    ``per_decade`` a decade (load-controlled ``integrators.QuasiStatic``).  Observes the same
    σ_A, σ_R, gauge strain and end displacement as ``uniaxial``."""
    if not (np.isfinite(stress_MPa) and stress_MPa != 0):
        raise ValueError(f"stress_MPa = {stress_MPa!r} must be finite and non-zero")
    if not 0 < ramp < start < duration:
        raise ValueError(f"need 0 < ramp < start < duration, got ramp = {ramp!r}, start = {start!r}, "
                         f"duration = {duration!r} s")
    if isinstance(per_decade, bool) or not isinstance(per_decade, int) or per_decade < 1:
        raise ValueError(f"per_decade = {per_decade!r} must be an integer >= 1")
    prescribed, driven, obs = _uniaxial_supports(data, axis, end, gauge, slab)
    n = max(2, int(np.ceil(np.log10(duration / start) * per_decade)) + 1)
    times = np.concatenate([[0.0, ramp], np.logspace(np.log10(start), np.log10(duration), n)])
    sigma, tr = float(stress_MPa), float(ramp)
    target = lambda t: sigma * min(t / tr, 1.0)
    return LatticeLoading(lumped_mass(data), prescribed, driven.astype(float), float(duration), tr, obs,
                          {"kind": "sustained", "axis": axis, "end": end, "stress_MPa": sigma, "ramp_s": tr,
                           "start_s": float(start), "per_decade": per_decade, "gauge_mm": gauge},
                          times=times, control=("sigma_A_MPa", target))


def _uniaxial_supports(data, axis, end, gauge, slab):
    """Prescribed (particle, dof) pairs (face axis = 0 held, its opposite the driven
    platen), the mask of the driven ones, and the observations σ_A, σ_R (MPa, tension
    positive), ``end_displacement_mm`` and ``gauge_strain`` (two slabs ``gauge`` apart)."""
    L = data.shape.size[axis]
    fixed, driven = supports(data, axis, end)
    dofs = np.concatenate([fixed, driven])
    prescribed = np.stack([dofs // 6, dofs % 6], axis=1)
    is_driven = np.concatenate([np.zeros(len(fixed), bool), np.ones(len(driven), bool)])
    area = float(np.prod([data.shape.size[a] for a in range(3) if a != axis]))
    hi, lo = face_nodes(data, axis, "max"), face_nodes(data, axis, "min")
    ax = lambda nodes: np.stack([nodes, np.full(len(nodes), axis)], axis=1)
    x = data.positions[: data.n_aggregate, axis]
    s_lo = np.flatnonzero(np.abs(x - (0.5 * L - 0.5 * gauge)) <= 0.5 * slab)
    s_hi = np.flatnonzero(np.abs(x - (0.5 * L + 0.5 * gauge)) <= 0.5 * slab)
    if not len(s_lo) or not len(s_hi):
        raise ValueError(f"no particle in the gauge slabs of {gauge:g} mm; use a shorter gauge or a thicker slab")
    span = x[s_hi].mean() - x[s_lo].mean()
    none = (np.zeros((0, 2), int), np.zeros(0))
    obs = {
        "sigma_A_MPa": (ax(hi), np.full(len(hi), 1.0 / area), *none),
        "sigma_R_MPa": (ax(lo), np.full(len(lo), -1.0 / area), *none),
        "end_displacement_mm": (*none, ax(hi[:1]), np.ones(1)),
        "gauge_strain": (*none, np.concatenate([ax(s_hi), ax(s_lo)]),
                         np.concatenate([np.full(len(s_hi), 1 / (len(s_hi) * span)),
                                         np.full(len(s_lo), -1 / (len(s_lo) * span))])),
    }
    return prescribed, is_driven, obs
