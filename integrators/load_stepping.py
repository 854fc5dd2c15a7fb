"""Load stepping without inertia: the loop over load steps shared by ``Newton`` and
``SteppedRelaxation``, which differ only in how each step's equilibrium is found."""

from __future__ import annotations

import abc
import math
import warnings
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.sparse.linalg as spla

from .base import (
    AbstractIntegrator,
    check_count,
    check_inputs,
    interruption_reason,
    recorded,
    tangent_count,
    with_tangents,
    zero_tangents,
)
from .equilibrium import load as load_of
from .equilibrium import net_free_force
from .errors import ConvergenceError, IntegrationError, NonFiniteStateError
from .explicit import ENERGIES, MAX_ROWS, elastic_energy, internal_forces
from .interfaces import AbstractLatticeProtocol, AbstractLatticeSpecimen
from .progress import Progress, beat
from .strut_control import _all_finite, as_traced
from .unknowns import Opening, Unknowns


@eqx.filter_jit
def _residual(material, specimen, state, q, t, dt):
    f, new_state, strain, stress = internal_forces(specimen, material, state, q, t, dt)
    return f, new_state, stress, _all_finite((f, new_state))


_stored_energy = eqx.filter_jit(elastic_energy)
"""``elastic_energy`` compiled: of an accepted iterate's strut stresses, kept on the device
with its state (no second law evaluation)."""


@eqx.filter_jit
def _strut_tangent(material, specimen, state, q, t, dt):
    """(n, 3, 3) consistent tangent dσ/dε of every strut (three forward-mode passes)."""
    strain = specimen.strain(q[:, :3], q[:, 3:])

    def stress_of(e):
        return material.update(state, e, t, dt, specimen.struts)[0]

    cols = [jax.jvp(stress_of, (strain,), (jnp.zeros_like(strain).at[:, k].set(1.0),))[1] for k in range(3)]
    return jnp.stack(cols, axis=2)


@eqx.filter_jit
def _force_tangents(material, d_material, specimen, state, d_state, q, dq, t, dt):
    """Forward-mode derivatives of one force evaluation (``internal_forces`` from ``state`` at
    ``q``) along p parameter directions: the law's ``d_material``, the start state's
    ``d_state`` and the DOFs' ``dq`` (leading axis p each).  Returns (df (p, P, 6), the new
    state's derivative)."""

    def one(dm, ds, dqq):
        f = lambda m, st, qq: internal_forces(specimen, m, st, qq, t, dt)[:2]
        return eqx.filter_jvp(f, (material, state, q), (dm, ds, dqq))[1]

    return jax.vmap(one)(d_material, d_state, dq)


def _step_sensitivity(traced, d_material, specimen, state, d_state, q, t1, dt, K, unknowns, p):
    """Direct differentiation of one converged load step: with the prescribed motion fixed,
    equilibrium r(q, state, law) = Bᵀ f = 0 (B the ``Unknowns`` basis) gives Bᵀ Kt B dx =
    −Bᵀ(∂f/∂state · d_state + ∂f/∂law · d_law), dq = B dx, Kt the consistent tangent at the
    step's end (the derivative of the same force evaluation).  Returns (dq (p, 6P), df (p,
    6P), the new state's derivative)."""
    n_p = tangent_count(d_material)
    qj = jnp.asarray(q.reshape(p, 6))
    zero = jnp.zeros((n_p, p, 6))
    df0, _ = _force_tangents(traced, d_material, specimen, state, d_state, qj, zero, t1, dt)
    kt = np.asarray(_strut_tangent(traced, specimen, state, qj, t1, dt))
    # the regularisation Newton uses: struts at the peak of their boundary have zero tangent
    Kt = unknowns.matrix(specimen.stiffness_matrix(kt) + 1e-9 * K).tocsc()
    rhs = -np.stack([unknowns.reduce(d) for d in np.asarray(df0).reshape(n_p, -1)], axis=1)
    dx = spla.splu(Kt).solve(rhs).T
    dq = jnp.asarray(np.stack([unknowns.expand(d) for d in dx]).reshape(n_p, p, 6))
    df, d_new = _force_tangents(traced, d_material, specimen, state, d_state, qj, dq, t1, dt)
    return np.asarray(dq).reshape(n_p, -1), np.asarray(df).reshape(n_p, -1), d_new


