"""Quasi-static lattice runs by dynamic relaxation: damped explicit dynamics in a scaled
time, the law still seeing the physical time and strain rate."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np
import scipy.sparse.linalg as spla

from .base import AbstractIntegrator, check_count
from .errors import RunTooLong
from .explicit import ExplicitDynamics
from .interfaces import AbstractLatticeProtocol, AbstractLatticeSpecimen
from .rows import Rows


def loading_frequency(specimen, material, protocol) -> float:
    """ω (rad/s) of the mode the loading drives: the Rayleigh quotient uᵀKu / uᵀMu of the
    static elastic response u to the prescribed displacement pattern (the law's elastic
    stiffness, the lumped masses).  For a bar pulled at one end this is √3 c/L, 10 %
    above the fundamental axial frequency π c / 2L; bending and torsion modes, which the
    uniaxial loading does not drive, are slower and are not what the damping targets."""
    K = specimen.stiffness_matrix(np.asarray(material.elastic_stiffness(specimen.struts))).tocsr()
    m = np.asarray(specimen.mass, dtype=float).ravel()
    presc = np.asarray(protocol.prescribed)
    pdof = 6 * presc[:, 0] + presc[:, 1]
    free = np.setdiff1d(np.arange(m.size), pdof)
    u = np.zeros(m.size)
    u[pdof] = np.asarray(protocol.prescribed_velocity, dtype=float)
    if not np.any(u):
        raise ValueError("the protocol prescribes no motion: no loading mode to relax")
    u[free] = spla.splu(K[free][:, free].tocsc()).solve(-(K[free][:, pdof] @ u[pdof]))
    omega = math.sqrt(float(u @ (K @ u)) / float(u @ (m * u)))
    # to 12 digits: the sparse solve's last digits change with the BLAS's thread count (a Dask
    # worker runs with one), and a relaxation amplifies a change of ω in its 16th digit into
    # 0.7 % of the 0.5 prism's peak; 12 digits are far finer than the drive needs
    return float(f"{omega:.12g}")


class DynamicRelaxation(AbstractIntegrator):
    """Quasi-static (inertia-free) runs: the lattice is driven through the protocol's
    displacements in ``periods`` periods T = 2π/ω of the loading mode (``loading_frequency``),
    with mass-proportional damping ``zeta`` × critical at ω, while the law sees the
    protocol's physical times (``ExplicitDynamics(time_scale=duration / (periods · T))``).
    In physical time this is the specimen with its density scaled by time_scale² and a
    weak drag: inertia negligible when the drive spans many periods.

    Damped slow driving removes the inertia of the specimen (σ_A = σ_R, measured) but
    lets a snap-back after the peak proceed as a damped dynamic event instead of a
    failed Newton iteration, so softening and localisation are followed to any post-peak
    fraction.  The strain rate the law sees is Δε/Δt with the physical Δt.

    Arguments:
        periods: driving time of the whole protocol in loading-mode periods (default 50).
            The more periods, the smaller the damping's drag: the rate-independent peak tends
            to Newton's, but the rate-dependent one drifts down, away from the inertia-free
            value (docs/integrators.md).  The law sees the rates of the relaxation's own ringing, so for the rate-dependent
            laws ``SteppedRelaxation``, whose law sees only each load step's rate, is the
            inertia-free reference.
        zeta: damping ratio at ω (default 0.2: oscillations decay within a period, while
            the drag of the damping on the quasi-static velocity field, which makes
            σ_A − σ_R ∝ zeta/periods, stays at about 1 % of the stress).
        record_every, safety, failure_dir, snapshot_times, material_tangents, min_rows: as for
            ``ExplicitDynamics`` (record_every None: about 400 rows).  With
            ``material_tangents`` the damping and time scale are those of the given law: the
            derivatives are those of the relaxation with its settings held.
        refine: K drives the protocol over K × ``periods`` (default 1): K times less drag.
    """

    revision: ClassVar[int] = 2  # 2: ω to 12 digits (loading_frequency)

    specimen_type: ClassVar[type] = AbstractLatticeSpecimen
    protocol_type: ClassVar[type] = AbstractLatticeProtocol

    periods: float = 50.0
    zeta: float = 0.2
    record_every: int | None = 100
    safety: float = 0.8
    failure_dir: str | None = None
    snapshot_times: tuple = ()
    material_tangents: object = None
    refine: int = 1
    min_rows: int = 1

    def __check_init__(self):
        check_count("refine", self.refine)
        if not (np.isfinite(self.periods) and self.periods > 0):
            raise ValueError(f"periods = {self.periods!r} must be finite and > 0")
        if not (np.isfinite(self.zeta) and self.zeta > 0):
            raise ValueError(f"zeta = {self.zeta!r} must be finite and > 0")
        if self.record_every is not None:
            check_count("record_every", self.record_every)

    def describe(self) -> dict:
        return {
            "kind": "quasi-static-dynamic-relaxation",
            "periods": self.periods,
            "zeta": self.zeta,
            "record_every": self.record_every,
            "safety": self.safety,
            "refine": self.refine,
        }

    def settings(self, specimen, material, protocol) -> ExplicitDynamics:
        """The explicit integrator this relaxation runs (damping and time scale)."""
        omega = loading_frequency(specimen, material, protocol)
        drive = self.periods * self.refine * 2.0 * math.pi / omega
        return ExplicitDynamics(
            safety=self.safety,
            damping=2.0 * self.zeta * omega,
            record_every=self.record_every,
            time_scale=float(protocol.duration) / drive,
            failure_dir=self.failure_dir,
            snapshot_times=self.snapshot_times,
            retime=True,
            material_tangents=self.material_tangents,
            min_rows=self.min_rows,
        )

    def integrate(self, specimen, material, protocol, *, progress=None) -> Rows:
        explicit = self.settings(specimen, material, protocol)
        try:
            out = explicit.integrate(specimen, material, protocol, progress=progress)
        except RunTooLong as err:  # its length is set by periods and refine, not by a time scale
            raise err.renamed(
                f"periods = {self.periods:g} (with refine = {self.refine}) would take {err.steps:.3g} relaxation "
                f"steps of dt = {err.dt:.3g} s, more than {err.bound:.3g}: lower periods or refine"
            ) from None
        return dataclasses.replace(
            out, info={**out.info, "time_scale": explicit.time_scale, "damping_per_s": explicit.damping}
        )
