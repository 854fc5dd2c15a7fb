"""What a target measures on its runs' recorded rows, written once in ``jax.numpy`` so that
its derivative with respect to the free parameters follows from the rows' derivatives by
``jvp`` (the discrete choices, which rows, are taken on the values and held)."""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

ELASTIC_BRANCH = (0.1, 0.4)
"""Rows whose |sigma_A| lies between these fractions of the peak, before it: the elastic
branch the modulus and Poisson's ratio are fitted on (the 40 % chord of ASTM C469)."""
COLUMNS = ("sigma_A_MPa", "gauge_strain", "lateral_strain")
"""The observations a quantity reads."""


@dataclass
class RunRows:
    """One run's rows as a quantity reads them: ``columns`` {name: (rows,)}, their
    derivatives ``tangents`` {name: (rows, p)} (None without), and the specimen's ``area``
    (mm², of the loaded face), ``gauge`` (mm) and ``ligament`` (mm², notched)."""

    columns: dict
    tangents: dict | None
    area: float
    gauge: float
    ligament: float = float("nan")


class _Choices:
    """The discrete choices of a measurement (the peak row, the elastic rows), made on the
    values at the first, concrete, evaluation and replayed in order under ``jvp``."""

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


_choices = _Choices()


def _peak(y):
    """(peak value, fractional row u of the peak, k): the vertex of the parabola through the
    three rows about the largest ``y`` (the row itself at either end)."""
    k = _choices(lambda v: int(np.argmax(v)), y)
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


def _elastic_rows(y):
    lo, hi = ELASTIC_BRANCH
    rows = _choices(_branch, y)
    if rows.size < 3:
        raise ValueError(
            f"only {rows.size} recorded rows on the elastic branch ({lo:g}-{hi:g} of the peak): record more rows "
            "(a smaller record_every, more steps) to fit the modulus"
        )
    return rows


def _slope(x, y):
    x, y = x - jnp.mean(x), y - jnp.mean(y)
    return jnp.sum(x * y) / jnp.sum(x * x)


def _strength(c):
    return _peak(jnp.abs(c["sigma_A_MPa"]))[0]


def _strain_at_peak(c):
    _, u, k = _peak(jnp.abs(c["sigma_A_MPa"]))
    return jnp.abs(_at(c["gauge_strain"], u, k))


def _modulus(c):
    rows = _elastic_rows(jnp.abs(c["sigma_A_MPa"]))
    return _slope(c["gauge_strain"][rows], c["sigma_A_MPa"][rows])


def _poisson(c):
    rows = _elastic_rows(jnp.abs(c["sigma_A_MPa"]))
    return -_slope(c["gauge_strain"][rows], c["lateral_strain"][rows])


def measure(quantity: str, runs: list[RunRows]):
    """(value, derivative (p,) with respect to the log-parameters, or None) of ``quantity``
    (``targets.QUANTITIES``) on ``runs`` (two for ``dif``: at the rate, at the reference)."""
    first = runs[0]

    def notched(c, r):
        load = c["sigma_A_MPa"] * r.area
        if quantity == "notched_peak_load_N":
            return _peak(load)[0]
        opening = c["gauge_strain"] * r.gauge
        return 1e3 * jnp.sum(0.5 * (load[1:] + load[:-1]) * jnp.diff(opening)) / r.ligament

    single = {
        "strength": _strength,
        "modulus": _modulus,
        "poisson": _poisson,
        "strain_at_peak": _strain_at_peak,
    }

    def f(*cols):
        if quantity == "dif":
            return _strength(cols[0]) / _strength(cols[1])
        if quantity in single:
            return single[quantity](cols[0])
        return notched(cols[0], first)

    cols = [{k: jnp.asarray(r.columns[k]) for k in COLUMNS if k in r.columns} for r in runs]
    global _choices
    _choices = _Choices()
    value = float(f(*cols))
    if any(r.tangents is None for r in runs):
        return value, None
    n_p = next(iter(first.tangents.values())).shape[1]
    tang = [{k: jnp.asarray(r.tangents[k]) for k in c} for c, r in zip(cols, runs)]

    def along(i):
        _choices.replay()
        return jax.jvp(f, tuple(cols), tuple({k: v[:, i] for k, v in t.items()} for t in tang))[1]

    return value, np.array([float(along(i)) for i in range(n_p)])
