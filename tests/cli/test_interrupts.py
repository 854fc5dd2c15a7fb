"""An interrupted run is a marked partial run: SIGINT or SIGTERM during a lattice run stops it
at the next step, writes the rows so far with ``"interrupted": true`` in meta.json, says so on
stderr and exits with 130."""

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

RUN = [
    "lattice",
    "run",
    "--specimen",
    "prism",
    "--mode",
    "tension",
    "--law",
    "csl-rate",
    "--rate",
    "1e-2",
    "--particles-scale",
    "0.1",
    "--snapshots",
    "0",
]


def _cslbench(*args) -> list[str]:
    """The command that runs ``cslbench *args`` with SIGINT raising KeyboardInterrupt, as a
    terminal gives it: a suite started in the background of a shell without job control runs
    its children with SIGINT ignored, and a run would then go on to its end.  (Set in the
    child's own Python, not in a function run between fork and exec: forking the multithreaded
    JAX test process to run Python code before exec can deadlock.)"""
    code = (
        "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        f"sys.argv = ['cslbench', *{list(args)!r}]; runpy.run_module('cslbench', run_name='__main__')"
    )
    return [sys.executable, "-c", code]


def _interrupt(tmp_path, extra, sig, settle_s):
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        _cslbench(*RUN, *extra, "--out", str(out)),
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    start = time.monotonic()
    lines = []
    # wait for the first progress line: a chunk of steps has been computed and recorded, so
    # the interrupt finds rows to keep however slow the machine is at compiling
    for line in proc.stderr:
        lines.append(line)
        if " steps (" in line:
            break
        assert time.monotonic() - start < 300, "".join(lines)
    time.sleep(settle_s)
    proc.send_signal(sig)
    stdout, rest = proc.communicate(timeout=300)
    return proc.returncode, out, "".join(lines) + rest


@pytest.mark.parametrize(
    "sig, extra",
    [
        (signal.SIGINT, ["--integrator", "explicit", "--max-strain", "1e-3", "--record-every", "200"]),
        # the same path through the load-stepping loop and the SIGTERM handler: slow
        pytest.param(
            signal.SIGTERM,
            ["--integrator", "newton", "--steps", "4000", "--max-strain", "2e-4"],
            marks=pytest.mark.slow,
        ),
    ],
    ids=["sigint-explicit", "sigterm-newton"],
)
def test_interrupted_lattice_run_keeps_its_rows(tmp_path, sig, extra):
    rc, out, err = _interrupt(tmp_path, extra, sig, settle_s=0.5)
    assert rc == 130, err
    name = "SIGINT" if sig == signal.SIGINT else "SIGTERM"
    assert f"interrupted ({name})" in err and "Traceback" not in err
    meta = json.loads((out / "meta.json").read_text())
    assert meta["interrupted"] is True and meta["interrupted_reason"] == name
    rows = pd.read_csv(out / "results.csv")
    # only complete rows: no column cut short by the interrupt
    assert 1 <= len(rows) and rows["time_s"].is_monotonic_increasing and rows.notna().all().all()
    # a partial run: it stopped before the end of the loading (1e-3 / 1e-2 = 0.1 s, 2e-4 / 1e-2 = 0.02 s)
    assert rows["time_s"].iloc[-1] < float(meta["protocol"]["duration_s"]) * (1 - 1e-9)
    assert not (out / ".cslbench.lock").exists()


