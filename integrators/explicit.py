"""Explicit central-difference dynamics of a particle lattice (with inertia)."""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .base import check_count, tangent_count, zero_tangents
from .blocks import block_bounds, block_count, merge_struts, split_struts
from .equilibrium import load as load_of
from .equilibrium import ratios
from .errors import RunTooLong
from .interfaces import AbstractLatticeProtocol, AbstractLatticeSpecimen
from .loop import AbstractStepper, Start, Step
from .rows import Final, Rows, Snapshot
from .strut_control import _all_finite, as_traced

CHUNK_STRUT_STEPS = 5_000_000
"""Strut updates per jitted call of the step loop (steps × struts): a short call, so an interrupt
or a progress line never waits long (``ExplicitDynamics.chunk_steps``)."""
MAX_STEPS = 10**8
"""The most steps a run may take unless told otherwise: hours on a CPU for the smallest prisms."""
MAX_ROWS = 10**6
"""The most rows a run may record unless told otherwise (about 100 MB of table)."""


def internal_forces(specimen, material, state, q, t, dt):
    """(p, 6) internal forces and moments from DOFs q (p, 6), with the law's new state and
    the strut stresses."""
    strain = specimen.strain(q[:, :3], q[:, 3:])
    stress, state = material.update(state, strain, t, dt, specimen.struts)
    f, m = specimen.forces(stress)
    return jnp.concatenate([f, m], axis=1), state, strain, stress


def block_forces(blocks, material, states, q, t, dt):
    """``internal_forces`` over strut blocks (``integrators.blocks``): the blocks' forces
    added; their new states, strains and stresses as tuples, one entry per block."""
    parts = [internal_forces(b, material, s, q, t, dt) for b, s in zip(blocks, states)]
    f = parts[0][0]
    for part in parts[1:]:
        f = f + part[0]
    return (f, *(tuple(part[i] for part in parts) for i in (1, 2, 3)))


def elastic_energy(specimen, stress, k_el):
    """Stored elastic energy Σ A l σ·σ/(2k) over the struts (N·mm): ``stress`` (n, 3) MPa,
    ``k_el`` (n, 3) the law's elastic strut stiffness, MPa."""
    vol = specimen.struts.area * specimen.struts.l
    return 0.5 * jnp.sum(vol[:, None] * stress**2 / k_el)


def stable_time_step(specimen, material, mass, iterations: int = 200, seed: int = 0) -> float:
    """2/√λ_max of M⁻¹K with K the law's initial (elastic) stiffness, by power iteration
    (s).  ``mass`` is (p, 6): translational masses and the diagonal rotational inertias."""
    k = material.elastic_stiffness(specimen.struts)
    inv_m = 1.0 / jnp.asarray(mass)

    @jax.jit
    def apply(v):
        strain = specimen.strain(v[:, :3], v[:, 3:])
        f, m = specimen.forces(k * strain)
        return inv_m * jnp.concatenate([f, m], axis=1)

    v = jnp.asarray(np.random.default_rng(seed).normal(size=mass.shape))
    lam = 0.0
    for _ in range(iterations):
        w = apply(v)
        lam = float(jnp.vdot(v, w) / jnp.vdot(v, v))
        v = w / jnp.linalg.norm(w)
    # the Rayleigh quotient approaches λ_max from below: 2 % margin on top of it
    return 2.0 / math.sqrt(1.02 * lam)


def _strut_bad(n, stress, state):
    """(n,) True where a strut's stress or any per-strut state entry is non-finite."""
    bad = ~jnp.all(jnp.isfinite(stress), axis=1)
    for leaf in jax.tree_util.tree_leaves(state):
        if leaf.ndim and leaf.shape[0] == n and jnp.issubdtype(leaf.dtype, jnp.floating):
            bad = bad | ~jnp.all(jnp.isfinite(leaf.reshape(n, -1)), axis=1)
    return bad


