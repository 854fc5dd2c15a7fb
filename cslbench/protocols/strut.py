"""Loading protocols for a strut: piecewise-linear histories of (N, M, L) strain or stress.

A ``StrutProtocol`` is the discretised history the integrator steps through: step end
times, the target value of each component at each time, and per component whether
the target is a strain (-) or a stress (MPa).  It starts from the virgin state
(time ``time[0]``, all targets zero).  Builders validate their input and raise a
``ValueError`` naming the argument, its value and the valid range.

Direction-based helpers load along a fixed coupling angle ω (docs/equations.md, Rate-independent CSL):
ε_N = ε sin ω, ε_M = ε cos ω/√α, ε_L = 0, so the effective strain is ε and its rate
the requested one.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from integrators.interfaces import AbstractStrutProtocol
from materials.files import read_text

# the names and defaults the command line reads before anything heavy is imported
from ..constants import (
    CREEP_FIRST_HELD_DAYS,
    DEFAULT_ALPHA,
    DEFAULT_MAX_STRAIN,
    DEFAULT_STRAIN_STEP,
    DIRECTIONS,
    MAX_STRAIN,
    MAX_STRUT_STEPS,
    SECONDS_PER_DAY,
)

COMPONENTS = ("N", "M", "L")
CONTROLS = ("strain", "stress")


@dataclass(frozen=True)
class StrutProtocol(AbstractStrutProtocol):
    """A discretised loading history of one strut.

    Attributes:
        time: (N+1,) strictly increasing times, s; ``time[0]`` is the virgin state.
        value: (N+1, 3) targets of (N, M, L); strain (-) or stress (MPa) by ``control``;
            ``value[0]`` is zero.
        control: per component, ``"strain"`` or ``"stress"``.
        description: JSON-ready record of how it was built.
    """

    time: np.ndarray
    value: np.ndarray
    control: tuple[str, str, str]
    description: dict = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return len(self.time) - 1

    @property
    def duration_s(self) -> float:
        return float(self.time[-1] - self.time[0])

    @property
    def shortest_step_s(self) -> float:
        # the creep laws' chains start a factor 1e-12 below the duration at the least
        return max(float(np.min(np.diff(self.time))), self.duration_s * 1e-12)

    def describe(self) -> dict:
        return {
            **self.description,
            "control": list(self.control),
            "n_steps": self.n_steps,
            "duration_s": self.duration_s,
        }


def _positive(name, value, unit=""):
    number = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and value > 0):
        shown = float(value) if number else value
        raise ValueError(f"{name} = {shown!r} must be a finite number > 0 {unit}".rstrip())
    return float(value)


def _count(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} = {value!r} must be an integer >= 1")
    return int(value)


def _control(control):
    if isinstance(control, str):
        control = (control,) * 3
    control = tuple(control)
    if len(control) != 3 or any(c not in CONTROLS for c in control):
        raise ValueError(f"control = {control!r} must be 3 entries, each one of {CONTROLS}")
    return control


def history(times, values, control="strain", *, steps_per_segment=100, description=None) -> StrutProtocol:
    """A piecewise-linear history through breakpoints, each segment cut into equal steps.

    Arguments:
        times: (K,) strictly increasing breakpoint times, s, K >= 2.
        values: (K, 3) breakpoint targets of (N, M, L); the first row must be zero
            (histories start from the virgin strut).
        control: ``"strain"``, ``"stress"``, or one of them per component.
        steps_per_segment: int >= 1, or a (K-1,) sequence of them.
    """
    control = _control(control)
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if times.ndim != 1 or times.size < 2:
        raise ValueError(f"times has shape {times.shape}; it must be 1-D with at least 2 breakpoints")
    if values.shape != (times.size, 3):
        raise ValueError(f"values has shape {values.shape}; it must be (len(times), 3) = ({times.size}, 3)")
    if not np.all(np.isfinite(times)) or not np.all(np.isfinite(values)):
        raise ValueError("times and values must be finite")
    if np.any(np.diff(times) <= 0):
        k = int(np.argmax(np.diff(times) <= 0))
        raise ValueError(
            f"times must be strictly increasing: times[{k + 1}] = {times[k + 1]:g} s <= times[{k}] = {times[k]:g} s"
        )
    if np.any(values[0] != 0):
        raise ValueError(f"values[0] = {values[0].tolist()!r} must be zero: a history starts from the virgin state")
    counts = np.broadcast_to(np.asarray(steps_per_segment), (times.size - 1,))
    for c in counts:
        _count("steps_per_segment", c.item() if hasattr(c, "item") else c)
    if int(counts.sum()) > MAX_STRUT_STEPS:
        raise ValueError(
            f"steps_per_segment = {steps_per_segment if np.ndim(steps_per_segment) == 0 else 'these counts'} "
            f"gives {int(counts.sum()):.3g} steps over the {counts.size} segments, more than {MAX_STRUT_STEPS:.3g} "
            "(a row each): fewer steps per segment"
        )
    t_parts, v_parts = [times[:1]], [values[:1]]
    for k, c in enumerate(counts):
        w = np.arange(1, int(c) + 1) / int(c)
        t_parts.append(times[k] + w * (times[k + 1] - times[k]))
        v_parts.append(values[k] + w[:, None] * (values[k + 1] - values[k]))
    desc = {"kind": "history", "breakpoints_s": times.tolist(), "breakpoint_values": values.tolist()}
    return StrutProtocol(np.concatenate(t_parts), np.concatenate(v_parts), control, description or desc)


def direction_angle(direction) -> float:
    """ω (rad) from a name in ``DIRECTIONS`` or a number of radians in [-π/2, π/2]."""
    if isinstance(direction, str):
        if direction not in DIRECTIONS:
            raise ValueError(f"direction = {direction!r} must be one of {sorted(DIRECTIONS)} or an angle in rad")
        return DIRECTIONS[direction]
    omega = float(direction)
    if not (-math.pi / 2 - 1e-12 <= omega <= math.pi / 2 + 1e-12):
        raise ValueError(f"direction = {omega!r} rad must lie in [-pi/2, pi/2]")
    return omega


def steps_for(strain, strain_step) -> np.ndarray:
    """Steps of about ``strain_step`` each over the (effective) strain increment(s) ``strain``:
    at least one, and exactly strain/strain_step when that is whole (to round-off)."""
    return np.maximum(1, np.ceil(np.asarray(strain) / strain_step - 1e-9)).astype(int)


def strain_direction(omega: float, alpha: float) -> np.ndarray:
    """Unit-effective-strain vector (N, M, L) at coupling angle ω: (sin ω, cos ω/√α, 0)."""
    if not (0 < alpha <= 1):
        raise ValueError(f"alpha = {alpha!r} must lie in (0, 1]")
    return np.array([math.sin(omega), math.cos(omega) / math.sqrt(alpha), 0.0])


def effective_path(
    direction,
    rates,
    strains,
    *,
    alpha=DEFAULT_ALPHA,
    strain_step=DEFAULT_STRAIN_STEP,
    kind="effective-path",
    extra=None,
) -> StrutProtocol:
    """Strain-controlled path along ω through effective strains ``strains`` (first 0),
    each segment run at its own effective strain rate ``rates[k]`` (1/s, > 0), with
    about ``strain_step`` effective strain per step."""
    omega = direction_angle(direction)
    strain_step = _positive("strain_step", strain_step)
    strains = np.asarray(strains, dtype=float)
    rates = [_positive("rate", r, "1/s") for r in np.atleast_1d(rates)]
    if np.any(strains < 0):
        raise ValueError(f"effective strains {strains.tolist()} must be >= 0")
    seg = np.abs(np.diff(strains))
    if np.any(seg == 0):
        raise ValueError(f"consecutive effective strains must differ: {strains.tolist()}")
    times = np.concatenate([[0.0], np.cumsum(seg / np.asarray(rates))])
    values = strains[:, None] * strain_direction(omega, alpha)
    steps = steps_for(seg, strain_step)
    desc = {
        "kind": kind,
        "direction_rad": omega,
        "alpha": alpha,
        "rates_per_s": rates,
        "effective_strains": strains.tolist(),
        "strain_step": strain_step,
        **(extra or {}),
    }
    return history(times, values, "strain", steps_per_segment=steps, description=desc)


def monotonic(
    direction, rate, *, max_strain=DEFAULT_MAX_STRAIN, alpha=DEFAULT_ALPHA, strain_step=DEFAULT_STRAIN_STEP
) -> StrutProtocol:
    """Monotonic loading at constant effective strain rate ``rate`` (1/s) along ω up to the
    effective strain ``max_strain``."""
    max_strain = _positive("max_strain", max_strain)
    return effective_path(direction, [rate], [0.0, max_strain], alpha=alpha, strain_step=strain_step, kind="monotonic")


def cyclic(
    direction, rate, peaks, *, unload_to=0.0, alpha=DEFAULT_ALPHA, strain_step=DEFAULT_STRAIN_STEP
) -> StrutProtocol:
    """Unload-reload cycles: load to each effective strain in ``peaks`` (increasing, > 0),
    unloading to the effective strain ``unload_to`` (>= 0, below the first peak) between them,
    all at the effective strain rate ``rate`` (1/s)."""
    peaks = np.atleast_1d(np.asarray(peaks, dtype=float))
    if peaks.size < 1 or np.any(peaks <= 0) or np.any(np.diff(peaks) <= 0):
        raise ValueError(f"peaks = {peaks.tolist()} must be positive and increasing")
    if not (0 <= unload_to < peaks[0]):
        raise ValueError(f"unload_to = {unload_to!r} must lie in [0, peaks[0]) = [0, {peaks[0]!r})")
    path = [0.0]
    for k, p in enumerate(peaks):
        path.append(p)
        if k < peaks.size - 1:
            path.append(unload_to)
    return effective_path(
        direction,
        [rate] * (len(path) - 1),
        path,
        alpha=alpha,
        strain_step=strain_step,
        kind="cyclic",
        extra={"unload_to": unload_to},
    )


def rate_jump(
    direction,
    rate,
    factor,
    jump_strain,
    *,
    max_strain=DEFAULT_MAX_STRAIN,
    alpha=DEFAULT_ALPHA,
    strain_step=DEFAULT_STRAIN_STEP,
) -> StrutProtocol:
    """Monotonic loading at ``rate`` (1/s) to ``jump_strain``, then at ``factor * rate`` to
    ``max_strain``: the seed's rate-jump experiment at strut level."""
    factor = _positive("factor", factor)
    jump_strain = _positive("jump_strain", jump_strain)
    max_strain = _positive("max_strain", max_strain)
    if jump_strain >= max_strain:
        raise ValueError(f"jump_strain = {jump_strain!r} must be < max_strain = {max_strain!r}")
    return effective_path(
        direction,
        [rate, _positive("rate", rate) * factor],
        [0.0, jump_strain, max_strain],
        alpha=alpha,
        strain_step=strain_step,
        kind="rate-jump",
        extra={"factor": factor},
    )


