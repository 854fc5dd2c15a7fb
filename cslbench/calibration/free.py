"""The free parameters' values in a ``ParameterSet``, a set with new values, and the
derivative of a law with respect to their logarithms."""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from materials.parameters import CSLParameters, ParameterSet


def values(ps: ParameterSet, names) -> np.ndarray:
    """The current values of the free parameters ``names`` in ``ps``."""
    return np.array([float(getattr(ps.csl, n.split(".", 1)[1])) for n in names])


def with_values(ps: ParameterSet, names, new) -> ParameterSet:
    """``ps`` with the free parameters ``names`` set to ``new`` (floats, or JAX values inside a
    transformation; the range checks of ``CSLParameters`` apply to concrete values)."""
    fields = {n.split(".", 1)[1]: v for n, v in zip(names, new)}
    concrete = all(not isinstance(v, jax.core.Tracer) for v in fields.values())
    if concrete:
        current = {f.name: getattr(ps.csl, f.name) for f in dataclasses.fields(CSLParameters)}
        csl = CSLParameters(**{**current, **{k: float(v) for k, v in fields.items()}})
    else:
        csl = eqx.tree_at(lambda c: [getattr(c, k) for k in fields], ps.csl, list(fields.values()))
    return dataclasses.replace(ps, csl=csl)


def law_tangents(build, ps: ParameterSet, names):
    """d law / d log p for the free parameters ``names``: ``build(parameter_set)`` makes the
    law; returned is the law's pytree (as the integrators trace it, floats as arrays) with a
    leading axis p on its inexact leaves, the derivative along each log-parameter (None on the
    other leaves).  ``ValueError`` when the law's builder cannot be differentiated (it reads
    a parameter with NumPy)."""
    from integrators.strut_control import as_traced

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
