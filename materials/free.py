"""The values of named parameters (``section.field``) in a ``ParameterSet``, the set with new
values, and a law's derivative with respect to their logarithms: what a calibration frees and a
derivative run differentiates."""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np

from .parameters import CSLParameters, MSParameters, ParameterSet


def _split(name: str) -> tuple[str, str]:
    section, _, field = name.partition(".")
    return section, field


def _value(ps: ParameterSet, name: str):
    section, field = _split(name)
    table = ps.section(section)
    return table[field] if isinstance(table, dict) else getattr(table, field)


def values(ps: ParameterSet, names) -> np.ndarray:
    """The current values of the free parameters ``names`` (``section.field``, a sequence) in ``ps``."""
    if isinstance(names, str):
        raise TypeError(f"names = {names!r} must be a sequence of section.field names, not a string")
    return np.array([float(_value(ps, n)) for n in names])


_MODULES = {"csl": CSLParameters, "ms": MSParameters}
"""The tables held as validated parameter modules; any other is a plugin law's dict."""


def with_values(ps: ParameterSet, names, new) -> ParameterSet:
    """``ps`` with the free parameters ``names`` set to ``new`` (floats, or JAX values inside a
    transformation; the range checks of ``CSLParameters`` and ``MSParameters`` apply to concrete
    values, a plugin table's are its law's).  Any section: ``csl``, ``ms``, a plugin's table."""
    names, new = list(names), list(new)
    if len(names) != len(new) or len(set(names)) != len(names):
        raise ValueError(f"with_values: {len(new)} value(s) for the names {names}: one value per name, each name once")
    by_section: dict[str, dict] = {}
    for n, v in zip(names, new):
        section, field = _split(n)
        by_section.setdefault(section, {})[field] = v
    replaced, extra = {}, dict(ps.extra)
    for section, fields in by_section.items():
        table = ps.section(section)
        if section not in _MODULES:
            extra[section] = {**table, **fields}
            continue
        concrete = all(not isinstance(v, jax.core.Tracer) for v in fields.values())
        if concrete:
            current = {f.name: getattr(table, f.name) for f in dataclasses.fields(_MODULES[section])}
            replaced[section] = _MODULES[section](**{**current, **{k: float(v) for k, v in fields.items()}})
        else:
            replaced[section] = eqx.tree_at(lambda c: [getattr(c, k) for k in fields], table, list(fields.values()))
    return dataclasses.replace(ps, **replaced, extra=extra)


def as_traced(tree):
    """Python floats in a pytree (law parameters) as 0-d float64 arrays, so that jit
    traces them instead of recompiling for every new value."""
    return jtu.tree_map(lambda x: jnp.asarray(x, dtype=jnp.float64) if isinstance(x, float) else x, tree)


def law_tangents(build, ps: ParameterSet, names):
    """d law / d log p for the free parameters ``names``: ``build(parameter_set)`` makes the
    law; returned is the law's pytree (as the integrators trace it, floats as arrays) with a
    leading axis p on its inexact leaves, the derivative along each log-parameter (None on the
    other leaves).  ``ValueError`` when the law's builder cannot be differentiated (it reads
    a parameter with NumPy)."""
    log0 = jnp.log(jnp.asarray(values(ps, names)))

    def make(log_p):
        return as_traced(build(with_values(ps, names, list(jnp.exp(log_p)))))

    def along(e):
        return eqx.filter_jvp(make, (log0,), (e,))[1]

    try:
        return jax.vmap(along)(jnp.eye(len(names)))
    except (jax.errors.ConcretizationTypeError, jax.errors.TracerArrayConversionError) as err:
        raise ValueError(
            f"the law cannot be differentiated with respect to {list(names)} (its builder reads them "
            f"as concrete numbers: {type(err).__name__}); use method = 'nelder-mead'"
        ) from None
