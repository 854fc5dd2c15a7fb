"""Load stepping without inertia: the loop over load steps shared by ``Newton`` and
``SteppedRelaxation``, which differ only in how each step's equilibrium is found."""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import ClassVar, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .base import check_count, tangent_count, zero_tangents
from .equilibrium import load as load_of
from .equilibrium import net_free_force
from .errors import ConvergenceError, IntegrationError, NonFiniteStateError
from .explicit import ENERGIES, MAX_ROWS, elastic_energy, internal_forces
from .interfaces import AbstractLatticeProtocol, AbstractLatticeSpecimen
from .loop import AbstractStepper, Start, Step
from .progress import beat
from .rows import Final, Rows, Snapshot
from .strut_control import _all_finite, as_traced
from .tangent import factorised, step_sensitivity
from .unknowns import Opening, Unknowns


@eqx.filter_jit
def _residual(material, specimen, state, q, t, dt):
    f, new_state, strain, stress = internal_forces(specimen, material, state, q, t, dt)
    return f, new_state, stress, _all_finite((f, new_state))


_stored_energy = eqx.filter_jit(elastic_energy)
"""``elastic_energy`` compiled: of an accepted iterate's strut stresses, kept on the device
with its state (no second law evaluation)."""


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


class _Setup(eqx.Module):
    """What a load-stepped run holds fixed: the lattice, its factorised elastic stiffness of
    the unknowns, the prescribed DOFs and their velocities, the step times (drive time)."""

    specimen: object
    protocol: object
    traced: object
    k_el: object
    K: object
    solve: object
    unknowns: Unknowns
    p: int
    pdof: np.ndarray
    v_p: np.ndarray
    names: tuple
    grid: np.ndarray
    steps: int
    max_change: float | None
    d_material: object
    opening: Opening | None

    def observe(self, name, f, q) -> float:
        """The observation ``name`` of forces ``f`` and DOFs ``q`` (6p,)."""
        return _observe(self.protocol.observations[name], f.reshape(self.p, 6), q.reshape(self.p, 6))

    def drive(self, tau) -> float:
        """The drive at drive time ``tau``: the displacement factor, or the control's target."""
        control = self.protocol.control
        return LoadStepping.displacement_factor(tau, self.protocol.ramp) if control is None else control[1](tau)

    def measure(self, res) -> float:
        """The controlled observation of an equilibrium result."""
        return self.observe(self.protocol.control[0], res[2], res[1])


class LoadStepState(eqx.Module):
    """A load-stepped run after its last accepted step: the DOFs ``q`` (6p,), the law's state,
    the end forces ``f`` (6p,), the struts' stresses and strains; the physical time ``t`` the
    law sees and the drive time ``tau`` (they part at a rate jump: dt = dτ / ``rate``); the
    energies so far (N·mm); the step control's secant and next try; the index ``j`` of the
    next grid time."""

    run: _Setup
    q: np.ndarray
    law: object
    d_law: object
    f: np.ndarray
    stress: object
    strain: object
    slope: float | None
    load_slope: float
    dissipated_each: np.ndarray
    t: float = 0.0
    tau: float = 0.0
    rate: float = 1.0
    u: float = 0.0
    e_el: float = 0.0
    w_ext: float = 0.0
    released: float = 0.0
    dissipated: float = 0.0
    try_dtau: float | None = None
    peak_scale: float = 0.0
    k_step: int = 0
    j: int = 1


class _Attempt(NamedTuple):
    """One step as ``_attempt`` settled it: the solve's result, its drive-time length, its end
    times and drive, the control's secant, whether it snapped back, its energies."""

    result: tuple
    dtau: float
    tau1: float
    t1: float
    dt: float
    u1: float
    slope: float | None
    snap: bool
    energies: tuple | None