def from_csv(path, *, steps_per_segment=100) -> StrutProtocol:
    """A history from a CSV file with a ``time_s`` column and, per component X in N, M, L,
    either ``strain_X`` (strain-controlled) or ``stress_X_MPa`` (stress-controlled)."""
    text = read_text(path, "history", "history file")
    path = Path(path)
    try:
        df = pd.read_csv(io.StringIO(text))
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        # pandas says "Expected 2 fields in line 3, saw 3": the line is the file's own
        raise ValueError(
            f"history file {str(path)!r}: {str(err).removeprefix('Error tokenizing data. C error: ')}"
        ) from None
    header = [c.strip() for c in text.splitlines()[0].split(",")] if text.strip() else []
    twice = sorted({c for c in header if header.count(c) > 1})
    if twice:  # pandas would rename the second one (time_s.1)
        raise ValueError(f"history file {str(path)!r} has the column(s) {twice} more than once")
    if "time_s" not in df:
        raise ValueError(f"history file {str(path)!r} has no time_s column (columns: {list(df.columns)})")
    known = {"time_s"} | {f"{k}_{c}" for c in COMPONENTS for k in ("strain",)} | {f"stress_{c}_MPa" for c in COMPONENTS}
    if set(df.columns) - known:
        raise ValueError(
            f"history file {str(path)!r} has unknown column(s) {sorted(set(df.columns) - known)}; "
            f"valid: time_s and per component X in {list(COMPONENTS)} strain_X or stress_X_MPa"
        )
    if len(df) < 2:
        raise ValueError(f"history file {str(path)!r} has {len(df)} row(s); a history needs at least 2 (from t = 0)")
    cols, control = [], []
    for comp in COMPONENTS:
        have = [c for c in (f"strain_{comp}", f"stress_{comp}_MPa") if c in df]
        if len(have) != 1:
            raise ValueError(
                f"history file {str(path)!r} needs exactly one of strain_{comp}, stress_{comp}_MPa (found {have})"
            )
        cols.append(have[0])
        control.append("strain" if have[0].startswith("strain") else "stress")
    # name the file and its line (the header is line 1) for the problems history() would find
    values = df[["time_s", *cols]].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    bad = ~np.all(np.isfinite(values), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"history file {str(path)!r}, line {k + 2}: every value must be a finite number")
    strains = np.array([c.startswith("strain") for c in cols])
    if strains.any() and np.abs(values[:, 1:][:, strains]).max() > MAX_STRAIN:
        k = int(np.argmax(np.abs(values[:, 1:][:, strains]).max(axis=1) > MAX_STRAIN))
        raise ValueError(
            f"history file {str(path)!r}, line {k + 2}: a strain beyond {MAX_STRAIN:g} (100 %) is outside the "
            "model's small-strain kinematics"
        )
    steps = np.diff(values[:, 0])
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise ValueError(
            f"history file {str(path)!r}, line {k + 2}: time_s = {values[k, 0]:g} s must be larger than "
            f"the line before ({values[k - 1, 0]:g} s)"
        )
    if np.any(values[0, 1:] != 0):
        raise ValueError(
            f"history file {str(path)!r}, line 2: the first row must be zero (a history starts from the virgin strut)"
        )
    return history(
        df["time_s"].to_numpy(),
        df[cols].to_numpy(),
        tuple(control),
        steps_per_segment=steps_per_segment,
        description={"kind": "history-file", "file": str(path)},
    )