@eqx.filter_jit
def _path_dissipation(material, specimen, state, strain0, stress0, strain1, t0, dt, k_el, substeps: int):
    """Energy the struts dissipate (N·mm) when their strains go from ``strain0`` to ``strain1``
    along the straight path over [t0, t0 + dt], the law stepped ``substeps`` times from
    ``state`` (its committed state at the start, with stresses ``stress0``): per strut (s,),
    A l σ̄·Δε summed over the substeps less the change of its elastic energy.  The law sees the
    same rate as the one step does; along that path its own softening curve is followed."""
    vol = specimen.struts.area * specimen.struts.l

    def sub(c, k):
        st, sigma, work = c
        e = strain0 + (k / substeps) * (strain1 - strain0)
        s_new, st_new = material.update(st, e, t0 + dt * k / substeps, dt / substeps, specimen.struts)
        work = work + vol * jnp.sum(0.5 * (sigma + s_new) * (strain1 - strain0), axis=1) / substeps
        return (st_new, s_new, work), None

    (_, sigma, work), _ = jax.lax.scan(sub, (state, stress0, jnp.zeros_like(vol)), jnp.arange(1, substeps + 1))
    return work - 0.5 * vol * jnp.sum((sigma**2 - stress0**2) / k_el, axis=1)


LOAD_STEP_ROWS = ("iterations", "residual_ratio", "imbalance_ratio", "snap_back", "released_energy_Nmm")
"""Rows a load-stepped run adds to the observations and ``ENERGIES``: each step's iterations;
``residual_ratio``, max |residual| over the largest load so far (N/N); ``imbalance_ratio``,
the net force on the free DOFs (the two ends' reactions out of balance) over the largest load
so far; ``snap_back`` 1 on a row that crossed a snap-back; ``released_energy_Nmm``, the energy
released at the snap-backs so far (N·mm)."""


