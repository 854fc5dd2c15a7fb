"""What a test spec builds: the four objects ``cslbench.run`` takes (specimen, material,
integrator, protocol), with the lattice they came from.  ``LatticeTest.build()``,
``LatticeCreepTest.build()`` and ``StrutTest.build()`` call these; the jobs run what they
return and add the rows' columns and ``meta.json``."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import equinox as eqx
import numpy as np

from integrators.progress import status

from .. import registry


@dataclass(frozen=True)
class Built:
    """One run of a test, ready: ``cslbench.run(*built)`` runs it (iterating gives the
    specimen, the material, the integrator and the protocol, in ``run``'s order).
    ``data`` the ``LatticeData`` it was built from (None for a single strut), ``shape`` the
    registered shape instance (None for a Workbench geometry or a strut), ``gauge_mm`` the
    gauge length (mm) its strains are measured over, ``rate`` the strut test's rate (1/s;
    None for a history or a lattice test)."""

    specimen: object
    material: object
    integrator: object
    protocol: object
    data: object = None
    shape: object = None
    gauge_mm: float | None = None
    rate: float | None = None

    def __iter__(self):
        return iter((self.specimen, self.material, self.integrator, self.protocol))


def placed_geometry(specimen: str, seed: int, particles_scale: float, *, mix=None):
    """(``LatticeData``, the shape instance) of the registered ``specimen`` scaled by
    ``particles_scale``; a mix whose particles cannot be placed in it is a ``ValueError`` that
    names ``particles_scale`` (and, where one particle is wider than the specimen, the smallest
    scale that takes it).  With the default mix the last ``PLACED_KEPT`` lattices are kept: a
    calibration's evaluations, a study's runs on one lattice, place it once (and, the lattice
    being a static field of the specimen, reuse the steps compiled for it)."""
    if mix is None:
        return _placed(specimen, int(seed), float(particles_scale))
    return _place(specimen, seed, particles_scale, mix)


PLACED_KEPT = 4
"""Lattices of the default mix kept in memory by ``placed_geometry``."""


@functools.lru_cache(maxsize=PLACED_KEPT)
def _placed(specimen: str, seed: int, particles_scale: float):
    return _place(specimen, seed, particles_scale, None)


def _place(specimen, seed, particles_scale, mix):
    from ..lattice.geometry import PlacementError

    shape = registry.shape(specimen, "specimen").scaled(particles_scale)
    size = shape.size_mm
    status(f"building the {specimen} lattice ({' x '.join(f'{v:.4g}' for v in size)} mm, seed {seed})")
    try:
        return shape.build(seed, mix=mix), shape
    except PlacementError as err:
        if err.needed_mm is None:  # they fit one by one, not all together: a denser packing than the mix allows
            raise ValueError(
                f"particles_scale = {particles_scale:g} is too small for the mix: {err}; give a larger scale"
            ) from None
        # the sides scale as particles_scale^(1/3): the scale at which the narrowest fits
        smallest = particles_scale * (err.needed_mm / min(size)) ** 3
        raise ValueError(
            f"particles_scale = {particles_scale:g} is too small for the mix: {err}; "
            f"the {specimen} needs a scale above {smallest:.3g}"
        ) from None


def imported_geometry(prefix):
    """(``LatticeData``, gauge length mm) of the Workbench geometry ``prefix``
    (``io.workbench.read_workbench``): the gauge is half its height, as the notched specimen's."""
    from ..io.workbench import read_workbench

    status(f"reading the Workbench geometry {prefix}")
    data = read_workbench(prefix)
    return data, 0.5 * data.shape.size[2]


def build_lattice_test(test, *, failure_dir=None) -> Built:
    """The run of the ``LatticeTest`` ``test``: its lattice (placed from its seed, or read from
    its geometry), the uniaxial protocol, the law built for that loading (with its parameters'
    tangents where the test differentiates) and the integrator with the test's settings."""
    from materials.free import law_tangents

    from ..protocols.lattice import uniaxial
    from ..specimens import LatticeSpecimen

    if test.geometry is None:
        data, shape = placed_geometry(test.specimen, test.seed, test.particles_scale)
        gauge = shape.gauge_mm
    else:  # a Workbench geometry is its own shape: no columns of a registered one
        (data, gauge), shape = imported_geometry(test.geometry), None
    loading = uniaxial(
        data,
        test.rate,
        test.duration,
        end=test.end,
        gauge=gauge,
        ramp=test.ramp_fraction * test.duration,
        stop_fraction=test.stop_fraction,
        jump=test.jump,
        platen=test.platen,
        control=test.control,
    )
    # the loading duration sets the Maxwell parameters and the MS chain range
    law, ps = test.law, test.parameters
    material = registry.build_law(law, ps, loading)
    tangents = None
    if test.differentiate:
        tangents = law_tangents(lambda p: registry.build_law(law, p, loading), ps, test.differentiate)
    integrator = test.integrator_object(failure_dir=failure_dir, material_tangents=tangents)
    return Built(LatticeSpecimen.from_data(data), material, integrator, loading, data, shape, gauge)


