"""The calibration's problem: the targets as a function of the free parameters' logarithms,
each evaluation (values, or values and Jacobian) from the targets' lattice runs, in this process
or on the Dask sweep, and cached on disk so that an interrupted fit resumes (``Problem``)."""

import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from integrators.base import check_count
from integrators.errors import ConvergenceError, IntegrationError
from materials.free import values, with_values

from .. import cli_checks, registry
from ..constants import MAX_WORKERS, WORKERS_WHY
from ..spec.free import check_free
from .admissible import admissible_box
from .ensemble import mean_and_error
from .evaluation import Evaluation, read_entry, write_entry
from .quantities import RunRows, measure
from .targets import Target, run_key

SECANT_STEP = math.log(1.05)
"""Step in log p of the differences that give the other targets' derivatives (5 %).  A peak of
a lattice is where struts fail one after another: a jagged function of the parameters, whose
forward-mode derivative is exact for the branch it is on but does not describe the response
over a step of the fit where a step snapped back or was accepted unconverged (measured: the
wrong sign for the strength against G_s through stepped relaxation, 10^7 MPa through dynamic
relaxation, docs/calibration.md).  The difference over 5 % is a secant across the failures."""
AT_BOUND = 1e-3
"""A free parameter within this of a bound, in log p (0.1 %), is at it: the trust-region
reflective method keeps its iterates strictly inside the bounds, and stops (xtol) a few 1e-4
short of one it is pressed against (measured: G_s 3.5e-4 above its long-strut bound)."""
BOUND_FACTOR = 10.0
"""Default bounds of a free parameter: its start value divided and multiplied by this."""


RUN_ERRORS = (ValueError, IntegrationError)
"""What a target's run may raise that makes its evaluation a failed one (its ``error``, cached)
rather than the fit's error."""