@eqx.filter_jit
def _chunk(
    dt,
    damping,
    time_scale,
    t_off,
    material,
    blocks,
    carry,
    mass,
    prescribed_idx,
    prescribed_v,
    lever,
    t_ramp,
    obs_f_idx,
    obs_f_w,
    obs_q_idx,
    obs_q_w,
    k_el,
    steps: int,
    watch=None,
):
    """``steps`` (static) central-difference steps as one lax.scan (a chunk; the last,
    shorter chunk of a run compiles once more); returns the new carry and the observations and
    energies at the chunk's end.  The law sees steps × ``time_scale`` and times
    t × ``time_scale`` + ``t_off``.

    ``blocks`` is the specimen's struts as a tuple of strut blocks (``integrators.blocks``);
    the carry's law state, strains and stresses and ``k_el`` are tuples over the same blocks.

    ``prescribed_v`` is (p, 6): the driven DOFs' velocities, zero elsewhere; ``prescribed_idx``
    (k, 2) lists the prescribed (particle, dof) pairs.  ``lever`` (p, 6), zero but on a hinged
    platen's DOFs: their lever arms (mm) about the hinge, whose rotation rate ω (the carry's
    last entry, rad/s) adds lever·ω to their velocity and obeys I ω̇ = −Σ lever·f − damping·I ω,
    I = Σ m lever² (a rigid platen free to rotate; ω stays 0 without one).  ``damping`` is
    static: at 0 the step has no drag terms at all.

    ``watch`` (static) is for failure replay: -1 records, per step, whether any strut went
    non-finite and the first such strut; k >= 0 records strut k's (numbered over all
    blocks) time, strain, stress and state per step."""
    # the prescribed DOFs are set through a (p, 6) mask rather than a scatter, which keeps the
    # step's per-DOF arithmetic elementwise (no measurable change in speed on its own)
    held = jnp.zeros(mass.shape, bool).at[prescribed_idx[:, 0], prescribed_idx[:, 1]].set(True)
    inv_mass = 1.0 / mass
    inertia_hinge = jnp.sum(mass * lever**2)
    inv_hinge = jnp.where(inertia_hinge > 0, 1.0 / jnp.where(inertia_hinge > 0, inertia_hinge, 1.0), 0.0)

    def velocity_of(t):
        # prescribed velocity with a smooth (half-cosine) start over t_ramp
        s = jnp.where(t_ramp > 0, jnp.clip(t / jnp.where(t_ramp > 0, t_ramp, 1.0), 0.0, 1.0), 1.0)
        return prescribed_v * jnp.where(t_ramp > 0, 0.5 * (1 - jnp.cos(jnp.pi * s)), 1.0)

    def drag_of(v):
        return damping * mass * v

    def at_supports(a):
        return a[prescribed_idx[:, 0], prescribed_idx[:, 1]]

    def step(c, _):
        t, q, v_half, state, f_int, w_ext, w_int, w_damp, strain, stress, omega = c
        t1 = t + dt
        a = -(f_int + drag_of(v_half)) * inv_mass if damping else -f_int * inv_mass
        omega_new = omega - dt * (jnp.sum(lever * f_int) + damping * inertia_hinge * omega) * inv_hinge
        v_new = jnp.where(held, velocity_of(t + 0.5 * dt) + omega_new * lever, v_half + dt * a)
        q_new = q + dt * v_new
        f_new, state_new, strain_new, stress_new = block_forces(
            blocks, material, state, q_new, t1 * time_scale + t_off, dt * time_scale
        )
        # work of the supports: the reaction at a prescribed DOF is the internal force there
        # (plus the DOF's inertia, m a)
        inertia = at_supports(mass) * at_supports(v_new - v_half) / dt
        w_ext = w_ext + jnp.sum((0.5 * (at_supports(f_int) + at_supports(f_new)) + inertia) * dt * at_supports(v_new))
        # internal work Σ A l σ̄·Δε, by virtual work (ε = B q, f = Bᵀ A l σ) equal to f̄·Δq
        # over the DOFs; it and the damping work are accumulated per DOF and summed once a
        # chunk: a full reduction every step cost XLA's CPU backend more than the law
        w_int = w_int + 0.5 * (f_int + f_new) * (q_new - q)
        if damping:
            # work of the damping forces c m v on the free DOFs (the prescribed ones are
            # driven): force c m v_{n-1/2} over the step's mean velocity, the kick that removes it
            w_damp = w_damp + jnp.where(held, 0.0, dt * drag_of(v_half) * 0.5 * (v_half + v_new))
            # and of the hinge's rotational drag c I ω, spread over its DOFs as m lever² (sum: I)
            w_damp = w_damp + dt * damping * mass * lever**2 * omega * 0.5 * (omega + omega_new)
        new = (t1, q_new, v_new, state_new, f_new, w_ext, w_int, w_damp, strain_new, stress_new, omega_new)
        if watch is None:
            ys = None
        elif watch < 0:
            bad = jnp.concatenate([_strut_bad(s.shape[0], s, st) for s, st in zip(stress_new, state_new)])
            ys = (jnp.any(bad), jnp.argmax(bad))
        else:
            first = np.cumsum([0] + [s.shape[0] for s in stress_new])
            b = int(np.searchsorted(first, watch, side="right")) - 1
            k = watch - int(first[b])
            ys = (
                t1 * time_scale + t_off,
                strain_new[b][k],
                stress_new[b][k],
                jax.tree_util.tree_map(
                    lambda x: x[k] if x.ndim and x.shape[0] == stress_new[b].shape[0] else x, state_new[b]
                ),
            )
        return new, ys

    carry, ys = jax.lax.scan(step, carry, None, length=steps)
    if watch is not None:
        return carry, ys
    t, q, v, state, f_int, w_ext, w_int, w_damp, strain, stress, omega = carry
    obs = jnp.sum(f_int[obs_f_idx[..., 0], obs_f_idx[..., 1]] * obs_f_w, axis=-1) + jnp.sum(
        q[obs_q_idx[..., 0], obs_q_idx[..., 1]] * obs_q_w, axis=-1
    )
    e_el = sum(elastic_energy(b, s, k) for b, s, k in zip(blocks, stress, k_el))
    # kinetic energy at the time of q (velocity-Verlet half kick): v_{n+1/2} alone would
    # lag the elastic energy by dt/2
    v_now = jnp.where(held, velocity_of(t) + omega * lever, v - 0.5 * dt * (f_int + drag_of(v)) * inv_mass)
    e_kin = 0.5 * jnp.sum(mass * v_now**2)
    w_int = jnp.sum(w_int)
    energies = jnp.stack([w_ext, e_el, e_kin, w_int - e_el, jnp.sum(w_damp)])
    return carry, obs, energies, _all_finite((q, stress, state))