class LoadStepping(AbstractIntegrator):
    """Displacement- (or load-) controlled equilibrium at every load step, no inertia: the
    load-step loop shared by ``Newton`` (Newton) and ``SteppedRelaxation``, which
    differ only in how they reach the equilibrium of one step (``_solve``).  The law sees
    the physical strain rate: each step's Δt is the real time it spans, and its state is
    committed only at the end of the step.  A step whose solve fails is cut in half, up
    to ``max_cuts`` times; then ``ConvergenceError`` says where.

    **Step control.**  With ``max_load_change`` set, a step is also cut in half while the load
    at its end (``equilibrium.load``, N) departs from the previous step's secant extrapolation by more than
    ``max_load_change`` × the largest load so far: the steps follow the curve's bends (the peak,
    the knee of the softening) while the elastic branch and the long tail take the grid's steps;
    after an accepted step the next try is twice as long, up to the grid's.  Where the smallest
    step (the grid's / 2^``max_cuts``) still drops the load by more than that, and by nearly as
    much as at twice its length (``SNAP_RATIO``), no neighbouring equilibrium exists under the
    control: the lattice snaps back, and the step's solve carries it to the next equilibrium.  That row has ``snap_back`` = 1 and its energy is split: the
    struts' own dissipation along the straight strain path between the two equilibria
    (``_path_dissipation``) goes to ``dissipated_energy_Nmm``, the rest of the work done to
    ``released_energy_Nmm`` (the energy a real specimen would radiate as kinetic energy).

    The specimen must offer ``stiffness_matrix(k)`` (the sparse K of a diagonal strut
    stiffness k (n, 3)); the protocol is the same as for ``ExplicitDynamics`` (masses unused),
    its hinged platen included (``Unknowns``).  Optional protocol attributes: ``times`` (the
    step times, s, from 0, e.g. log-spaced for creep; default ``steps`` equal steps over the
    duration), ``control = (name, target)``: the prescribed DOFs move as
    ``prescribed_velocity`` × u, u an unknown of each step, so that the observation ``name``
    equals ``target(t)``: an observation of displacements only (opening control,
    ``uniaxial(control="opening")``) is a constraint of the step's solve (``Opening``), one
    with forces (load control, ``sustained``) is met by secant iterations on u; and ``jump``: a rate jump, after which the
    remaining drive (displacement or target) is run ``factor`` times faster in physical time.

    Rows: the protocol's observations, ``LOAD_STEP_ROWS`` and the energies of
    ``ExplicitDynamics`` (N·mm): external work Σ f̄·Δq over the prescribed DOFs and internal
    work Σ f̄·Δq over all DOFs (f̄ the mean of the step's end forces, exact for a response
    linear over the step), elastic energy Σ A l σ²/2k, dissipated = internal work − elastic −
    released; kinetic energy and damping work are 0 (no inertia).  So external − (elastic +
    dissipated + released) = −Σ f̄·Δq over the free DOFs: the work of the residual forces, a
    measure of how far the accepted steps are from equilibrium.

    ``refine`` K divides the numerical resolution by K: K × the steps, ``rtol`` / K and
    ``max_load_change`` / K.  A converged answer does not move with K.

    ``material_tangents`` (a law tangent as for ``ExplicitDynamics``; displacement control
    only) adds ``tangents``: {observation: (rows, p)}, the observations' derivatives by direct
    differentiation of each accepted step's equilibrium (``_step_sensitivity``: one sparse
    solve with the consistent tangent per step, the law's partial derivatives by forward-mode
    JAX).  Exact for converged steps; for a step accepted above ``rtol`` (``SteppedRelaxation``
    where struts chatter) it is the derivative of the nearby equilibrium.
    """

    specimen_type: ClassVar[type] = AbstractLatticeSpecimen
    protocol_type: ClassVar[type] = AbstractLatticeProtocol

    steps: eqx.AbstractVar[int]
    rtol: eqx.AbstractVar[float]
    max_iter: eqx.AbstractVar[int]
    max_cuts: eqx.AbstractVar[int]
    load_rtol: eqx.AbstractVar[float]
    material_tangents: eqx.AbstractVar[object]
    max_load_change: eqx.AbstractVar[float | None]
    refine: eqx.AbstractVar[int]
    snapshot_times: eqx.AbstractVar[tuple]

    def __check_init__(self):
        check_count("steps", self.steps)
        check_count("max_iter", self.max_iter)
        check_count("max_cuts", self.max_cuts, minimum=0)
        check_count("refine", self.refine)
        if self.steps * self.refine > MAX_ROWS:  # a row each
            raise ValueError(
                f"steps = {self.steps} x refine = {self.refine} makes more than {MAX_ROWS:.3g} load steps (a row each)"
            )
        for name in ("rtol", "load_rtol"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0")
        if self.max_load_change is not None and not (0 < self.max_load_change < 1):
            raise ValueError(f"max_load_change = {self.max_load_change!r} must lie in (0, 1) (or None)")

    @property
    def tolerance(self) -> float:
        """``rtol`` / ``refine``: the equilibrium tolerance the steps are solved to."""
        return self.rtol / self.refine

    def _settings(self) -> dict:
        """The settings every load stepper describes (``describe``)."""
        return {
            "steps": self.steps,
            "rtol": self.rtol,
            "max_iter": self.max_iter,
            "max_cuts": self.max_cuts,
            "load_rtol": self.load_rtol,
            "max_load_change": self.max_load_change,
            "refine": self.refine,
        }

    @abc.abstractmethod
    def _solve(self, traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale, opening=None):
        """Equilibrium of the ``unknowns`` with the prescribed motion fixed at ``trial`` (6p,),
        or, with an ``Opening``, the drive free and its control met at every iterate;
        ``solve`` the factorised elastic stiffness of the unknowns, ``peak_scale`` the largest
        ``equilibrium.load`` of the steps so far (N): (status "ok"|"nonfinite"|"stalled", q, f,
        (new state, strut stresses) as ``_evaluate`` gives them, iterations, max |residual|,
        max |reaction|)."""

    def _evaluate(self, traced, specimen, state, trial, t1, dt, unknowns, p):
        """Forces at ``trial`` with the law from ``state`` over dt: (f (6p,) or None where
        non-finite, (new state, strut stresses), max |residual|, max |reaction|, converged
        to ``tolerance``).  The stresses stay on the device until an iterate is accepted (its
        elastic energy)."""
        beat()  # every iteration of every solver passes here: a long step still shows progress
        f, new_state, stress, finite = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
        if not bool(finite):
            return None, None, math.nan, math.nan, False
        f = np.asarray(f).ravel()
        r = np.abs(unknowns.reduce(f)).max()
        scale = max(np.abs(f[unknowns.pdof]).max(), 1e-300)
        return f, (new_state, stress), r, scale, r <= self.tolerance * scale + 1e-9

    def integrate(self, specimen, material, protocol, *, progress=None) -> dict:
        check_inputs(specimen, material, protocol, self.specimen_type, self.protocol_type)
        state = material.init_state(specimen.struts)
        traced = as_traced(material)
        K = specimen.stiffness_matrix(np.asarray(material.elastic_stiffness(specimen.struts))).tocsc()
        p = specimen.positions.shape[0]
        presc = np.asarray(protocol.prescribed)
        pdof = 6 * presc[:, 0] + presc[:, 1]
        unknowns = Unknowns(6 * p, pdof, protocol.hinge)
        solve = factorised(unknowns.matrix(K))
        v_p = np.asarray(protocol.prescribed_velocity, dtype=float)
        names = list(protocol.observations)
        control = protocol.control
        if control is not None and control[0] not in protocol.observations:
            raise ValueError(f"control observation {control[0]!r} must be one of {names}")
        d_material, d_state, d_rows = self.material_tangents, None, None
        if d_material is not None:
            if control is not None:
                raise ValueError(
                    "derivatives (material_tangents) need displacement control; the protocol is load-controlled"
                )
            d_state = zero_tangents(state, tangent_count(d_material))
            d_rows = {k: [np.zeros(tangent_count(d_material))] for k in names}
        rows = {
            "time_s": [0.0],
            **{k: [0.0] for k in names},
            **{k: [0.0] for k in LOAD_STEP_ROWS},
            **{k: [0.0] for k in ENERGIES},
        }
        q = np.zeros(6 * p)
        k_el = material.elastic_stiffness(specimen.struts)
        zero = jnp.zeros((p, 6))
        f_old, _, stress_old, _ = _residual(traced, specimen, state, zero, jnp.asarray(0.0), jnp.asarray(0.0))
        f_old = np.asarray(f_old).ravel()
        strain_old = specimen.strain(zero[:, :3], zero[:, 3:])
        w_ext = w_int = released = dissipated = e_el_old = 0.0
        dissipated_each = np.zeros(specimen.struts.l.shape[0])  # per strut, with the step control
        snapshots = []  # (time_s, strut strains, strut stresses, {field: (s,)})
        # drive time τ (the protocol's time axis, which sets the prescribed motion) and the
        # physical time t the law sees; they part at a rate jump, after which dt = dτ / rate
        tau, t, rate = 0.0, 0.0, 1.0
        T = float(protocol.duration)
        grid = protocol.times
        steps = self.steps * self.refine
        grid = np.linspace(0.0, T, steps + 1) if grid is None else np.asarray(grid, dtype=float)
        n_steps = grid.size - 1
        # long=0: a few load steps can each take minutes; off a terminal they say they move
        bar = Progress(n_steps, type(self).__name__, progress, long=0)
        k_step, j = 0, 1  # accepted steps; index of the next grid time
        peak_scale = 0.0  # the largest load of the accepted steps, N
        u, slope = 0.0, None  # load control: displacement factor of the driven DOFs and dR/du
        observe = lambda name, f, qq: _observe(protocol.observations[name], f.reshape(p, 6), qq.reshape(p, 6))
        measure = None if control is None else (lambda res: observe(control[0], res[2], res[1]))
        # the response to a unit drive, elastic: the first secant slopes of the load control
        # and of the step control
        qe = np.zeros(6 * p)
        qe[pdof] = v_p
        qe += unknowns.expand(-solve(unknowns.reduce(K @ qe)))
        fe = K @ qe
        opening = None
        if control is not None:
            slope = observe(control[0], fe, qe)
            drive_dofs = np.zeros(6 * p)
            drive_dofs[pdof] = v_p
            opening = Opening.from_observation(protocol.observations[control[0]], drive_dofs, qe, unknowns)
        drive = (lambda s: self.displacement_factor(s, protocol.ramp)) if control is None else control[1]
        # the step control's secant: load per unit of drive
        load_slope = load_of(fe, pdof) / (1.0 if control is None else slope)
        max_change = None if self.max_load_change is None else self.max_load_change / self.refine
        try_dtau = None  # the next step's length in drive time (None: to the next grid time)

        def step_energies(trial, f, stress, dt):
            """(internal work of the step by the trapezoid of its end forces, the elastic energy
            at its end, the trapezoid's departure from the struts' own work along the step, the
            struts' dissipation along it; N·mm, ``_path_dissipation`` from the step's start) and
            the struts' strains at its end."""
            w_step = float((0.5 * (f_old + f) * (trial - q)).sum())
            e_el = float(_stored_energy(specimen, stress, k_el))
            strain = specimen.strain(*np.split(jnp.asarray(trial.reshape(p, 6)), 2, axis=1))
            d_each = np.asarray(
                _path_dissipation(
                    traced, specimen, state, strain_old, stress_old, strain, jnp.asarray(t), jnp.asarray(dt),
                    k_el, PATH_SUBSTEPS,
                )
            )  # fmt: skip
            d_struts = float(d_each.sum())
            return w_step, e_el, abs(w_step - (e_el - e_el_old) - d_struts), d_struts, strain, d_each

        def equilibrium(u1, t1, dt):
            # times as arrays: filter_jit treats Python floats as static (a recompile per step)
            t1, dt = jnp.asarray(t1, dtype=float), jnp.asarray(dt, dtype=float)
            trial = q.copy()
            if control is not None and u != 0.0:
                # under load control the free DOFs scale with the platen (exactly so in a
                # linear viscoelastic lattice): the best first guess for creep steps
                trial[unknowns.free] *= u1 / u
            trial[pdof] += v_p * (u1 - u)
            # start from the previous increment's shape (elastic predictor on the unknowns)
            f, *_ = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
            trial += unknowns.expand(-solve(unknowns.reduce(np.asarray(f).ravel())))
            return self._solve(traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale)

        def opened(t1, dt, target):
            """The step under opening control: the drive an unknown of the solve (``Opening``);
            returns (the result, its drive, the control's secant slope per unit drive)."""
            t1, dt = jnp.asarray(t1, dtype=float), jnp.asarray(dt, dtype=float)
            trial = q.copy()
            opening.start(trial, target, slope)
            f, *_ = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
            trial += unknowns.expand(-solve(unknowns.reduce(np.asarray(f).ravel())))
            opening.project(trial)
            res = self._solve(traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale, opening)
            u1 = opening.drive_of(res[1])
            moved = opening.g @ res[1] - opening.g @ q
            return res, u1, (moved / (u1 - u) if u1 != u else slope)

        def snapshot():
            """The struts' strains and stresses at the last accepted step, and their dissipation
            so far where the step control measures it per strut."""
            strain = specimen.strain(*np.split(jnp.asarray(q.reshape(p, 6)), 2, axis=1))
            fields = {} if max_change is None else {"dissipated_energy_Nmm": dissipated_each.copy()}
            return t, np.asarray(strain), np.asarray(stress_old), fields

        interrupted = None
        try:
            while j <= n_steps:
                remaining = grid[j] - tau
                dtau = remaining if try_dtau is None else min(remaining, try_dtau)
                smallest = (grid[j] - grid[j - 1]) / 2**self.max_cuts * (1 + 1e-9)
                snap, last_miss = False, math.inf
                while True:
                    tau1, dt = tau + dtau, dtau / rate
                    t1 = t + dt
                    if control is None:
                        u1 = self.displacement_factor(tau1, protocol.ramp)
                        res = equilibrium(u1, t1, dt)
                    elif opening is not None:
                        res, u1, slope1 = opened(t1, dt, control[1](tau1))
                    else:
                        res, u1, slope1 = self._load_step(
                            lambda v: equilibrium(v, t1, dt), measure, control[1](tau1), u, slope
                        )
                    status, trial, f, committed, it, r, scale = res
                    cut = dtau > smallest
                    if status == "ok" and max_change is not None:
                        # how far the load departs from the last step's secant, against the peak so far
                        load0, load1 = load_of(f_old, pdof), load_of(f, pdof)
                        miss = abs(load1 - load0 - load_slope * (drive(tau1) - drive(tau)))
                        limit = max_change * max(peak_scale, load1)
                        # a jump: the load drops by as much at half the step (a corner of the
                        # response, e.g. a strut's peak, drops by half as much)
                        snap = miss > limit and load1 < load0 and miss > SNAP_RATIO * last_miss
                        last_miss = miss
                        energies = step_energies(trial, f, committed[1], dt)
                        # the trapezoid's error on the step's work, against the step's work plus
                        # its share of the work so far (a floor for the steps where struts chatter)
                        budget = max_change * (abs(energies[0]) + abs(w_ext) / steps)
                        if cut and (miss > limit or (not snap and energies[2] > budget)):
                            status = "too large"
                    if status == "ok" or not cut:
                        break
                    dtau *= 0.5
                if status != "ok":
                    partial = {k: np.asarray(v) for k, v in rows.items()}
                    if status == "nonfinite":
                        raise NonFiniteStateError(
                            f"non-finite lattice state at t = {t1:.6g} s (step {k_step + 1}) "
                            f"after {self.max_cuts} cut-backs",
                            partial,
                        )
                    if control is None:
                        what = ""
                    elif opening is not None:  # the drive is free: no equilibrium at this opening
                        what = (
                            f" (opening control: no equilibrium found at {control[0]} = {control[1](tau1):.6g}; "
                            f"the load {load_of(f_old, pdof):.4g} N at the last converged step, "
                            f"{load_of(f_old, pdof) / max(peak_scale, 1e-300):.0%} of the peak)"
                        )
                    else:
                        what = (
                            f" (load control: {control[0]} = {control[1](tau1):.6g} not reached; beyond the "
                            "specimen's strength or a creep rupture)"
                        )
                    raise ConvergenceError(
                        f"quasi-static step {k_step + 1} did not converge at t = {t1:.6g} s after {self.max_cuts} "
                        f"cut-backs: residual {r:.3e} N vs reaction {scale:.3e} N{what}",
                        partial,
                    )
                work = 0.5 * (f_old + f) * (trial - q)
                w_ext, w_int = w_ext + work[pdof].sum(), w_int + work.sum()
                new_state, stress = committed
                if max_change is None:  # the trapezoid of the step's work less the elastic energy's change
                    e_el = float(_stored_energy(specimen, stress, k_el))
                    dissipated += work.sum() - (e_el - e_el_old)
                else:
                    w_step, e_el, _, d_struts, strain_old, d_each = energies
                    dissipated += d_struts
                    dissipated_each += d_each
                    if snap:  # the struts' own dissipation between the two equilibria; the rest is released
                        released += w_step - (e_el - e_el_old) - d_struts
                if d_material is not None:
                    dq, df, d_state = _step_sensitivity(
                        traced, d_material, specimen, state, d_state, trial, jnp.asarray(t1), jnp.asarray(dt),
                        K, unknowns, p,
                    )  # fmt: skip
                    for name in names:
                        d_rows[name].append(np.array([observe(name, df[i], dq[i]) for i in range(len(dq))]))
                if max_change is not None:
                    d_drive = drive(tau1) - drive(tau)
                    # the secant of this step; after a snap-back no secant holds, a flat tail is guessed
                    load_slope = 0.0 if snap or d_drive == 0 else (load_of(f, pdof) - load_of(f_old, pdof)) / d_drive
                    try_dtau = 2.0 * dtau
                q, state, t, tau, u, f_old = trial, new_state, t1, tau1, u1, f
                stress_old, e_el_old = stress, e_el
                peak_scale = max(peak_scale, load_of(f, pdof))
                if control is not None:
                    slope = slope1
                k_step += 1
                if tau >= grid[j] * (1 - 1e-12):
                    tau, j = grid[j], j + 1
                    bar.update(1)
                net = net_free_force(f, unknowns.free)
                rows["time_s"].append(t)
                rows["iterations"].append(it)
                rows["residual_ratio"].append(r / max(peak_scale, scale))
                rows["imbalance_ratio"].append(net / max(peak_scale, 1e-300))
                rows["snap_back"].append(float(snap))
                rows["released_energy_Nmm"].append(released)
                for name, e in zip(ENERGIES, (w_ext, e_el, 0.0, dissipated, 0.0)):
                    rows[name].append(e)
                for name in names:
                    rows[name].append(observe(name, f, q))
                while len(snapshots) < len(self.snapshot_times) and t >= self.snapshot_times[len(snapshots)]:
                    snapshots.append(snapshot())
                if protocol.jump is not None and rate == 1.0:
                    factor = protocol.jump(rows)
                    if factor is not None:
                        rate = float(factor)
                if protocol.stop is not None and protocol.stop(rows):
                    break
        except KeyboardInterrupt as exc:  # stop here and keep every complete row
            interrupted = interruption_reason(exc)
        except IntegrationError as err:  # the derivatives of the rows it carries go with them
            if d_rows is not None and err.partial:
                with_tangents(err.partial, d_rows)
            raise
        finally:
            bar.close()
        out = with_tangents(recorded(rows, interrupted), d_rows)
        out["snapshots"] = snapshots + [snapshot()]
        out["final_q"] = q.reshape(p, 6)
        out["final_state"] = state
        return out

    def _load_step(self, equilibrium, measure, target, u, slope):
        """Load control: the displacement factor u1 of the driven DOFs whose equilibrium
        gives the controlled observation ``target``, by secant iterations from the last
        step's u and slope dR/du (first step: the elastic slope).  The response
        is affine in u while the lattice is linear over the step, so two equilibria suffice
        there; past the specimen's strength no u reaches the target and the step stalls.
        Returns (equilibrium result, u1, slope)."""
        tol = self.load_rtol * max(abs(target), 1e-300)
        res_a = equilibrium(u)
        if res_a[0] != "ok":
            return res_a, u, slope
        R_a = measure(res_a)
        for _ in range(self.max_iter):
            if abs(R_a - target) <= tol:
                return res_a, u, slope
            if not (np.isfinite(slope) and slope != 0.0):
                break
            u_b = u + (target - R_a) / slope
            res_b = equilibrium(u_b)
            if res_b[0] != "ok":
                return res_b, u_b, slope
            R_b = measure(res_b)
            if u_b != u:
                slope = (R_b - R_a) / (u_b - u)
            u, R_a, res_a = u_b, R_b, res_b
        return ("stalled", *res_a[1:]), u, slope

    @staticmethod
    def displacement_factor(t, ramp):
        """∫0^t of the prescribed velocity profile (half-cosine ramp over ``ramp`` s), s."""
        tr = float(ramp)
        if tr <= 0 or t >= tr:
            return t - 0.5 * tr if tr > 0 else t
        return 0.5 * (t - tr / math.pi * math.sin(math.pi * t / tr))


SNAP_RATIO = 0.75
"""A smallest step whose load drop misses the secant by more than ``max_load_change`` is a
snap-back when its miss is at least this fraction of the miss at twice its length: a jump does
not shrink with the step, a corner of the response halves."""
PATH_SUBSTEPS = 32
"""Substeps of the law along the straight strain path of a snap-back step (``_path_dissipation``)."""


def _observe(obs, f, q) -> float:
    """Σ w f over the observation's force entries + Σ w q over its displacement entries."""
    fi, fw, qi, qw = obs
    return (
        float(np.sum(f[fi[:, 0], fi[:, 1]] * fw) + np.sum(q[qi[:, 0], qi[:, 1]] * qw)) if (len(fi) or len(qi)) else 0.0
    )


def factorised(A):
    """The solve of a sparse symmetric positive-definite ``A`` (a stiffness of the unknowns) by
    its LU factors.  A symmetric fill-reducing ordering without pivoting leaves 30 % fewer
    nonzeros in L + U than the default COLAMD, and stepped relaxation's iterations are mostly
    this solve (docs/notes/performance-decisions.md)."""
    return spla.splu(
        A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    ).solve


def newton_correction(traced, specimen, state, trial, f, t1, dt, K, solve, unknowns, p, iterative=True, opening=None):
    """The Newton correction of the unknowns at ``trial`` (forces ``f``): −(Bᵀ Kt B)⁻¹ Bᵀ f with
    Kt assembled from the law's forward-mode tangent, regularised by 1e-9 K (struts at the peak
    of their boundary have zero tangent); the elastic (modified Newton) correction where Kt is
    singular beyond repair.  ``iterative``: try GMRES preconditioned by the elastic ``solve``
    first (``_tangent_solve``); else a direct sparse solve, the cheaper one where Kt is far
    from K (many softened struts).  With an ``Opening`` the drive is an unknown too: the
    bordered system [Bᵀ Kt B, Bᵀ Kt e; gᵀ B, gᵀ e] by elimination (two solves with Bᵀ Kt B)."""
    r_x = unknowns.reduce(f)
    kt = np.asarray(_strut_tangent(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt))
    Kt_full = specimen.stiffness_matrix(kt) + 1e-9 * K
    Kt = unknowns.matrix(Kt_full).tocsr()
    if opening is not None:
        rhs = np.stack([r_x, unknowns.reduce(Kt_full @ opening.drive)], axis=1)
        ab = _direct_solve(Kt, rhs)
        if not np.all(np.isfinite(ab)):
            moved = trial - unknowns.expand(solve(r_x))  # the elastic correction, then the control
            opening.project(moved)
            return moved - trial
        dq_a, dq_b = -unknowns.expand(ab[:, 0]), opening.drive - unknowns.expand(ab[:, 1])
        du = (opening.target - opening.g @ (trial + dq_a)) / (opening.g @ dq_b)
        return dq_a + du * dq_b
    dx = _tangent_solve(Kt, r_x, solve) if iterative else _direct_solve(Kt, r_x)
    return -unknowns.expand(dx if np.all(np.isfinite(dx)) else solve(r_x))


def _tangent_solve(Kt, rhs, elastic_solve):
    """Kt⁻¹ rhs: GMRES preconditioned by the factorised elastic stiffness, which takes a few
    iterations while Kt stays close to K (creep, little damage) and saves a fresh sparse LU per
    solve; else a direct solve; NaN where Kt is singular beyond repair."""
    n = rhs.size
    M = spla.LinearOperator((n, n), matvec=elastic_solve, dtype=float)
    dx, info = spla.gmres(Kt, rhs, M=M, rtol=1e-10, atol=0.0, restart=40, maxiter=3)
    if info == 0 and np.all(np.isfinite(dx)):
        return dx
    return _direct_solve(Kt, rhs)


def _direct_solve(Kt, rhs):
    """Kt⁻¹ rhs by a sparse LU; NaN where Kt is singular beyond repair."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", spla.MatrixRankWarning)
            return spla.spsolve(Kt.tocsc(), rhs)
    except RuntimeError:  # SuperLU: singular beyond repair
        return np.full(rhs.shape, np.nan)