def hold_stress(protocol: StrutProtocol, control, value=0.0) -> StrutProtocol:
    """The same protocol with the components marked ``"stress"`` in ``control`` switched
    to stress control, held at ``value`` (MPa) after the virgin first row (e.g. tension
    with free shear: ``("strain", "stress", "stress")``)."""
    control = _control(control)
    mask = np.array([c == "stress" for c in control])
    if not mask.any():
        return protocol
    values = protocol.value.copy()
    values[1:, mask] = float(value)
    new_control = tuple("stress" if m else c for m, c in zip(mask, protocol.control))
    desc = {**protocol.description, "held_stress_MPa": {k: float(value) for k, m in zip(COMPONENTS, mask) if m}}
    return StrutProtocol(protocol.time, values, new_control, desc)


DEFAULT_CREEP_START_S = CREEP_FIRST_HELD_DAYS * SECONDS_PER_DAY
"""First recorded time after loading for creep and relaxation, s (10⁻⁶ day)."""


def _held(duration_s, start_s, ramp_s, per_decade):
    duration_s = _positive("duration_s", duration_s, "s")
    start_s = _positive("start_s", start_s, "s")
    ramp_s = _positive("ramp_s", ramp_s, "s")
    per_decade = _count("per_decade", per_decade)
    if not ramp_s < start_s < duration_s:
        raise ValueError(f"need ramp_s < start_s < duration_s, got {ramp_s!r}, {start_s!r}, {duration_s!r} s")
    decades = math.log10(duration_s / start_s)
    return np.concatenate(
        [
            [0.0, ramp_s],
            np.logspace(math.log10(start_s), math.log10(duration_s), max(2, int(math.ceil(decades * per_decade)) + 1)),
        ]
    )


