"""Where the CSL law accepts its parameters on a given lattice, as bounds on the free ones.

Without a long-strut margin (``csl.long_strut_margin`` = 0, the printed law), a strut at least
as long as l_t = 2 E0 G_t/σ_t² or l_s = 2 α E0 G_s/σ_s² would snap back as it softens, and the
law refuses the lattice (``materials.csl.check_no_snapback``).  So on a lattice whose struts have
lengths l and moduli E0 = l/(l_a/E_a + l_c/E_c), every strut needs

    G_t/σ_t² > q_t = max l/(2 E0)        and        G_s/σ_s² > q_s = max l/(2 α E0).

A fit keeps to this region instead of running points the law refuses: before the first run,
the bounds of the free parameters among G_t, σ_t (and G_s, σ_s) are tightened so that every
point of their box is admissible.  E0 and α are taken at their least favourable values in the
box (E_a, E_c and α at their lower bounds where they are free), so the box is admissible
whatever they become.  Where a bound is tightened, the fit names it when it ends there, with
the option that lifts it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from materials.base import elastic_modulus
from materials.free import values

SAFETY = 1.001
"""Each condition is kept with this factor (l ≤ l_c/1.001): the law refuses l ≥ l_c, and a
bound on the limit itself would put the optimum on a refused point by round-off."""
LIFT = (
    "--set csl.long_strut_margin=0.99 (the law then reduces the strength of struts beyond the limit, as LDPM codes do)"
)
"""What lifts an admissibility bound."""


@dataclass(frozen=True)
class AdmissibleBound:
    """A bound the law's admissibility set: ``name`` at its ``side`` ("lower"/"upper") bound
    ``value``, from ``condition`` on the longest strut of the lattice."""

    name: str
    side: str
    value: float
    condition: str

    def sentence(self) -> str:
        return f"{self.name} at its {self.side} bound {self.value:.4g}, where {self.condition}; {LIFT} lifts it"


def _value(name, ps, free, lower, upper, least):
    """A parameter's start value, or where it is free its bound (``least``: lower)."""
    if name in free:
        i = free.index(name)
        return math.exp(lower[i] if least else upper[i])
    return float(values(ps, [name])[0])


def admissible_box(free, lower, upper, ps, lattices) -> tuple[np.ndarray, np.ndarray, list[AdmissibleBound]]:
    """``(lower, upper, bounds)``: the log-bounds ``lower``, ``upper`` of the parameters ``free``
    tightened so that every point of the box is admissible on each ``StrutGeometry`` in
    ``lattices``, and the bounds that were tightened.  Unchanged where the set has a long-strut
    margin.  ``ValueError`` (naming the parameters and the option that lifts it) where no point
    of the box, or not the start, is admissible."""
    lower, upper = np.array(lower, float), np.array(upper, float)
    if ps.csl.long_strut_margin > 0 or not lattices:
        return lower, upper, []
    free = list(free)
    e_a = _value("csl.E_a", ps, free, lower, upper, least=True)
    e_c = _value("csl.E_c", ps, free, lower, upper, least=True)
    alpha = _value("csl.alpha", ps, free, lower, upper, least=True)
    ratio = max(float(np.max(np.asarray(s.l) / (2.0 * np.asarray(elastic_modulus(s, e_a, e_c))))) for s in lattices)
    longest = max(float(np.max(np.asarray(s.l))) for s in lattices)
    found = []
    for g_name, s_name, q, what in (
        ("csl.G_t", "csl.sigma_t", ratio * SAFETY, "l_t = 2 E0 G_t/σ_t²"),
        ("csl.G_s", "csl.sigma_s", ratio * SAFETY / alpha, "l_s = 2 α E0 G_s/σ_s²"),
    ):
        g_free, s_free = g_name in free, s_name in free
        condition = f"the longest strut ({longest:.3g} mm) reaches {what}"
        g0 = float(getattr(ps.csl, g_name.split(".")[1]))
        s0 = float(getattr(ps.csl, s_name.split(".")[1]))
        if not (g_free or s_free):
            continue  # nothing free in this condition: the start set's own runs say if it holds
        # the least favourable corner: the smallest G, the largest σ
        g_lo = math.exp(lower[free.index(g_name)]) if g_free else g0
        s_hi = math.exp(upper[free.index(s_name)]) if s_free else s0
        if g_lo / s_hi**2 >= q:
            continue
        if s_free and math.sqrt(g_lo / q) > s0 * (1 + 1e-12):  # lower σ's upper bound first
            i = free.index(s_name)
            upper[i] = math.log(math.sqrt(g_lo / q))
            found.append(AdmissibleBound(s_name, "upper", math.sqrt(g_lo / q), condition))
        elif g_free and q * s_hi**2 < g0 * (1 - 1e-12):
            i = free.index(g_name)
            lower[i] = math.log(q * s_hi**2)
            found.append(AdmissibleBound(g_name, "lower", q * s_hi**2, condition))
        elif g_free and s_free and g0 / s0**2 >= q:  # both, through the start: σ no higher, G no lower than it allows
            upper[free.index(s_name)] = math.log(s0)
            lower[free.index(g_name)] = math.log(q * s0**2)
            found += [
                AdmissibleBound(s_name, "upper", s0, condition),
                AdmissibleBound(g_name, "lower", q * s0**2, condition),
            ]
        else:
            names = " and ".join(n for n, f in ((g_name, g_free), (s_name, s_free)) if f)
            raise ValueError(
                f"the start set is outside the law's admissible region on this lattice: {condition} "
                f"({g_name.split('.')[1]}/{s_name.split('.')[1]}² = {g0 / s0**2:.4g} must exceed {q:.4g} with "
                f"{names} free); give {LIFT}"
            )
    return lower, upper, found
