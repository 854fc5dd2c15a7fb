"""The one loop (``integrators.loop.run_loop``) on a stepper whose every row is known in
advance: a clock that records t and 2t, so each rule of the loop (snapshots, the jump fired
once, the stop, an interrupt, a failure after rows, the derivative rows) has an exact answer."""

import dataclasses
from typing import ClassVar

import equinox as eqx
import numpy as np
import pytest

import materials
from integrators import ConvergenceError, Rows
from integrators.loop import AbstractStepper, Start, Step
from integrators.rows import Snapshot


class _Clock(eqx.Module):
    n: int
    t: float = 0.0
    rate: float = 1.0
    k: int = 0


class _Protocol:
    """A protocol of ``steps`` steps of 1 s, with optional events."""

    def __init__(self, steps, stop=None, jump=None):
        self.steps, self.stop, self.jump = steps, stop, jump


class ClockStepper(AbstractStepper):
    """Row k: time_s = the physical time (steps of 1 s, ``rate`` s after a jump), x = 2 t;
    d x / d p = (1, k).  ``interrupt_at``/``fail_at``: a KeyboardInterrupt raised in step k, a
    failure returned after the row of step k."""

    specimen_type: ClassVar[type] = object
    protocol_type: ClassVar[type] = _Protocol
    snapshot_times: tuple = ()
    interrupt_at: int | None = None
    fail_at: int | None = None

    def init(self, specimen, material, protocol):
        return Start(_Clock(protocol.steps), {"time_s": 0.0, "x": 0.0}, {"x": np.zeros(2)}, total=protocol.steps)

    def done(self, state):
        return state.k >= state.n

    def step(self, state):
        k = state.k + 1
        if k == self.interrupt_at:
            raise KeyboardInterrupt
        new = dataclasses.replace(state, t=state.t + state.rate, k=k)
        error = ConvergenceError(f"step {k} failed") if k == self.fail_at else None
        return new, Step({"time_s": new.t, "x": 2 * new.t}, {"x": np.array([1.0, k])}, error=error)

    def jump(self, state, factor):
        return dataclasses.replace(state, rate=state.rate * factor)

    def snapshot(self, state):
        return Snapshot(state.t, np.full((1, 3), state.t), np.zeros((1, 3)))

    def describe(self):
        return {"kind": "clock"}


LAW = materials.Elastic(materials.load_parameters().csl)


def _run(stepper, protocol):
    return stepper.integrate(object(), LAW, protocol, progress=False)


def test_rows_of_a_whole_run():
    rows = _run(ClockStepper(snapshot_times=(2.5, 2.7, 4.0)), _Protocol(5))
    assert isinstance(rows, Rows) and rows.stop_reason == "end" and rows.interrupted is None
    np.testing.assert_array_equal(rows["time_s"], [0, 1, 2, 3, 4, 5])
    np.testing.assert_array_equal(rows["x"], 2 * rows["time_s"])
    # the first row at or after each time, both 2.5 and 2.7 at t = 3; the final state last
    assert [s.time_s for s in rows.snapshots] == [3.0, 3.0, 4.0, 5.0]
    np.testing.assert_array_equal(rows.tangents["x"], [[0, 0], [1, 1], [1, 2], [1, 3], [1, 4], [1, 5]])


def test_the_jump_fires_once_and_the_stop_ends_the_run():
    fired = []

    def jump(rows):
        if rows["time_s"][-1] >= 2:
            fired.append(len(rows["time_s"]))
            return 10.0
        return None

    rows = _run(ClockStepper(), _Protocol(100, stop=lambda r: r["x"][-1] > 50, jump=jump))
    assert fired == [3]  # asked once it held, never again
    # 1 s steps to t = 2, then 10 s steps: the stop holds at t = 32 (x = 64)
    np.testing.assert_array_equal(rows["time_s"], [0, 1, 2, 12, 22, 32])
    assert rows.stop_reason == "stop"


def test_an_interrupt_keeps_the_rows_before_it():
    rows = _run(ClockStepper(interrupt_at=4), _Protocol(10))
    assert rows.stop_reason == "interrupted" and rows.interrupted == "SIGINT"
    np.testing.assert_array_equal(rows["time_s"], [0, 1, 2, 3])
    assert rows.tangents["x"].shape == (4, 2)
    assert rows.snapshots[-1].time_s == 3.0  # the state it stopped in


def test_a_failure_carries_the_rows_computed_before_it():
    with pytest.raises(ConvergenceError, match="step 3 failed") as info:
        _run(ClockStepper(fail_at=3), _Protocol(10))
    partial = info.value.partial
    assert isinstance(partial, Rows) and partial.stop_reason == "failed"
    np.testing.assert_array_equal(partial["time_s"], [0, 1, 2, 3])  # the failing step's own row was computed
    assert partial.tangents["x"].shape == (4, 2)


def test_the_loop_checks_its_arguments_first():
    with pytest.raises(TypeError, match="material"):
        ClockStepper().integrate(object(), "not a law", _Protocol(1))
    with pytest.raises(TypeError, match="protocol"):
        ClockStepper().integrate(object(), LAW, object())


def test_rows_refuses_an_unknown_stop_reason():
    with pytest.raises(ValueError, match="stop_reason"):
        Rows(columns={"time_s": np.zeros(1)}, stop_reason="done")