def creep(stress_MPa, duration_s, *, component="N", start_s=DEFAULT_CREEP_START_S, ramp_s=None, per_decade=20):
    """Creep: the stress ``stress_MPa`` on ``component`` (N, M or L) applied over ``ramp_s``
    (default start_s/1000) and held for ``duration_s`` after loading; the other strain
    components held at zero. Output times log-spaced from ``start_s``, ``per_decade`` a decade."""
    if component not in COMPONENTS:
        raise ValueError(f"component = {component!r} must be one of {COMPONENTS}")
    if isinstance(stress_MPa, bool) or not (
        isinstance(stress_MPa, (int, float)) and math.isfinite(stress_MPa) and stress_MPa != 0
    ):
        raise ValueError(f"stress_MPa = {stress_MPa!r} must be a finite non-zero number, MPa")
    times = _held(duration_s, start_s, start_s * 1e-3 if ramp_s is None else ramp_s, per_decade)
    k = COMPONENTS.index(component)
    values = np.zeros((times.size, 3))
    values[1:, k] = stress_MPa
    control = tuple("stress" if i == k else "strain" for i in range(3))
    desc = {"kind": "creep", "stress_MPa": stress_MPa, "component": component, "duration_s": duration_s}
    return history(times, values, control, steps_per_segment=1, description=desc)


