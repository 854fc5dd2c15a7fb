"""What a target measures on its runs' recorded rows, written once in ``jax.numpy`` so that
its derivative with respect to the free parameters follows from the rows' derivatives by
``jvp`` (the discrete choices, which rows, are taken on the values and held)."""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

import materials  # noqa: F401  (float64 everywhere: importing materials switches JAX to x64)

ELASTIC_BRANCH = (0.1, 0.4)
"""Rows whose |sigma_A| lies between these fractions of the peak, before it: the elastic
branch the modulus and Poisson's ratio are fitted on (the 40 % chord of ASTM C469)."""
COLUMNS = ("sigma_A_MPa", "gauge_strain", "lateral_strain")
"""The observations a quantity reads."""


@dataclass
class RunRows:
    """One run's rows as a quantity reads them: ``columns`` {name: (rows,)}, their
    derivatives ``tangents`` {name: (rows, p)} (None without), and the specimen's ``area``
    (mm², of the loaded face), ``gauge`` (mm) and ``ligament`` (mm², the section a crack separates).  For a
    load-stepped run, ``residual_ratio`` (rows,) of its accepted steps and the ``rtol`` they
    were solved to (None for dynamic relaxation and explicit runs): what
    ``derivative_caveat`` reads."""

    columns: dict
    tangents: dict | None
    area: float
    gauge: float
    ligament: float = float("nan")
    residual_ratio: np.ndarray | None = None
    rtol: float | None = None

    @classmethod
    def from_result(cls, res, area: float = 1.0, gauge: float = 1.0, ligament: float = float("nan")) -> RunRows:
        """The rows of a ``lattice_run`` result: its ``COLUMNS``, their tangents, and for a
        load-stepped run (the kind whose integrator has an ``rtol``) the residual ratios and
        the ``rtol`` its integrator solved to."""
        stepped = "rtol" in res.meta["integrator"]
        return cls(
            {k: res.data[k].to_numpy() for k in COLUMNS},
            res.tangents,
            area,
            gauge,
            ligament,
            res.data["residual_ratio"].to_numpy() if stepped else None,
            float(res.meta["integrator"]["rtol"]) if stepped else None,
        )


class _Choices:
    """The discrete choices of one measurement (the peak row, the elastic rows), made on the
    values at its first, concrete, evaluation and replayed in the same order when the
    measurement is traced for its ``jvp``."""

    def __init__(self):
        self.made, self.at = [], None

    def __call__(self, choose, y):
        if self.at is None:
            self.made.append(choose(np.asarray(y)))
            return self.made[-1]
        self.at += 1
        return self.made[self.at - 1]

    def replay(self):
        self.at = 0


def _peak(ch, y):
    """(peak value, fractional row u of the peak, k): the vertex of the parabola through the
    three rows about the largest ``y`` (the row itself at either end)."""
    k = ch(lambda v: int(np.argmax(v)), y)
    if k == 0 or k == y.shape[0] - 1:
        return y[k], 0.0, k
    a, b, c = y[k - 1], y[k], y[k + 1]
    curv = a - 2.0 * b + c
    u = jnp.where(curv < 0, 0.5 * (a - c) / jnp.where(curv < 0, curv, -1.0), 0.0)
    return b - 0.25 * (a - c) * u, u, k


def _at(x, u, k):
    """``x`` at the fractional row k + u (the quadratic through rows k − 1, k, k + 1)."""
    if k == 0 or k == x.shape[0] - 1:
        return x[k]
    return x[k] + 0.5 * u * (x[k + 1] - x[k - 1]) + 0.5 * u**2 * (x[k + 1] - 2.0 * x[k] + x[k - 1])


def _branch(yv):
    k = int(np.argmax(yv))
    lo, hi = ELASTIC_BRANCH
    return np.flatnonzero((yv >= lo * yv[k]) & (yv <= hi * yv[k]) & (np.arange(yv.size) < k))


def _elastic_rows(ch, y):
    lo, hi = ELASTIC_BRANCH
    rows = ch(_branch, y)
    if rows.size < 3:
        raise ValueError(
            f"only {rows.size} recorded rows on the elastic branch ({lo:g}-{hi:g} of the peak): record more rows "
            "(a smaller record_every, more steps) to fit the modulus"
        )
    return rows


def _slope(x, y):
    x, y = x - jnp.mean(x), y - jnp.mean(y)
    return jnp.sum(x * y) / jnp.sum(x * x)