@eqx.filter_jit
def _chunk_tangents(dt, damping, time_scale, t_off, material, d_material, blocks, carry, d_carry, *rest):
    """``_chunk`` with forward-mode derivatives: ``d_material`` and ``d_carry`` are the
    derivatives of the law and of the carry with respect to p parameters (leaves with a leading
    axis p).  Returns ``_chunk``'s outputs and the derivatives of the new carry and of the
    observations, (p, ...): one primal pass and p tangent passes of the same scan (``vmap`` of
    a ``jvp``, the primal unbatched), no tape."""

    def one(dm, dc):
        f = lambda m, c: _chunk(dt, damping, time_scale, t_off, m, blocks, c, *rest)
        return eqx.filter_jvp(f, (material, carry), (dm, dc))

    (c1, obs, energies, finite), (dc1, dobs, _, _) = jax.vmap(one, out_axes=(None, 0))(d_material, d_carry)
    return c1, obs, energies, finite, dc1, dobs


ENERGIES = (
    "external_work_Nmm",
    "elastic_energy_Nmm",
    "kinetic_energy_Nmm",
    "dissipated_energy_Nmm",
    "damping_energy_Nmm",
)
"""Energy rows of a lattice run (N·mm = mJ): work of the supports, stored elastic energy
(Σ V σ²/2k), kinetic energy, energy dissipated by the law (internal work − elastic), and
work of the mass-proportional damping.  Balance: external = the other four."""


BALANCE = ("residual_ratio", "imbalance_ratio")
"""Rows of a dynamic lattice run on its forces out of balance (``equilibrium.ratios``): the
largest free-DOF force and the net free force, each over the largest load so far.  With
inertia they are the inertia and drag forces; in ``DynamicRelaxation`` they are what the
relaxation's drag carries of the load, i.e. how far a row is from a static equilibrium."""


