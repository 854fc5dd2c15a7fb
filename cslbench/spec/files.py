"""``spec.toml``: a test as a file.  Every run writes one beside its ``results.csv``;
``cslbench run SPEC --out DIR`` runs it again.  The parameter set travels whole (every value
as run, under ``[parameters.csl]``, ``[parameters.ms]``, …), so the file does not depend on
a parameter file that may change later."""

from __future__ import annotations

import dataclasses

import materials
from materials.files import read_text, toml_table, toml_value

from .. import cli_checks, registry
from .creep import CreepTest, LatticeCreepTest
from .lattice import LatticeTest
from .strut import CompareTest, StrutTest

KINDS = {
    "lattice": LatticeTest,
    "strut": StrutTest,
    "compare": CompareTest,
    "creep": CreepTest,
    "lattice-creep": LatticeCreepTest,
}
"""``[test] kind`` (``constants.SPEC_KINDS``) → the spec class it names."""
HEADER = "# A cslbench test spec: `cslbench run THIS_FILE --out DIR` runs it again.\n"


def spec_text(test) -> str:
    """The TOML text of ``test`` (a spec of ``KINDS``): ``[test]`` with its kind and fields
    (None left out), then ``[parameters]`` with the set's label and its tables.  The same test
    gives the same text: it is the test's canonical form, the studies' cache key."""
    kind = next(k for k, cls in KINDS.items() if isinstance(test, cls))
    ps = test.parameters
    lines = [HEADER.rstrip(), *toml_table("test", {"kind": kind, **test.fields()})]
    lines += ["", "[parameters]", f"source = {toml_value(ps.source)}", f"E_c_source = {toml_value(ps.E_c_source)}"]
    for name, table in materials.parameter_tables(ps).items():
        lines += ["", *toml_table(f"parameters.{name}", table)]
    return "\n".join(lines) + "\n"


def load_spec(path, *, option: str = "spec"):
    """The test that the spec file ``path`` describes, checked as when it was built
    (``ValueError`` naming the file and the field)."""
    return spec_from_text(read_text(path, option, "test spec"), f"{option} = {str(path)!r}", str(path))


def spec_from_text(text: str, where: str = "spec", source: str = "spec") -> object:
    """The test of a spec's TOML ``text`` (``where`` names it in an error; ``source`` labels a
    parameter set that carries no label of its own)."""
    doc = cli_checks.spec_document(text, where)
    fields = dict(doc["test"])
    kind = fields.pop("kind")
    cls = KINDS[kind]
    # TOML writes 1 for 1.0: a float field holds a float, as the command line's --rate 1 gives
    floats = {f.name for f in dataclasses.fields(cls) if str(f.type).partition(" |")[0] == "float"}
    fields = {k: float(v) if k in floats and type(v) is int else v for k, v in fields.items()}
    tables = dict(doc["parameters"])
    # the set's own labels, kept: a replay's meta.json names the set as the run did
    labels = {key: tables.pop(key, default) for key, default in (("source", source), ("E_c_source", "file"))}
    for key, label in labels.items():
        if not isinstance(label, str):
            raise ValueError(f"{where}: [parameters] {key} = {label!r} must be a string")
    try:
        # the test's own fields first: a misspelt one is named, whatever [parameters] holds
        known = {f for f in cls.__dataclass_fields__ if f != "parameters"}
        extra = sorted(set(fields) - known)
        if extra:
            raise ValueError(f"[test] has unknown field(s) {extra}; the {kind} test's fields: {sorted(known)}")
        ps = materials.parameters_from_tables(
            tables, labels["source"], sections=registry.law_sections(), named=("[parameters]", "parameters.")
        )
        ps = dataclasses.replace(ps, E_c_source=labels["E_c_source"])
        return cls(parameters=ps, **fields)
    except (ValueError, TypeError, IndexError) as err:
        raise ValueError(f"{where}: {err}") from None