class Problem:
    """The targets, the free parameters and their bounds, the start set and the lattice
    (``particles_scale``, ``seed``, or the ensemble ``seeds``: each lattice target the mean over
    them) and the runs' ``refine``; evaluations are cached under ``cache``.

    Where the runs go: an ensemble's on the Dask sweep, ``workers`` at a time (default one a
    run, at most one a core); one seed's in this process one after another, or with
    ``workers`` > 1 on the sweep too, so that an evaluation's runs and the start's secant
    steps (``evaluate_points``) run ``workers`` at a time.  ``parallel=False``: every run in
    this process."""

    def __init__(
        self,
        targets,
        free,
        start,
        *,
        particles_scale,
        seed=0,
        seeds=None,
        bounds=None,
        cache=None,
        refine=1,
        lattices=(),
        parallel=True,
        workers=None,
    ):
        self.targets: tuple[Target, ...] = tuple(targets)
        self.parallel = bool(parallel)
        if workers is not None:
            cli_checks.count("workers", workers, maximum=MAX_WORKERS, why=WORKERS_WHY)
        self.workers = workers
        self.free = check_free(free)
        self.start = start
        self.particles_scale = float(particles_scale)
        self.seeds = (int(seed),) if seeds is None else cli_checks.seeds("seeds", seeds)
        self.seed = self.seeds[0]
        self.held_scatter = None
        check_count("refine", refine)
        self.refine = refine
        p0 = [float(v) for v in values(start, self.free)]
        bad = [(n, v) for n, v in zip(self.free, p0) if not v > 0]
        if bad:
            raise ValueError(
                f"free parameter {bad[0][0]} = {bad[0][1]!r} must be > 0 in the start set (the fit is in log-parameters)"
            )
        bounds = dict(bounds or {})
        unknown = sorted(set(bounds) - set(self.free))
        if unknown:
            raise ValueError(f"[bounds] names {unknown}, which are not free; free: {list(self.free)}")
        lo, hi = [], []
        for n, v in zip(self.free, p0):
            a, b = bounds.get(n, (v / BOUND_FACTOR, v * BOUND_FACTOR))
            if n == "csl.alpha":
                b = min(b, 1.0)
            if not a <= v <= b:
                raise ValueError(f"free parameter {n} starts at {v!r}, outside its bounds [{a!r}, {b!r}]")
            lo.append(a)
            hi.append(b)
        # the law's admissible region on the targets' lattices (``lattices``: their StrutGeometry)
        self.lower, self.upper, self.admissible = admissible_box(self.free, np.log(lo), np.log(hi), start, lattices)
        self.x0 = np.log(p0)
        self.cache = None if cache is None else Path(cache)
        self.runs = {}
        for t in self.targets:
            for inputs in t.runs():
                self.runs.setdefault(run_key(inputs), inputs)
        self.lattice_runs = 0
        # the revisions above 1 of the runs' integrators (spec.base.AbstractTest.revisions): in
        # the cache keys, so that an evaluation of an earlier revision is computed again
        self.revisions = {k: v for i in self.runs.values() for k, v in self._test(i, start).revisions().items()}
        self._cluster = None  # the fit's Dask cluster (an ensemble, or workers > 1), started by its first sweep

    def check_runs(self) -> None:
        """Every run of the targets built as its spec at the start set (so checked), and a creep
        run's held stress checked against its strut's strength there: a target that cannot run
        is the caller's ``ValueError`` naming it, before the first evaluation."""
        from ..jobs.strut_creep import held_stress_refusal

        for t in self.targets:
            for inputs in t.runs():
                test = self._test(inputs, self.start)
                refusal = held_stress_refusal(test) if inputs.get("kind") == "creep" else None
                if refusal is not None:
                    raise ValueError(f"target {t.label!r}: {refusal} (at the start set)")

    @property
    def swept(self) -> bool:
        """Whether runs went on the Dask sweep (whose cache keeps each run as it ends)."""
        return self._cluster is not None

    def close(self) -> None:
        """Close the fit's Dask cluster, if one was started (``calibrate`` does, at the end)."""
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    @property
    def goals(self) -> np.ndarray:
        return np.array([t.value for t in self.targets])

    @property
    def sqrt_weights(self) -> np.ndarray:
        return np.sqrt([t.weight for t in self.targets])

    def seeds_of(self, t: Target) -> tuple:
        """The seeds ``t`` is the mean over: its own, else the problem's; (None,) for a strut
        target (no lattice)."""
        if t.specimen == "strut":
            return (None,)
        return t.seeds or self.seeds

    def scatter_of(self, ev: Evaluation) -> np.ndarray:
        """Per target, the standard error of ``ev``'s mean over the seeds (0 where one seed)."""
        if ev.scatter is None:
            return np.zeros(len(self.targets))
        return np.nan_to_num(np.asarray(ev.scatter, float))

    def hold_scatter(self, ev: Evaluation) -> None:
        """Take the weights' scatter from the first evaluation that has one (the start): held
        fixed, so that the objective is one function of the parameters."""
        if self.held_scatter is None and ev.error is None and ev.scatter is not None:
            self.held_scatter = self.scatter_of(ev)

    def residual_scale(self) -> np.ndarray:
        """d residual / d value per target: √w / V · tol/√(tol² + (se/V)²), se the held standard
        error of a seed ensemble's mean (the factor is 1 for one seed: a target as noisy as its
        tolerance counts half).  The Jacobian of the residuals is this times the targets'."""
        scale = self.sqrt_weights / self.goals
        if self.held_scatter is not None:
            tol = np.array([t.tolerance for t in self.targets])
            scale = scale * tol / np.sqrt(tol**2 + (self.held_scatter / np.abs(self.goals)) ** 2)
        return scale

    def residuals(self, v) -> np.ndarray:
        """Weighted relative residuals (v − V) · ``residual_scale()``, √w (v/V − 1) for one
        seed; a failed evaluation counts as 10 per target."""
        r = self.residual_scale() * (np.asarray(v) - self.goals)
        return np.where(np.isfinite(r), r, 10.0)

    def met_each(self, v, scatter=None) -> list[bool]:
        """Per target, whether the value is within its tolerance of its goal, widened by its
        standard error ``scatter`` where it is a seed ensemble's mean (NaN: not met)."""
        se = np.zeros(len(self.targets)) if scatter is None else np.nan_to_num(np.asarray(scatter, float))
        dev = np.abs(np.asarray(v, float) - self.goals)
        return [bool(d <= t.tolerance * abs(t.value) + e) for d, e, t in zip(dev, se, self.targets)]

    def met(self, v, scatter=None) -> bool:
        return all(self.met_each(v, scatter))

    def parameters(self, x):
        return with_values(self.start, self.free, [float(v) for v in np.exp(x)])

    # --- evaluations -------------------------------------------------------------------
    def _test(self, inputs, ps, differentiate=(), seed=None):
        """The spec of one of the targets' runs (``Target.runs()``) with the set ``ps``: a
        ``LatticeTest`` on the calibration's lattice (``seed``, default the first; its scale) or
        a strut ``CreepTest``."""
        inputs = dict(inputs)
        kind = inputs.pop("kind", "lattice")
        if kind == "creep":
            from ..spec import CreepTest

            # the test's one age at loading is the target's (the set's own is not freed)
            aged = with_values(ps, ("ms.age_at_loading_days",), (inputs["age_days"],))
            return CreepTest.create(params=aged, refine=self.refine, **inputs)
        from ..spec import LatticeTest

        scale = inputs.pop("particles_scale", None) or self.particles_scale
        seed = self.seed if seed is None else seed
        kw = dict(inputs, params=ps, particles_scale=scale, seed=seed, snapshots=0, refine=self.refine)
        return LatticeTest.create(differentiate=differentiate, **kw)

    def _key(self, x, kind, only=None, forward=True) -> str:
        """The cache key of an evaluation: the canonical form (``spec.toml`` text) of each
        target's runs at ``x``, with what each target measures of them (not the goals: a new
        goal, tolerance or weight reuses the runs).  The set's label is left out: a set
        written to a file and read back is the same."""
        ps = dataclasses.replace(self.parameters(x), source="")
        wanted = self._wanted(only)
        d = {
            "kind": kind,
            **({"only": list(only)} if only is not None else {}),
            "measured": [
                (
                    self.targets[j].quantity,
                    [
                        self._test(i, ps, seed=k).toml()
                        for k in self.seeds_of(self.targets[j])
                        for i in self.targets[j].runs()
                    ],
                )
                for j in wanted
            ],
        }
        if self.revisions:  # only where an integrator's revision is above 1: other keys stay as they were
            d["revisions"] = self.revisions
        if kind == "jacobian":  # with respect to what, and where each row comes from (derivative_caveat)
            d["free"] = list(self.free)
            d["derivatives"] = "jax where the steps converged, else secants" if forward else "secants only"
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:20]

    def _legacy_key(self, x, kind, only=None, forward=True) -> str:
        """The key of earlier versions (the targets' options and the start set's values): an
        entry found under it is read once and written again under ``_key``."""
        d = {
            "x": [float(f"{v:.15g}") for v in x],
            "kind": kind,
            **({"only": list(only)} if only is not None else {}),
            "measured": [
                (t.quantity, [{k: v for k, v in r.items() if k != "kind"} for r in t.runs()]) for t in self.targets
            ],
            "free": self.free,
            "start": {k: v for k, v in self.start.to_dict().items() if k != "source"},
            "particles_scale": self.particles_scale,
            "seed": self.seed,
            **({"refine": self.refine} if self.refine != 1 else {}),
        }
        if kind == "jacobian":
            d["derivatives"] = "jax where the steps converged, else secants" if forward else "secants only"
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:20]

    def evaluate(self, x, jacobian: bool = False, only=None, forward: bool = True) -> Evaluation:
        """The targets at log-parameters ``x`` (with their derivatives when ``jacobian``),
        from the cache when this point was evaluated before.  ``only`` (indices of targets,
        values only): run just their lattice runs, the other values NaN (a secant step needs
        only the targets without a forward-mode derivative).  ``forward=False``: every row of
        the Jacobian by secants, no forward-mode run tried."""
        if not jacobian:
            return self.evaluate_points([x], only)[0]
        return self._evaluated(np.asarray(x, float), True, None, forward)

    def _evaluated(self, x, jacobian: bool, only=None, forward: bool = True) -> Evaluation:
        """The evaluation at ``x`` from the cache, else ``_compute``-d (a failed run's error
        its ``error``) and cached."""
        path, cached = self._lookup(x, "jacobian" if jacobian else "values", only, forward)
        if cached is not None:
            return cached
        start = time.perf_counter()
        try:
            ev = self._compute(x, jacobian, only, forward)
        except RUN_ERRORS as err:
            ev = _failed(x, err, len(self.targets))
        return self._store(path, ev, time.perf_counter() - start)

    def evaluate_points(self, points, only=None) -> list[Evaluation]:
        """The targets' values (``evaluate``) at each log-parameter point of ``points``, those
        in the cache read from it.  On the Dask sweep (``workers`` > 1, or an ensemble) the runs
        of every point not cached go in one sweep, ``workers`` at a time, each point's
        evaluation cached as ``evaluate`` caches it; in this process, one point after another,
        each cached as it ends, up to the first that fails (the list then ends there)."""
        only = self._only(only)
        points = [np.asarray(x, float) for x in points]
        needed = self._needed(only)
        if len(points) < 2 or not self._on_cluster(needed):
            out = []
            for x in points:
                out.append(self._evaluated(x, False, only))
                if out[-1].error is not None:
                    break  # the points after a failure are not run one by one
            return out
        found = [self._lookup(x, "values", only) for x in points]
        todo = [i for i, (_, ev) in enumerate(found) if ev is None]
        out = [ev for _, ev in found]
        start = time.perf_counter()
        jobs = [(self.parameters(points[i]), k, seed) for i in todo for k, seed in needed]
        try:
            rows = self._run_all(jobs) if jobs else []
        except RUN_ERRORS as err:
            rows = [err] * len(jobs)
        wall = time.perf_counter() - start  # the sweep's: its points ran side by side
        for n, i in enumerate(todo):
            mine = dict(zip(needed, rows[n * len(needed) : (n + 1) * len(needed)]))
            try:
                ev = self._measured(points[i], only, mine)
            except RUN_ERRORS as err:
                ev = _failed(points[i], err, len(self.targets))
            out[i] = self._store(found[i][0], ev, wall)
        return out

    def _needed(self, only) -> list:
        """The (run key, seed) pairs the targets ``only`` (None: all) measure, in the order of
        their keys and seeds."""
        wanted = self._wanted(only)
        pairs = {
            (run_key(i), k) for j in wanted for k in self.seeds_of(self.targets[j]) for i in self.targets[j].runs()
        }
        return sorted(pairs, key=lambda ks: (ks[0], -1 if ks[1] is None else ks[1]))

    def _wanted(self, only):
        """The indices of the targets ``only`` names (None: every target)."""
        return range(len(self.targets)) if only is None else only

    def _only(self, only):
        """``only`` as sorted indices, or None for every target."""
        if only is None:
            return None
        only = sorted({int(i) for i in only})
        return None if only == list(range(len(self.targets))) else only

    def _lookup(self, x, kind, only=None, forward=True):
        """(the cache path of the evaluation, the cached ``Evaluation`` or None).  An entry under
        the legacy key is written again under the current one."""
        if self.cache is None:
            return None, None
        path = self.cache / f"{kind}-{self._key(x, kind, only, forward)}.json"
        cached = read_entry(path) if path.is_file() else None
        if cached is None:
            legacy = self.cache / f"{kind}-{self._legacy_key(x, kind, only, forward)}.json"
            # an entry from before the spec keys knows no revision: not read where one is above 1
            cached = read_entry(legacy) if legacy.is_file() and not self.revisions else None
            if cached is not None:
                write_entry(path, cached)
        return path, cached

    @staticmethod
    def _store(path, ev: Evaluation, wall_s: float) -> Evaluation:
        """``ev`` with its wall time, written to the cache at ``path`` (None: no cache); returns it."""
        ev.wall_s = wall_s
        if path is not None:
            write_entry(path, ev)
        return ev

    def _run(self, inputs, ps, differentiate=(), seed=None):
        from ..jobs.lattice import run_lattice_test
        from ..spec import CreepTest

        self.lattice_runs += 1
        test = self._test(inputs, ps, differentiate, seed)
        if isinstance(test, CreepTest):
            from ..jobs.strut_creep import run_creep_test

            return self._rows(test, run_creep_test(test))
        try:
            res = run_lattice_test(test)
        except ConvergenceError as err:  # Newton's snap-back: the rows to there hold the peak
            if err.result is None:
                raise
            res = err.result
        if res.meta.get("interrupted"):
            # an interrupted run's rows end where the interrupt fell: measured, they would be a
            # wrong evaluation that the cache keeps; the interrupt goes on to the fit's loop
            raise KeyboardInterrupt(res.meta.get("interrupted_reason") or "SIGINT")
        return self._rows(test, res)

    @staticmethod
    def _rows(test, res) -> RunRows:
        """What the quantities read of the result ``res`` of the spec ``test``."""
        from ..spec import CreepTest
        from .creep_compliance import CreepCompliance

        if isinstance(test, CreepTest):
            return RunRows.from_result(res, columns=CreepCompliance.columns)
        shape = registry.shape(test.specimen, "specimen").scaled(test.particles_scale)
        return RunRows.from_result(res, shape.loaded_area_mm2, shape.gauge_mm, shape.ligament_area_mm2)

    def _on_cluster(self, needed) -> bool:
        """Whether the runs ``needed`` (pairs of a run key and a seed) go on the Dask sweep: an
        ensemble's (more than one seed among them), and any with ``workers`` > 1."""
        seeds = {k for _, k in needed if k is not None}  # None: a strut run
        return self.parallel and (len(seeds) > 1 or (self.workers or 1) > 1)

    def _run_all(self, jobs) -> list:
        """``RunRows`` of each (parameter set, run key, seed) of ``jobs``, in order: in this
        process one after another, or (``_on_cluster``) on the Dask sweep, cached under the
        calibration's cache: the lattice runs in one sweep, then the strut creep runs in another;
        a run that failed there, or whose spec was refused, is its ``ValueError`` in the list.  A
        lattice run that stops where it finds no equilibrium keeps its rows in both (as
        ``_run``: Newton's snap-back holds the peak)."""
        if not self._on_cluster([(k, seed) for _, k, seed in jobs]):
            return [self._run(self.runs[k], ps, seed=seed) for ps, k, seed in jobs]
        import tempfile

        from ..jobs.sweep import Cluster
        from ..spec import LatticeTest
        from .ensemble import SWEEP_CACHE, sweep_results, workers_for

        out, tests = [None] * len(jobs), {}
        for n, (ps, k, seed) in enumerate(jobs):
            try:  # a spec refused at one point is that point's error, not the sweep's
                tests[n] = self._test(self.runs[k], ps, seed=seed)
            except ValueError as err:
                out[n] = err
        if self._cluster is None:  # one for the fit: its workers keep their compiled steps and lattices
            self._cluster = Cluster(workers=self.workers or workers_for(len(tests)))
        with tempfile.TemporaryDirectory() as tmp:
            where = Path(tmp) if self.cache is None else self.cache / SWEEP_CACHE
            # the sweep keeps a stopped run's rows for lattice tests only: two sweeps
            for lattice in (True, False):
                mine = [n for n, t in tests.items() if isinstance(t, LatticeTest) == lattice]
                if not mine:
                    continue
                results, computed = sweep_results([tests[n] for n in mine], where, self._cluster, keep_stopped=lattice)
                self.lattice_runs += computed
                for n, r in zip(mine, results):
                    out[n] = r if isinstance(r, Exception) else self._rows(tests[n], r)
        return out

    def _compute(self, x, jacobian, only=None, forward=True) -> Evaluation:
        """The evaluation at ``x``: the targets ``only``'s values from their runs; with
        ``jacobian``, their derivatives too (the values from their own, cached evaluation)."""
        if not jacobian:
            needed = self._needed(only)
            rows = self._run_all([(self.parameters(x), k, seed) for k, seed in needed])
            return self._measured(x, only, dict(zip(needed, rows)))
        base = self.evaluate(x)
        if base.error is not None:
            return base
        jac, sources = self._jacobian(x, base, forward)
        return Evaluation(
            base.x, base.values, jac, base.curves, sources=sources, caveats=base.caveats, scatter=base.scatter
        )

    def _measured(self, x, only, rows) -> Evaluation:
        """The values evaluation at ``x`` of the targets ``only`` (None: all) from their runs'
        ``rows`` ({(run key, seed): RunRows}); a failed run's error is raised."""
        failed = next((r for r in rows.values() if isinstance(r, Exception)), None)
        if failed is not None:
            raise failed
        wanted = self._wanted(only)
        vals = np.full(len(self.targets), np.nan)
        scatter = np.zeros(len(self.targets))
        caveats = [None] * len(self.targets)
        for j in wanted:
            t = self.targets[j]
            per_seed = [[rows[run_key(i), k] for i in t.runs()] for k in self.seeds_of(t)]
            vals[j], scatter[j] = mean_and_error([measure(t.quantity, runs, t)[0] for runs in per_seed])
            caveats[j] = next((c for c in (t.measured.derivative_caveat(runs) for runs in per_seed) if c), None)
        curves = {}
        for (k, _), r in rows.items():  # in the order of the seeds: each run's first seed's curve
            curves.setdefault(k, _curve(r))
        ensemble = any(len(self.seeds_of(t)) > 1 for t in self.targets)
        return Evaluation(
            np.asarray(x, float), vals, None, curves, caveats=caveats, scatter=scatter.tolist() if ensemble else None
        )

    def _jacobian(self, x, base: Evaluation, forward: bool = True):
        """(d target / d log p, and per target where its row came from): forward-mode JAX
        through the target's runs for the elastic-branch targets, and for the peak targets of
        load-stepped runs where ``derivative_caveat`` finds every step to the peak converged;
        forward differences of ``SECANT_STEP`` (towards the inside of the bounds) for the rest,
        each difference step running only their runs.  A target whose values runs (``base``)
        already failed the caveat gets no derivative run: it retraces the same path.
        ``forward=False``: secants for every target."""
        vals = base.values
        jac = np.zeros((len(self.targets), len(self.free)))
        sources = [None] * len(self.targets)
        ps, diff = self.parameters(x), {}
        caveats = base.caveats or [None] * len(self.targets)
        for i, t in enumerate(self.targets):
            if not forward:
                sources[i] = "secant: forward mode not tried (jacobian = broyden)"
                continue
            why = t.measured.forward_mode(t)
            if why is not None:
                sources[i] = f"secant: {why}"
                continue
            if caveats[i] is not None:
                sources[i] = f"secant: {caveats[i]}"
                continue
            grads, caveat = [], None
            for seed in self.seeds_of(t):  # the derivative of the ensemble's mean: the mean of theirs
                for inputs in t.runs():
                    if (run_key(inputs), seed) not in diff:
                        diff[run_key(inputs), seed] = self._run(inputs, ps, self.free, seed)
                runs = [diff[run_key(r), seed] for r in t.runs()]
                caveat = caveat or t.measured.derivative_caveat(runs)
                grads.append(measure(t.quantity, runs, t)[1])
            if caveat is None:
                jac[i], sources[i] = np.mean(grads, axis=0), "jax"
            else:
                sources[i] = f"secant: {caveat}"
        rest = [i for i, src in enumerate(sources) if src != "jax"]
        if rest:
            h = np.where(x + SECANT_STEP <= self.upper, SECANT_STEP, -SECANT_STEP)  # towards the inside
            steps = [x + h[j] * e for j, e in enumerate(np.eye(len(x)))]
            for j, ev in enumerate(self.evaluate_points(steps, only=rest)):  # side by side on the sweep
                if ev.error is not None:
                    raise ValueError(f"the difference step of {self.free[j]} failed: {ev.error}")
                jac[rest, j] = (ev.values[rest] - vals[rest]) / h[j]
        return jac, sources


def _failed(x, err, n: int) -> Evaluation:
    """The evaluation at ``x`` whose runs failed with ``err``: n NaN values and the error."""
    return Evaluation(np.asarray(x, float), np.full(n, np.nan), error=" ".join(str(err).split()))


def _curve(r: RunRows) -> dict:
    """What the report draws of a run: |stress| against |strain| of a lattice run, the
    compliance against the time after loading (days) of a creep run."""
    c = r.columns
    if "compliance_per_MPa" in c:
        return {
            "time_d": np.asarray(c["time_after_loading_d"]).tolist(),
            "compliance": np.asarray(c["compliance_per_MPa"]).tolist(),
        }
    return {"strain": np.abs(c["gauge_strain"]).tolist(), "stress": np.abs(c["sigma_A_MPa"]).tolist()}