def _stacked(observations, names, k_idx, k_w):
    """The observations' (index, weight) entries ``k_idx``, ``k_w`` stacked and zero-padded
    to one width: ((n, width, 2) ints, (n, width) weights)."""
    width = max(len(observations[k][k_idx]) for k in names) if names else 1
    idx = np.zeros((len(names), width, 2), int)
    w = np.zeros((len(names), width))
    for r, name in enumerate(names):
        i, wt = observations[name][k_idx], observations[name][k_w]
        idx[r, : len(i)] = i
        w[r, : len(i)] = wt
    return jnp.asarray(idx), jnp.asarray(w)


def _segment(schedule, index) -> tuple:
    """(time scale, time offset) of the schedule entry that chunk ``index`` runs under."""
    return [e for e in schedule if e[0] <= index][-1][1:]


class _ExplicitSetup(eqx.Module):
    """What an explicit run holds fixed: the time step, its chunking into jitted calls and
    rows, the masses, the prescribed motion and the observations' stacked entries."""

    specimen: object
    material: object
    traced: object
    blocks: tuple
    bounds: object
    dt: float
    dt_stable: float
    n_total: int
    per_chunk: int
    per_record: int
    n_chunks: int
    names: tuple
    mass: object
    presc: object
    v_p: object
    args: tuple
    pdof: np.ndarray
    free: np.ndarray
    first: tuple


class ExplicitState(eqx.Module):
    """An explicit run after its last recorded row: the scan's carry (and its derivatives),
    the jitted calls and steps done, the largest load so far (N), the row's physical time, and
    the time schedule ((first chunk, time scale, time offset), ...): the law's time is
    t·scale + offset from each entry's chunk on."""

    run: _ExplicitSetup
    carry: tuple
    d_carry: object
    schedule: tuple
    chunk: int = 0
    done: int = 0
    peak: float = 0.0
    time: float = 0.0