def relaxation(strain, duration_s, *, component="N", start_s=DEFAULT_CREEP_START_S, ramp_s=None, per_decade=20):
    """Relaxation: the strain ``strain`` on ``component`` imposed over ``ramp_s`` and held
    for ``duration_s``; the other components held at zero strain."""
    if component not in COMPONENTS:
        raise ValueError(f"component = {component!r} must be one of {COMPONENTS}")
    if not (isinstance(strain, (int, float)) and math.isfinite(strain) and strain != 0):
        raise ValueError(f"strain = {strain!r} must be a finite non-zero number")
    times = _held(duration_s, start_s, start_s * 1e-3 if ramp_s is None else ramp_s, per_decade)
    values = np.zeros((times.size, 3))
    values[1:, COMPONENTS.index(component)] = strain
    desc = {"kind": "relaxation", "strain": strain, "component": component, "duration_s": duration_s}
    return history(times, values, "strain", steps_per_segment=1, description=desc)


def constant_rate(direction, duration_s, max_strain, *, alpha=DEFAULT_ALPHA, strain_step=DEFAULT_STRAIN_STEP):
    """Monotonic loading to the effective strain ``max_strain`` in ``duration_s`` (s): the
    rate is max_strain/duration.  The loading duration sets the Maxwell parameters."""
    duration_s = _positive("duration_s", duration_s, "s")
    max_strain = _positive("max_strain", max_strain)
    pr = monotonic(direction, max_strain / duration_s, max_strain=max_strain, alpha=alpha, strain_step=strain_step)
    return StrutProtocol(
        pr.time, pr.value, pr.control, {**pr.description, "kind": "constant-rate", "t_load_s": duration_s}
    )
