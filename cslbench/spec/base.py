"""What every test spec shares: its fields as a ``spec.toml`` holds them, and the check of
the options its ``create`` is given."""

from __future__ import annotations

import dataclasses


class AbstractTest:
    """A frozen dataclass describing one test completely (its ``parameters`` the set, every
    value as run); the final classes are ``LatticeTest`` and ``StrutTest``."""

    @classmethod
    def _unknown_options(cls, options: dict, accepted=()) -> None:
        """``TypeError`` naming any option that is not a field (nor one of ``accepted``)."""
        own = set(cls.option_names())
        unknown = sorted(set(options) - own)
        if unknown:
            raise TypeError(f"unknown option(s) {unknown}; the options: {sorted(own | set(accepted))}")

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        """The test's fields but its parameter set: the command's options of the same names."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.name != "parameters")

    def fields(self) -> dict:
        """The test's own fields (not the parameter set), as ``spec.toml``'s ``[test]`` holds them."""
        out = {name: getattr(self, name) for name in self.option_names()}
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    def revisions(self) -> dict:
        """{integrator name: revision} of the integrators this test runs on whose revision is
        above 1 (``AbstractIntegrator.revision``): part of its cache keys, empty for most tests,
        so that their keys stay as they were."""
        return {}

    def toml(self) -> str:
        """The test as the text of ``spec.toml`` (``files.spec_text``): what a result writes
        beside ``results.csv`` and ``cslbench run`` reads back."""
        from .files import spec_text  # files reads every kind of test; a test needs it only here

        return spec_text(self)