def test_an_interrupted_demo_keeps_its_finished_runs(tmp_path, capsys, monkeypatch):
    """An interrupt between two of the demo's runs (here: as the third starts) keeps the two
    finished ones, marks the job interrupted and exits 130."""
    from cslbench.cli import main
    from cslbench.jobs import compare

    real, calls = compare.run, []

    def run(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt("SIGINT")
        return real(*args, **kwargs)

    monkeypatch.setattr(compare, "run", run)
    out = tmp_path / "demo"
    assert main(["demo", "--no-figure", "--out", str(out)]) == 130
    assert "interrupted (SIGINT)" in capsys.readouterr().err
    meta = json.loads((out / "meta.json").read_text())
    assert meta["interrupted"] is True
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 2  # the two finished runs, whole
    assert pd.read_csv(out / "results.csv").groupby(["law", "rate_per_s"]).ngroups == 2


def test_a_run_stopped_by_the_physics_has_written_the_rows_it_names(tmp_path, capsys):
    """A stress history the strut cannot carry stops the run (exit 3); the message says the
    rows so far are in DIR, and they are."""
    from cslbench.cli import main

    h = tmp_path / "h.csv"
    h.write_text("time_s,stress_N_MPa,strain_M,strain_L\n0,0,0,0\n1,100,0,0\n")
    out = tmp_path / "o"
    assert main(["strut", "--law", "csl", "--history", str(h), "--out", str(out)]) == 3
    assert f"the rows up to the last converged step are in {out}" in capsys.readouterr().err
    rows = pd.read_csv(out / "results.csv")
    assert len(rows) >= 2 and rows["stress_N_MPa"].max() > 1.0


@pytest.mark.slow  # a minute: the lattice, the compile, a progress line
@pytest.mark.parametrize(
    "extra",
    [
        ["--integrator", "explicit", "--rate", "3e-6", "--max-strain", "1e-4"],
        ["--integrator", "dynamic-relaxation", "--periods", "2e5", "--max-strain", "1e-4"],
    ],
    ids=["explicit", "dynamic-relaxation"],
)
def test_a_run_of_long_rows_can_be_stopped(tmp_path, extra):
    """Runs whose rows are 2e5 steps apart answer SIGINT with exit 130 and no traceback; the
    time it took is printed (-s). That the loop returns to Python every chunk is asserted by
    test_explicit.py::test_the_step_loop_returns_to_python_in_bounded_chunks."""
    out = tmp_path / "run"
    proc = subprocess.Popen(
        _cslbench(*RUN, *extra, "--out", str(out)),
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    for line in proc.stderr:  # the first progress line: the loop is running
        if " steps (" in line:
            break
    proc.send_signal(signal.SIGINT)
    start = time.monotonic()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    print(f"stopped {time.monotonic() - start:.1f} s after SIGINT")


def test_an_interrupt_between_two_strut_rates_keeps_the_first(tmp_path, capsys, monkeypatch):
    """`strut` with two rates, interrupted as the second starts (in its compile, say): the
    first rate's rows are written, meta.json marks the job interrupted, exit 130."""
    import cslbench.jobs.strut as job
    from cslbench.cli import main

    real, calls = job.run, []

    def run(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt("SIGTERM")
        return real(*args, **kwargs)

    monkeypatch.setattr(job, "run", run)
    out = tmp_path / "s"
    argv = ["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3", "1e-2", "--max-strain", "2e-4"]
    assert main([*argv, "--no-figure", "--out", str(out)]) == 130
    assert "interrupted (SIGTERM)" in capsys.readouterr().err
    rows = pd.read_csv(out / "results.csv")
    assert rows["rate_per_s"].unique().tolist() == [1e-3]
    meta = json.loads((out / "meta.json").read_text())
    assert meta["interrupted"] is True and meta["runs"][-1]["rows"] == 0


def test_a_calibration_interrupted_before_its_first_evaluation_says_what_a_rerun_reads(tmp_path):
    """Before its first evaluation a fit has written no evaluation; a rerun reads the runs that
    finished on Dask workers (complete ``cache/runs`` entries, a damaged one not counted), and
    starts afresh where there are none (runs in this process are cached only as a whole
    evaluation)."""
    from cslbench.cli import _runs_kept
    from cslbench.jobs.sweep import CHECKSUMS, _checksums

    assert _runs_kept(tmp_path) == "a rerun starts afresh"
    runs = tmp_path / "cache" / "runs"
    for name in ("a", "b", "damaged"):
        (runs / name).mkdir(parents=True)
        (runs / name / "results.csv").write_text("t\n0\n")
        (runs / name / CHECKSUMS).write_text(json.dumps(_checksums(runs / name)))
    (runs / "damaged" / "results.csv").write_text("t\n1\n")
    assert _runs_kept(tmp_path) == "the same command resumes from its 2 finished runs"


def test_a_process_spawned_from_the_command_ignores_sigint_from_its_start(tmp_path):
    """A Ctrl-C reaches the whole process group, a local Dask worker that is still starting
    included, and there it printed a KeyboardInterrupt traceback.  A process spawned from the
    command imports the command's main module as ``__mp_main__`` before it runs anything else:
    from there it ignores SIGINT, while the command itself keeps it."""
    script = tmp_path / "main.py"
    script.write_text(
        "import multiprocessing, signal\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)  # a terminal's, whatever the suite's\n"
        "import cslbench.cli\n\n\n"
        "def probe(q):\n"
        "    q.put(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)\n\n\n"
        "if __name__ == '__main__':\n"
        "    ctx = multiprocessing.get_context('spawn')\n"
        "    q = ctx.Queue()\n"
        "    p = ctx.Process(target=probe, args=(q,))\n"
        "    p.start()\n"
        "    print(q.get(timeout=120), signal.getsignal(signal.SIGINT) is signal.default_int_handler)\n"
        "    p.join()\n"
    )
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.stdout.split() == ["True", "True"], proc.stdout + proc.stderr


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the dropped interrupt
def test_an_interrupt_that_python_drops_still_stops_the_run(tmp_path, capsys, monkeypatch):
    """A signal handler's KeyboardInterrupt raised inside a garbage-collection callback (JAX
    registers one) is printed as "Exception ignored" and dropped: a ``study dif`` given Ctrl-C
    went on to its end so.  The command line's handler records the interrupt
    first, and the run stops at its next step all the same: exit 130, its rows kept."""
    import gc

    from cslbench import cli
    from integrators import progress

    fired, dropped = [], []

    def callback(phase, info):
        if phase == "start" and not fired:
            fired.append(phase)
            cli._on_signal(signal.SIGINT, None)  # its KeyboardInterrupt is dropped by gc

    real = progress.Progress.update

    def update(self, steps):
        if self.done and not fired:  # after the first chunk of steps: a collection in the run
            gc.callbacks.append(callback)
            try:
                gc.collect()
                dropped.append(True)  # gc.collect() returned: the interrupt raised in it is gone
            finally:
                gc.callbacks.remove(callback)
        real(self, steps)

    monkeypatch.setattr(progress.Progress, "update", update)
    out = tmp_path / "strut"
    rc = cli.main(["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3", "--out", str(out)])
    err = capsys.readouterr().err
    assert fired and dropped  # the interrupt was raised, and dropped
    assert rc == 130 and "interrupted (SIGINT)" in err, err
    meta = json.loads((out / "meta.json").read_text())
    assert meta["interrupted"] is True and meta["interrupted_reason"] == "SIGINT"
    assert 1 <= len(pd.read_csv(out / "results.csv"))


def test_a_sweep_waiting_for_its_runs_raises_an_interrupt_that_python_dropped(tmp_path):
    """The sweep waits for its runs in short waits and raises, between them, an interrupt the
    command line's handler recorded but Python dropped (``integrators.interrupts``)."""
    from helpers import tiny_lattice_run

    from cslbench.jobs.sweep import sweep_options
    from cslbench.spec import LatticeTest
    from integrators import interrupts

    interrupts.request("SIGINT")
    try:
        with pytest.raises(KeyboardInterrupt, match="SIGINT"):
            sweep_options(LatticeTest, [tiny_lattice_run(steps=2)], tmp_path / "cache", processes=False)
    finally:
        interrupts.clear()


def test_a_strut_run_interrupted_before_its_stress_left_zero_keeps_its_rows(tmp_path, capsys, monkeypatch):
    """Interrupted before its first loaded row (in its first compile, say), a ``strut`` run with
    a rate has rows of zero stress only, whose panel draws no line: the figure used to label
    the line that was not there (IndexError, exit 1, nothing written).  Now exit 130, the rows
    and the figure written, meta.json marked."""
    import cslbench.jobs.strut as job
    from cslbench.cli import main
    from cslbench.io.results import Result

    real = job.run

    def run(*args, **kwargs):
        res = real(*args, **kwargs)
        return Result(res.data.iloc[:1], {**res.meta, "interrupted": True, "interrupted_reason": "SIGINT"})

    monkeypatch.setattr(job, "run", run)
    out = tmp_path / "s"
    argv = ["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3", "--max-strain", "2e-4"]
    assert main([*argv, "--out", str(out)]) == 130, capsys.readouterr().err
    assert "interrupted (SIGINT)" in capsys.readouterr().err
    rows = pd.read_csv(out / "results.csv")
    assert len(rows) == 1 and (rows["effective_stress_MPa"] == 0).all()
    assert json.loads((out / "meta.json").read_text())["interrupted"] is True
    assert (out / "curves.png").stat().st_size > 0