def _strength(ch, c):
    return _peak(ch, jnp.abs(c["sigma_A_MPa"]))[0]


def _strain_at_peak(ch, c):
    _, u, k = _peak(ch, jnp.abs(c["sigma_A_MPa"]))
    return jnp.abs(_at(c["gauge_strain"], u, k))


def _modulus(ch, c):
    rows = _elastic_rows(ch, jnp.abs(c["sigma_A_MPa"]))
    return _slope(c["gauge_strain"][rows], c["sigma_A_MPa"][rows])


def _poisson(ch, c):
    rows = _elastic_rows(ch, jnp.abs(c["sigma_A_MPa"]))
    return -_slope(c["gauge_strain"][rows], c["lateral_strain"][rows])


_SINGLE = {"strength": _strength, "modulus": _modulus, "poisson": _poisson, "strain_at_peak": _strain_at_peak}
"""The quantities of one prism run."""


ELASTIC_QUANTITIES = ("modulus", "poisson")
"""Quantities of the elastic branch, before the struts crack: their forward-mode derivative is
that of the response through every integrator (tested against central differences)."""
CONVERGED = 2.0
"""A step counts as converged when its ``residual_ratio`` is at most this many times the
``rtol`` it was solved to (the test is ``r <= rtol * reaction + 1e-9 N``, so a converged step
can sit a little above ``rtol``)."""


def derivative_caveat(quantity: str, runs: list[RunRows]) -> str | None:
    """None where the forward-mode derivative of ``quantity`` on ``runs`` is the derivative of
    the response; else why not, in words for the report.

    The derivative of a load-stepped run is exact for every converged step (direct
    differentiation of its equilibrium).  A step accepted above its ``rtol`` is where struts
    chatter or the lattice snaps back to another equilibrium: there, and for every row after
    it, the derivative is that of a nearby equilibrium, not of the path.  So a peak quantity's
    derivative holds when every step up to the row after the peak converged; the work of
    fracture's, when every step did.  Through dynamic relaxation and explicit dynamics the
    tangent of the damped pseudo-dynamics grows without bound once struts crack, so only the
    elastic-branch quantities hold there."""
    if quantity in ELASTIC_QUANTITIES:
        return None
    for r in runs:
        if r.rtol is None or r.residual_ratio is None:
            return "not load-stepped: dynamic relaxation's tangents do not hold once struts crack"
        y = np.abs(np.asarray(r.columns["sigma_A_MPa"]))
        last = y.size if quantity == "work_of_fracture_N_per_m" else min(int(np.argmax(y)) + 2, y.size)
        ratio = np.asarray(r.residual_ratio)[:last]
        bad = np.flatnonzero(ratio > CONVERGED * r.rtol)
        if bad.size:
            return (
                f"step {int(bad[0])} accepted at residual ratio {ratio[bad[0]]:.2g} > rtol {r.rtol:g} "
                "(chattering struts or a snap-back) before the measured rows end"
            )
    return None


def measure(quantity: str, runs: list[RunRows]):
    """(value, derivative (p,) with respect to the log-parameters, or None) of ``quantity``
    (``targets.QUANTITIES``) on ``runs`` (two for ``dif``: at the rate, at the reference)."""
    first = runs[0]
    ch = _Choices()

    def f(*cols):
        if quantity == "dif":
            return _strength(ch, cols[0]) / _strength(ch, cols[1])
        if quantity in _SINGLE:
            return _SINGLE[quantity](ch, cols[0])
        load = cols[0]["sigma_A_MPa"] * first.area
        if quantity == "notched_peak_load_N":
            return _peak(ch, load)[0]
        opening = cols[0]["gauge_strain"] * first.gauge
        return 1e3 * jnp.sum(0.5 * (load[1:] + load[:-1]) * jnp.diff(opening)) / first.ligament

    cols = [{k: jnp.asarray(r.columns[k]) for k in COLUMNS if k in r.columns} for r in runs]
    value = float(f(*cols))
    if any(r.tangents is None for r in runs):
        return value, None
    tang = [{k: jnp.asarray(r.tangents[k]) for k in c} for c, r in zip(cols, runs)]

    def along(*directions):
        ch.replay()
        return jax.jvp(f, tuple(cols), directions)[1]

    # every parameter's direction at once: the tangents' parameter axis (1) mapped
    return value, np.asarray(jax.vmap(along, in_axes=1)(*tang))
