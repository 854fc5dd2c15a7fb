"""The parameters a test may differentiate and a calibration may free, and the check of a
user's list: every parameter a
registered law declares (``materials.Parameter``, ``AbstractMaterial.parameter_declarations``)
that is a value, not a code path (``static``), named ``section.field``: ``csl.*``, ``ms.*`` and
a plugin law's own table alike."""

from __future__ import annotations


def freeable(declared=None) -> tuple[str, ...]:
    """The ``section.field`` names a calibration can free among ``declared`` ({name:
    ``materials.Parameter``}; default: every loadable registered law's,
    ``registry.declared_parameters``)."""
    if declared is None:
        from .. import registry

        declared = registry.declared_parameters()
    return tuple(n for n, p in declared.items() if not p.static)


def check_free_syntax(names, name: str = "free") -> tuple[str, ...]:
    """``names`` (a sequence or a comma-separated string) as a tuple of ``section.field``
    names, none twice (what the command line checks before JAX loads); ``name`` is the
    argument's in the messages (``differentiate`` for a lattice test's)."""
    given = names
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    if not isinstance(names, (list, tuple)):
        raise ValueError(f"{name} = {given!r} must be parameter names (a list, or comma-separated), e.g. csl.G_s")
    names = tuple(names)
    odd = [n for n in names if not isinstance(n, str)]
    if odd:
        raise ValueError(f"{name} = {given!r}: {odd[0]!r} is not a parameter's name (section.field, a string)")
    if not names:
        raise ValueError(f"{name} = {given!r} names no parameter; give section.field names, e.g. csl.G_s,ms.q2")
    if len(set(names)) != len(names):
        raise ValueError(f"{name} = {list(names)} names a parameter twice")
    return names


def check_free(names, declared=None, name: str = "free") -> tuple[str, ...]:
    """``names`` checked against the declared parameters (``freeable``); ``ValueError`` names
    the argument (``name``), the offending entry and the valid fields of its table (or the tables)."""
    names = check_free_syntax(names, name)
    valid = freeable(declared)
    sections = sorted({v.partition(".")[0] for v in valid})
    for n in names:
        if n in valid:
            continue
        section, _, field = n.rpartition(".")
        if not section:
            close = [v for v in valid if v.endswith(f".{field}")]
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"{name} = {n!r} is not a free-able parameter{hint}; name it section.field")
        if section not in sections:
            raise ValueError(f"{name} = {n!r}: no law declares a table [{section}]; the tables: {sections}")
        own = [v for v in valid if v.startswith(f"{section}.")]
        raise ValueError(
            f"{name} = {n!r} is not a free-able parameter (undeclared, or static: it picks a code path); "
            f"the free-able fields of [{section}]: {own}"
        )
    return names


def __getattr__(name):
    if name == "FREEABLE":  # every built-in and plugin law's, read from their declarations
        return freeable()
    raise AttributeError(name)