class LoadStepping(AbstractStepper):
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
    differentiation of each accepted step's equilibrium (``tangent.step_sensitivity``: one sparse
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

    def init(self, specimen, material, protocol) -> Start:
        law = material.init_state(specimen.struts)
        traced = as_traced(material)
        K = specimen.stiffness_matrix(np.asarray(material.elastic_stiffness(specimen.struts))).tocsc()
        p = specimen.positions.shape[0]
        presc = np.asarray(protocol.prescribed)
        pdof = 6 * presc[:, 0] + presc[:, 1]
        unknowns = Unknowns(6 * p, pdof, protocol.hinge)
        solve = factorised(unknowns.matrix(K))
        v_p = np.asarray(protocol.prescribed_velocity, dtype=float)
        names = tuple(protocol.observations)
        control = protocol.control
        if control is not None and control[0] not in protocol.observations:
            raise ValueError(f"control observation {control[0]!r} must be one of {list(names)}")
        d_material, d_state, d_first = self.material_tangents, None, None
        if d_material is not None:
            if control is not None:
                raise ValueError(
                    "derivatives (material_tangents) need displacement control; the protocol is load-controlled"
                )
            d_state = zero_tangents(law, tangent_count(d_material))
            d_first = {k: np.zeros(tangent_count(d_material)) for k in names}
        steps = self.steps * self.refine
        grid = protocol.times
        grid = np.linspace(0.0, float(protocol.duration), steps + 1) if grid is None else np.asarray(grid, dtype=float)
        # the response to a unit drive, elastic: the first secant slopes of the load control
        # and of the step control
        qe = np.zeros(6 * p)
        qe[pdof] = v_p
        qe += unknowns.expand(-solve(unknowns.reduce(K @ qe)))
        fe = K @ qe
        run = _Setup(
            specimen=specimen, protocol=protocol, traced=traced, k_el=material.elastic_stiffness(specimen.struts),
            K=K, solve=solve, unknowns=unknowns, p=p, pdof=pdof, v_p=v_p, names=names, grid=grid, steps=steps,
            max_change=None if self.max_load_change is None else self.max_load_change / self.refine,
            d_material=d_material, opening=None,
        )  # fmt: skip
        slope = None  # load control: dR/du of the driven DOFs' displacement factor u
        if control is not None:
            slope = run.observe(control[0], fe, qe)
            drive_dofs = np.zeros(6 * p)
            drive_dofs[pdof] = v_p
            opening = Opening.from_observation(protocol.observations[control[0]], drive_dofs, qe, unknowns)
            run = dataclasses.replace(run, opening=opening)
        zero = jnp.zeros((p, 6))
        f0, _, stress0, _ = _residual(traced, specimen, law, zero, jnp.asarray(0.0), jnp.asarray(0.0))
        state = LoadStepState(
            run=run, q=np.zeros(6 * p), law=law, d_law=d_state, f=np.asarray(f0).ravel(), stress=stress0,
            strain=specimen.strain(zero[:, :3], zero[:, 3:]), slope=slope,
            # the step control's secant: load per unit of drive
            load_slope=load_of(fe, pdof) / (1.0 if control is None else slope),
            dissipated_each=np.zeros(specimen.struts.l.shape[0]),
        )  # fmt: skip
        first = {"time_s": 0.0, **dict.fromkeys(names, 0.0), **dict.fromkeys(LOAD_STEP_ROWS + ENERGIES, 0.0)}
        # long=0: a few load steps can each take minutes; off a terminal they say they move
        return Start(state, first, d_first, total=grid.size - 1, long=0)

    def done(self, state) -> bool:
        return state.j > state.run.grid.size - 1

    def jump(self, state, factor: float):
        return dataclasses.replace(state, rate=factor)

    def snapshot(self, state) -> Snapshot:
        """The struts' strains and stresses at the state's step, and their dissipation so far
        where the step control measures it per strut."""
        run = state.run
        strain = run.specimen.strain(*np.split(jnp.asarray(state.q.reshape(run.p, 6)), 2, axis=1))
        fields = {} if run.max_change is None else {"dissipated_energy_Nmm": state.dissipated_each.copy()}
        return Snapshot(state.t, np.asarray(strain), np.asarray(state.stress), fields)

    def finish(self, state, rows: Rows) -> Rows:
        return dataclasses.replace(rows, final=Final(state.q.reshape(state.run.p, 6), state.law))

    def step(self, state):
        run = state.run
        attempt = self._attempt(state)
        status, trial, f, committed, it, r, scale = attempt.result
        if status != "ok":
            raise self._failure(state, attempt)
        work = 0.5 * (state.f + f) * (trial - state.q)
        w_ext = state.w_ext + work[run.pdof].sum()
        law, stress = committed
        dissipated, released, each, strain = state.dissipated, state.released, state.dissipated_each, state.strain
        if run.max_change is None:  # the trapezoid of the step's work less the elastic energy's change
            e_el = float(_stored_energy(run.specimen, stress, run.k_el))
            dissipated += work.sum() - (e_el - state.e_el)
        else:
            w_step, e_el, _, d_struts, strain, d_each = attempt.energies
            dissipated += d_struts
            each = each + d_each
            if attempt.snap:  # the struts' own dissipation between the two equilibria; the rest is released
                released += w_step - (e_el - state.e_el) - d_struts
        d_law, tangents = state.d_law, None
        if run.d_material is not None:
            dq, df, d_law = step_sensitivity(
                run.traced, run.d_material, run.specimen, state.law, state.d_law, trial, jnp.asarray(attempt.t1),
                jnp.asarray(attempt.dt), run.K, run.unknowns, run.p,
            )  # fmt: skip
            tangents = {name: np.array([run.observe(name, df[i], dq[i]) for i in range(len(dq))]) for name in run.names}
        load_slope, try_dtau = state.load_slope, state.try_dtau
        if run.max_change is not None:
            d_drive = run.drive(attempt.tau1) - run.drive(state.tau)
            # the secant of this step; after a snap-back no secant holds, a flat tail is guessed
            load0, load1 = load_of(state.f, run.pdof), load_of(f, run.pdof)
            load_slope = 0.0 if attempt.snap or d_drive == 0 else (load1 - load0) / d_drive
            try_dtau = 2.0 * attempt.dtau
        peak_scale = max(state.peak_scale, load_of(f, run.pdof))
        tau, j = attempt.tau1, state.j
        reached = tau >= run.grid[j] * (1 - 1e-12)
        if reached:
            tau, j = run.grid[j], j + 1
        new = dataclasses.replace(
            state, q=trial, law=law, d_law=d_law, f=f, stress=stress, strain=strain, t=attempt.t1, tau=tau,
            u=attempt.u1, slope=state.slope if run.protocol.control is None else attempt.slope, e_el=e_el,
            w_ext=w_ext, released=released, dissipated=dissipated, dissipated_each=each,
            load_slope=load_slope, try_dtau=try_dtau, peak_scale=peak_scale, k_step=state.k_step + 1, j=j,
        )  # fmt: skip
        row = {
            "time_s": attempt.t1,
            "iterations": it,
            "residual_ratio": r / max(peak_scale, scale),
            "imbalance_ratio": net_free_force(f, run.unknowns.free) / max(peak_scale, 1e-300),
            "snap_back": float(attempt.snap),
            "released_energy_Nmm": released,
            **dict(zip(ENERGIES, (w_ext, e_el, 0.0, dissipated, 0.0))),
            **{name: run.observe(name, f, trial) for name in run.names},
        }
        return new, Step(row, tangents, progress=int(reached))

    def _attempt(self, state) -> _Attempt:
        """The next step, from the next grid time's length (or the step control's try) down by
        halves while it fails or, with the step control, bends the load too far."""
        run = state.run
        control = run.protocol.control
        grid, j = run.grid, state.j
        dtau = grid[j] - state.tau if state.try_dtau is None else min(grid[j] - state.tau, state.try_dtau)
        smallest = (grid[j] - grid[j - 1]) / 2**self.max_cuts * (1 + 1e-9)
        snap, last_miss, energies, slope1 = False, math.inf, None, state.slope
        while True:
            tau1, dt = state.tau + dtau, dtau / state.rate
            t1 = state.t + dt
            if control is None:
                u1 = self.displacement_factor(tau1, run.protocol.ramp)
                res = self._equilibrium(state, u1, t1, dt)
            elif run.opening is not None:
                res, u1, slope1 = self._opened(state, t1, dt, control[1](tau1))
            else:
                res, u1, slope1 = self._load_step(
                    lambda v: self._equilibrium(state, v, t1, dt), run.measure, control[1](tau1), state.u, state.slope
                )
            status, trial, f, committed, it, r, scale = res
            cut = dtau > smallest
            if status == "ok" and run.max_change is not None:
                # how far the load departs from the last step's secant, against the peak so far
                load0, load1 = load_of(state.f, run.pdof), load_of(f, run.pdof)
                miss = abs(load1 - load0 - state.load_slope * (run.drive(tau1) - run.drive(state.tau)))
                limit = run.max_change * max(state.peak_scale, load1)
                # a jump: the load drops by as much at half the step (a corner of the
                # response, e.g. a strut's peak, drops by half as much)
                snap = miss > limit and load1 < load0 and miss > SNAP_RATIO * last_miss
                last_miss = miss
                energies = self._step_energies(state, trial, f, committed[1], dt)
                # the trapezoid's error on the step's work, against the step's work plus
                # its share of the work so far (a floor for the steps where struts chatter)
                budget = run.max_change * (abs(energies[0]) + abs(state.w_ext) / run.steps)
                if cut and (miss > limit or (not snap and energies[2] > budget)):
                    status = "too large"
            if status == "ok" or not cut:
                return _Attempt(res, dtau, tau1, t1, dt, u1, slope1, snap, energies)
            dtau *= 0.5

    def _failure(self, state, attempt) -> IntegrationError:
        """The error of a step that failed at its smallest length."""
        run, (status, *_, r, scale) = state.run, attempt.result
        control, k, t1 = run.protocol.control, state.k_step + 1, attempt.t1
        if status == "nonfinite":
            return NonFiniteStateError(
                f"non-finite lattice state at t = {t1:.6g} s (step {k}) after {self.max_cuts} cut-backs"
            )
        last = load_of(state.f, run.pdof)
        if control is None:
            what = ""
        elif run.opening is not None:  # the drive is free: no equilibrium at this opening
            what = (
                f" (opening control: no equilibrium found at {control[0]} = {control[1](attempt.tau1):.6g}; "
                f"the load {last:.4g} N at the last converged step, {last / max(state.peak_scale, 1e-300):.0%} of the peak)"
            )
        else:
            what = (
                f" (load control: {control[0]} = {control[1](attempt.tau1):.6g} not reached; beyond the "
                "specimen's strength or a creep rupture)"
            )
        return ConvergenceError(
            f"quasi-static step {k} did not converge at t = {t1:.6g} s after {self.max_cuts} "
            f"cut-backs: residual {r:.3e} N vs reaction {scale:.3e} N{what}"
        )

    def _step_energies(self, state, trial, f, stress, dt):
        """(internal work of the step by the trapezoid of its end forces, the elastic energy
        at its end, the trapezoid's departure from the struts' own work along the step, the
        struts' dissipation along it; N·mm, ``_path_dissipation`` from the step's start), the
        struts' strains at its end and their dissipation each (s,)."""
        run = state.run
        w_step = float((0.5 * (state.f + f) * (trial - state.q)).sum())
        e_el = float(_stored_energy(run.specimen, stress, run.k_el))
        strain = run.specimen.strain(*np.split(jnp.asarray(trial.reshape(run.p, 6)), 2, axis=1))
        d_each = np.asarray(
            _path_dissipation(
                run.traced, run.specimen, state.law, state.strain, state.stress, strain, jnp.asarray(state.t),
                jnp.asarray(dt), run.k_el, PATH_SUBSTEPS,
            )
        )  # fmt: skip
        d_struts = float(d_each.sum())
        return w_step, e_el, abs(w_step - (e_el - state.e_el) - d_struts), d_struts, strain, d_each

    def _equilibrium(self, state, u1, t1, dt):
        """The step to the drive ``u1`` at t1 (over dt): its ``_solve`` from the elastic
        predictor."""
        run = state.run
        # times as arrays: filter_jit treats Python floats as static (a recompile per step)
        t1, dt = jnp.asarray(t1, dtype=float), jnp.asarray(dt, dtype=float)
        trial = state.q.copy()
        if run.protocol.control is not None and state.u != 0.0:
            # under load control the free DOFs scale with the platen (exactly so in a
            # linear viscoelastic lattice): the best first guess for creep steps
            trial[run.unknowns.free] *= u1 / state.u
        trial[run.pdof] += run.v_p * (u1 - state.u)
        # start from the previous increment's shape (elastic predictor on the unknowns)
        f, *_ = _residual(run.traced, run.specimen, state.law, jnp.asarray(trial.reshape(run.p, 6)), t1, dt)
        trial += run.unknowns.expand(-run.solve(run.unknowns.reduce(np.asarray(f).ravel())))
        return self._solve(
            run.traced, run.specimen, state.law, trial, t1, dt, run.K, run.solve, run.unknowns, run.p, state.peak_scale
        )

    def _opened(self, state, t1, dt, target):
        """The step under opening control: the drive an unknown of the solve (``Opening``);
        returns (the result, its drive, the control's secant slope per unit drive)."""
        run, opening = state.run, state.run.opening
        t1, dt = jnp.asarray(t1, dtype=float), jnp.asarray(dt, dtype=float)
        trial = state.q.copy()
        opening.start(trial, target, state.slope)
        f, *_ = _residual(run.traced, run.specimen, state.law, jnp.asarray(trial.reshape(run.p, 6)), t1, dt)
        trial += run.unknowns.expand(-run.solve(run.unknowns.reduce(np.asarray(f).ravel())))
        opening.project(trial)
        res = self._solve(
            run.traced, run.specimen, state.law, trial, t1, dt, run.K, run.solve, run.unknowns, run.p,
            state.peak_scale, opening,
        )  # fmt: skip
        u1 = opening.drive_of(res[1])
        moved = opening.g @ res[1] - opening.g @ state.q
        return res, u1, (moved / (u1 - state.u) if u1 != state.u else state.slope)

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