class ExplicitDynamics(AbstractStepper):
    """Central-difference time stepping with lumped masses (translational mass and the
    diagonal of each particle's rotational inertia), prescribed velocities on the driven
    DOFs (zero on the held ones), optional mass-proportional damping.

    A row is one jit-compiled ``lax.scan`` per chunk of ``record_every`` steps; the
    observations (linear functionals of internal forces and displacements) and the
    energies are recorded once per chunk, and the state is checked for non-finite values.
    When it is not, the failing chunk is replayed to find the first strut that broke, its
    strain history is written as a single-strut reproducer (``integrators.failure``) and
    ``NonFiniteStateError`` names the strut, time, strain and state.

    Arguments:
        dt: time step (s of integration time); None picks ``safety`` × the stable step
            (power iteration on M⁻¹K).  A dt above the stable step raises ``ValueError``.
        safety: fraction of the stable step used when dt is None, in (0, 1].
        damping: mass-proportional damping coefficient (1/s of integration time), default 0.
        record_every: steps per chunk (one recorded row per chunk); None: about ``rows``
            rows over the protocol (short high-rate runs then still resolve their peak).
        rows: recorded rows aimed at when record_every is None (default 400).
        time_scale: physical (law) time per unit of integration time, default 1 (true
            dynamics).  With time_scale != 1 the lattice is driven through the protocol in
            duration/time_scale of integration time while the law sees the protocol's own
            times and rates: the building block of ``DynamicRelaxation``.  Recorded
            ``time_s`` is physical time.
        failure_dir: where a failure reproducer is written (default: a new temporary dir).
        retime: how a protocol's rate jump (``protocol.jump(rows) -> factor | None``, checked
            after every recorded row, fires once) is applied: False (default) refuses jumps — with
            inertia the driven end would need a velocity step; True divides ``time_scale`` by
            the factor, so the same drive maps to a factor-times faster physical loading (the
            quasi-static ``DynamicRelaxation``).
        snapshot_times: physical times (s) at which the strut strains and stresses are kept
            (at the first recorded row at or after each), returned with the final ones as
            ``Rows.snapshots``.
        blocks: number of strut blocks the step is split into (``integrators.blocks``: XLA's
            CPU backend then runs the blocks on its threads side by side; results equal to
            rounding); None (default): ``blocks.block_count`` of the struts, 1 on a GPU.  A
            specimen without ``split`` (one that is not a lattice) always runs as one block.
        refine: K divides the time step by K (default 1); ``record_every`` is per step, so K × the
            steps per row when it is given.
        chunk_steps: steps per jitted call; None (default): as many as make ``CHUNK_STRUT_STEPS``
            strut updates (at least 1), so the loop is back in Python (an interrupt, a progress
            line) about every second whatever the rows; a row is recorded every so many calls
            (``record_every`` rounded up to a whole number of equal calls).
        max_steps: the most steps a run may take (default ``MAX_STEPS``); min_rows, max_rows: the
            fewest and most rows it may record (default 1 and ``MAX_ROWS``).  A protocol, time
            step and ``record_every`` beyond them are refused (``ValueError``) before any step.
    """

    specimen_type: ClassVar[type] = AbstractLatticeSpecimen
    protocol_type: ClassVar[type] = AbstractLatticeProtocol

    dt: float | None = None
    safety: float = 0.8
    damping: float = 0.0
    record_every: int | None = 100
    rows: int = 400
    time_scale: float = 1.0
    failure_dir: str | None = None
    snapshot_times: tuple = ()
    retime: bool = False
    blocks: int | None = None
    material_tangents: object = None
    refine: int = 1
    chunk_steps: int | None = None
    max_steps: int = MAX_STEPS
    min_rows: int = 1
    max_rows: int = MAX_ROWS

    def __check_init__(self):
        check_count("refine", self.refine)
        for name in ("max_steps", "min_rows", "max_rows"):
            check_count(name, getattr(self, name))
        if self.chunk_steps is not None:
            check_count("chunk_steps", self.chunk_steps)
        if not 0 < self.safety <= 1:
            raise ValueError(f"safety = {self.safety!r} must lie in (0, 1]")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ValueError(f"damping = {self.damping!r} 1/s must be finite and >= 0")
        if not (np.isfinite(self.time_scale) and self.time_scale > 0):
            raise ValueError(f"time_scale = {self.time_scale!r} must be finite and > 0")
        if self.record_every is not None:
            check_count("record_every", self.record_every)
        check_count("rows", self.rows)
        if self.blocks is not None:
            check_count("blocks", self.blocks)

    def describe(self) -> dict:
        return {
            "kind": "explicit-central-difference",
            "dt_s": self.dt,
            "safety": self.safety,
            "damping_per_s": self.damping,
            "record_every": self.record_every,
            "time_scale": self.time_scale,
            "blocks": self.blocks,
            "refine": self.refine,
        }

    def _check_size(self, n_total: int, record_steps: int, dt: float) -> None:
        """Refuse a run longer than ``max_steps`` or recording more than ``max_rows`` or fewer
        than ``min_rows`` rows, naming what sets its length."""
        if n_total > self.max_steps:
            shorten = "raise the rate or shorten the protocol" if self.time_scale == 1.0 else "raise time_scale"
            raise RunTooLong(
                f"the run would take {n_total:.3g} steps of dt = {dt:.3g} s (integration time), more than "
                f"max_steps = {self.max_steps:.3g}: {shorten}",
                steps=n_total,
                bound=self.max_steps,
                dt=dt,
            )
        n_rows = math.ceil(n_total / record_steps)
        if n_rows > self.max_rows:
            raise ValueError(
                f"record_every = {record_steps} records {n_rows:.3g} rows over the run's {n_total:.3g} steps, "
                f"more than max_rows = {self.max_rows:.3g}: record every {math.ceil(n_total / self.max_rows)} "
                "steps or more"
            )
        if n_rows < self.min_rows:
            raise ValueError(
                f"record_every = {record_steps} records {n_rows} row(s) over the run's {n_total} steps, fewer "
                f"than {self.min_rows}: record every {max(1, n_total // self.min_rows)} steps or fewer"
            )

    def strut_blocks(self, specimen) -> tuple:
        """(blocks, bounds): the specimen's struts split as the step runs them."""
        n = specimen.struts.n
        k = block_count(n) if self.blocks is None else self.blocks
        bounds = block_bounds(n, k)
        return (specimen.split(bounds) if k > 1 else (specimen,)), bounds

    def progress_label(self) -> str:
        return "dynamic relaxation" if self.retime else "explicit"  # retime: the relaxation's steps

    def init(self, specimen, material, protocol) -> Start:
        """``protocol`` provides: ``mass`` (p, 6); ``prescribed`` (k, 2) (particle, dof) pairs
        and ``prescribed_velocity`` (k,) in mm/s (rad/s); ``duration`` (s); ``ramp`` (s);
        ``observations``: name -> (force_idx (j, 2), force_w (j,), disp_idx (j, 2), disp_w (j,));
        optionally ``stop(rows) -> bool``, checked after every recorded row."""
        mass = np.asarray(specimen.mass, dtype=float)
        s = float(self.time_scale)
        if protocol.jump is not None and not self.retime:
            raise ValueError(
                "a rate jump needs an inertia-free integrator (quasistatic, dynamic-relaxation): with inertia the "
                "driven end would need a velocity step"
            )
        law = material.init_state(specimen.struts)
        dt_stable = stable_time_step(specimen, material, mass)
        dt = (self.safety * dt_stable if self.dt is None else float(self.dt)) / self.refine
        if dt > dt_stable:
            raise ValueError(f"dt = {dt!r} s is above the stable time step {dt_stable:.4g} s of this lattice")
        if self.damping * dt >= 1.0:
            raise ValueError(f"damping = {self.damping!r} 1/s times dt = {dt:.4g} s must be < 1 (explicit drag)")
        n_total = max(1, math.ceil(protocol.duration / s / dt - 1e-9))
        record_steps = self.record_every or max(1, math.ceil(n_total / self.rows))
        self._check_size(n_total, record_steps, dt)
        chunk_max = self.chunk_steps or max(1, CHUNK_STRUT_STEPS // max(specimen.struts.n, 1))
        per_record = math.ceil(record_steps / chunk_max)  # jitted calls per recorded row
        per_chunk = math.ceil(record_steps / per_record)
        names = tuple(protocol.observations)
        traced = as_traced(material)
        p = mass.shape[0]
        blocks, bounds = self.strut_blocks(specimen)
        q0 = jnp.zeros((p, 6))
        f0, law, _, _ = block_forces(blocks, traced, split_struts(law, bounds), q0, 0.0, 0.0)
        zero = jnp.asarray(0.0)
        # (time, q, v, law states, internal forces, external work, internal work per DOF,
        #  damping work per DOF, strains, stresses, hinge rotation rate); per-strut entries are
        #  tuples over the blocks
        carry = (
            zero, q0, jnp.zeros((p, 6)), law, f0, zero, jnp.zeros((p, 6)), jnp.zeros((p, 6)),
            *(tuple(jnp.zeros((b.struts.n, 3)) for b in blocks) for _ in range(2)), zero,
        )  # fmt: skip
        presc = np.asarray(protocol.prescribed)
        pdof = 6 * presc[:, 0] + presc[:, 1]
        # the supports move through the protocol's displacements in 1/s of the time
        v_p = np.zeros((p, 6))
        v_p[tuple(presc.T)] = np.asarray(protocol.prescribed_velocity, dtype=float) * s
        lever = np.zeros((p, 6))
        if protocol.hinge is not None:
            lever[tuple(presc.T)] = np.asarray(protocol.hinge, dtype=float)
        k_el = split_struts(material.elastic_stiffness(specimen.struts), bounds)
        f_idx, f_w = _stacked(protocol.observations, names, 0, 1)
        q_idx, q_w = _stacked(protocol.observations, names, 2, 3)
        args = (jnp.asarray(lever), jnp.asarray(float(protocol.ramp) / s), f_idx, f_w, q_idx, q_w, k_el)
        run = _ExplicitSetup(
            specimen=specimen, material=material, traced=traced, blocks=blocks, bounds=bounds, dt=dt,
            dt_stable=dt_stable, n_total=n_total, per_chunk=per_chunk, per_record=per_record,
            n_chunks=math.ceil(n_total / per_chunk), names=names, mass=jnp.asarray(mass), presc=jnp.asarray(presc),
            v_p=jnp.asarray(v_p), args=args, pdof=pdof, free=np.setdiff1d(np.arange(6 * p), pdof), first=carry,
        )  # fmt: skip
        d_carry, d_first = None, None
        if self.material_tangents is not None:
            n_p = tangent_count(self.material_tangents)
            # the start is the virgin, unloaded lattice whatever the parameters: zero derivative
            d_carry = zero_tangents(carry, n_p)
            d_first = {k: np.zeros(n_p) for k in names}
        state = ExplicitState(run=run, carry=carry, d_carry=d_carry, schedule=((0, s, 0.0),))
        first = {"time_s": 0.0, **dict.fromkeys(names + ENERGIES + BALANCE, 0.0)}
        # a bar (or log lines) unasked for runs of more than 10 jitted calls
        return Start(state, first, d_first, total=n_total, long=10 * per_chunk)

    def done(self, state) -> bool:
        return state.chunk >= state.run.n_chunks

    def _run_chunk(self, run, schedule, index, carry, steps, watch=None):
        """``steps`` steps from ``carry`` as chunk ``index`` (under its schedule entry: the
        law's time is t·scale + offset)."""
        scale, off = _segment(schedule, index)
        return _chunk(
            run.dt, self.damping, scale, jnp.asarray(off), run.traced, run.blocks, carry, run.mass, run.presc,
            run.v_p, *run.args, steps, watch,
        )  # fmt: skip

    def _advance(self, state, index, carry, d_carry, steps):
        """One jitted call, with the derivatives where they are propagated: (carry, observations,
        energies, finite, d_carry, d_observations)."""
        run = state.run
        if self.material_tangents is None:
            return (*self._run_chunk(run, state.schedule, index, carry, steps), None, None)
        scale, off = _segment(state.schedule, index)
        return _chunk_tangents(
            run.dt, self.damping, scale, jnp.asarray(off), run.traced, self.material_tangents, run.blocks, carry,
            d_carry, run.mass, run.presc, run.v_p, *run.args, steps,
        )  # fmt: skip

    def step(self, state):
        """The jitted calls up to the next recorded row; a non-finite state is replayed to its
        first broken strut (``failure.locate_failure``)."""
        run = state.run
        index, carry, d_carry, done = state.chunk, state.carry, state.d_carry, state.done
        while True:
            steps = min(run.per_chunk, run.n_total - done)
            prev = carry
            carry, obs, en, finite, d_carry, d_obs = self._advance(state, index, carry, d_carry, steps)
            if not bool(finite):
                from .failure import locate_failure

                replay = functools.partial(self._run_chunk, run, state.schedule)
                raise locate_failure(
                    replay, run.first, prev, index, run.per_chunk, done, steps, run.specimen, run.material, None,
                    self.failure_dir,
                )  # fmt: skip
            done, index = done + steps, index + 1
            if index % run.per_record == 0 or index >= run.n_chunks:
                break  # a row every per_record calls
        _, scale, off = state.schedule[-1]
        time = float(carry[0]) * scale + off
        f_now = np.asarray(carry[4]).ravel()
        peak = max(state.peak, load_of(f_now, run.pdof))
        row = {
            "time_s": time,
            **{k: float(obs[r]) for r, k in enumerate(run.names)},
            **{k: float(e) for k, e in zip(ENERGIES, np.asarray(en))},
            **dict(zip(BALANCE, ratios(f_now, run.free, run.pdof, peak))),
        }
        tangents = None if d_obs is None else {k: np.asarray(d_obs[:, r]) for r, k in enumerate(run.names)}
        new = dataclasses.replace(state, carry=carry, d_carry=d_carry, chunk=index, done=done, peak=peak, time=time)
        return new, Step(row, tangents, progress=done - state.done)

    def jump(self, state, factor: float):
        """The rest of the drive ``factor`` times faster in physical time: a new time scale from
        the next chunk, the physical time continuous (``retime``)."""
        _, scale, off = state.schedule[-1]
        t_p = float(state.carry[0])
        entry = (state.chunk, scale / factor, t_p * scale + off - t_p * scale / factor)
        return dataclasses.replace(state, schedule=(*state.schedule, entry))

    def snapshot(self, state) -> Snapshot:
        strain, stress = (np.asarray(merge_struts(a, state.run.bounds)) for a in state.carry[8:10])
        return Snapshot(state.time, strain, stress)

    def finish(self, state, rows: Rows) -> Rows:
        run, carry = state.run, state.carry
        strain, stress = (np.asarray(merge_struts(a, run.bounds)) for a in carry[8:10])
        info = {
            "dt_s": run.dt,
            "dt_stable_s": run.dt_stable,
            "steps": state.done,
            "time_scales": [(e[1], e[2]) for e in state.schedule],
        }
        final = Final(np.asarray(carry[1]), merge_struts(carry[3], run.bounds), strain, stress)
        return dataclasses.replace(rows, info={**rows.info, **info}, final=final)