def uniform_ratio(spec, ratio: float):
    """The specimen with every strut's aggregate share l_a/l set to ``ratio`` (lengths and
    areas kept).  Then every strut has the same creep function up to its elastic scale, and
    aging linear viscoelasticity makes the lattice's compliance that function times the
    elastic lattice's, exactly (the verification case of ``jobs.lattice.lattice_creep``)."""
    if not 0 <= ratio < 1:
        raise ValueError(f"ratio = {ratio!r} must lie in [0, 1)")
    l = spec.struts.l
    return eqx.tree_at(lambda s: (s.struts.l_a, s.struts.l_c), spec, (ratio * l, (1.0 - ratio) * l))


def aggregate_ratio(spec) -> float:
    """The lattice's mean aggregate share l_a/l of its struts."""
    st = spec.struts
    return float(np.mean(np.asarray(st.l_a) / np.asarray(st.l)))


def build_lattice_creep_test(test) -> Built:
    """The run of the ``LatticeCreepTest`` ``test``: the Dilger prism from its seed (every
    strut at the mean l_a/l where ``uniform``), the held stress through the rigid top platen,
    the law over the loading's time range and Newton."""
    from integrators import Newton

    from ..constants import LATTICE_CREEP_FIRST_HELD_S, LATTICE_CREEP_RAMP_S, SECONDS_PER_DAY
    from ..protocols.lattice import sustained
    from ..specimens import LatticeSpecimen, Prism

    prism = Prism().scaled(test.particles_scale)
    data = prism.build(test.seed)
    spec = LatticeSpecimen.from_data(data)
    if test.uniform:
        spec = uniform_ratio(spec, aggregate_ratio(spec))
    loading = sustained(
        data,
        float(test.stress_MPa),
        float(test.duration_days) * SECONDS_PER_DAY,
        ramp=LATTICE_CREEP_RAMP_S,
        start=LATTICE_CREEP_FIRST_HELD_S,
        per_decade=test.per_decade,
        gauge=prism.gauge_mm,
    )
    # the law's time range: the ramp (the loading's shortest step) to the end
    material = registry.build_law(test.law, test.parameters, loading, solver=test.solver)
    return Built(spec, material, Newton(), loading, data, prism, prism.gauge_mm)


def direction_of(text: str):
    """A named direction (``constants.DIRECTIONS``) as is, degrees from the normal as radians."""
    import math

    from ..constants import DIRECTIONS

    return text if text in DIRECTIONS else math.radians(float(text))


def build_strut_test(test) -> tuple[Built, ...]:
    """The runs of the ``StrutTest`` ``test``, one per rate (monotonic along its direction,
    the components it holds at zero stress) or the one of its strain history: the strut of its
    length and diameters, the law built for each protocol, strut control."""
    from integrators import StrutControl

    from .. import protocols
    from ..specimens import SingleStrut

    specimen = SingleStrut(test.strut_length, *test.diameters)
    if test.history:
        runs = [(None, protocols.from_csv(test.history, steps_per_segment=test.steps_per_segment))]
    else:
        direction, alpha = direction_of(test.direction), test.parameters.csl.alpha
        runs = [
            (r, protocols.hold_stress(
                protocols.monotonic(direction, r, max_strain=test.max_strain, alpha=alpha, strain_step=test.strain_step),
                test.components,
            ))
            for r in test.rate
        ]  # fmt: skip
    return tuple(
        Built(
            specimen,
            registry.build_law(test.law, test.parameters, pr, option="--law", solver=test.solver),
            StrutControl(refine=test.refine),
            pr,
            rate=r,
        )
        for r, pr in runs
    )
