"""The parameters a calibration may free, and the check of a user's list, without JAX (the
command line checks ``--free`` before it loads anything heavy)."""

from __future__ import annotations

FREEABLE = tuple(
    f"csl.{name}"
    for name in (
        "alpha", "E_a", "E_c", "sigma_t", "G_t", "sigma_s", "G_s", "sigma_c", "mu", "beta", "kc_over_ec", "c0", "c1"
    )
)  # fmt: skip
"""``section.field`` names a calibration can free: every ``[csl]`` field that is a pytree leaf
(``csl.long_strut_margin`` is static: it picks a code path, it is not a value to fit; a test
checks this list against ``materials.CSLParameters``)."""


def check_free(names) -> tuple[str, ...]:
    """``names`` (a sequence or a comma-separated string) as a tuple, each checked against
    ``FREEABLE``; ``ValueError`` names the offending entry and the valid ones."""
    given = names
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = tuple(names)
    if not names:
        raise ValueError(f"free = {given!r} names no parameter; choose from {list(FREEABLE)}")
    for n in names:
        if n not in FREEABLE:
            hint = f" (did you mean 'csl.{n}'?)" if f"csl.{n}" in FREEABLE else ""
            raise ValueError(f"free parameter {n!r} is not one a calibration can free{hint}; valid: {list(FREEABLE)}")
    if len(set(names)) != len(names):
        raise ValueError(f"free = {list(names)} names a parameter twice")
    return names
