"""The staged, parsimonious calibration search behind ``stzlab calibrate``.

Stages free parameters in the order the paper's doubt suggests (docs/reproduction.md):
first the values the paper leaves open or most likely misprinted (r, r0, p1) one at a
time, then in pairs, then all three; then Table 1's "B" parameters; then its "P" ones.
A level runs only if the levels before it left a claim unmet. Each stage is a global
scrambled-Sobol sample of its box (log axes in log space), evaluated in parallel (local
processes or a dask cluster), then lmfit Nelder-Mead from its best sets (the searches from
different starts are independent: they run side by side, one thread each, every evaluation
on the local worker pool, so both cores work in the local stage too); each level ends
by resetting parameters to Table 1 one at a time while no claim is lost ("pruning").
Sets are ranked by claims met, then parameters changed from Table 1, then log-distance
from Table 1 (decades). Every evaluation goes to a JSON-lines log whose first line says
what the log belongs to (:mod:`stzlab.explore.calibration_log`); a rerun resumes.
"""

import dataclasses
import itertools
import json
import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

from ..errors import StzlabError
from ..model.presets import load_params
from ..model.ranges import DEGENERATE, check_independent, fit_axes, identifiable_changes, sobol_points
from ..parallel import parallel_map, worker_pool
from . import calibrate as C
from . import calibration_log as L
from .records import Evaluation, Rate, Stop

OPEN, B_PARAMS, P_PARAMS, BOX = C.OPEN, C.B_PARAMS, C.P_PARAMS, C.BOX
#: reference values: Table 1 as printed, r = 1 (model.md §2)
REFERENCE = "table1"


def default_plan():
    """[(stage name, level, names)] of the staged search."""
    names = list(OPEN)
    plan = [(n, 1, (n,)) for n in names]
    plan += [("+".join(c), 2, c) for c in itertools.combinations(names, 2)]
    plan.append(("+".join(names), 3, tuple(names)))
    held = tuple(n for n in names if n != "r")  # r is held fixed where G0, G1 move (eq (6): G/(1+r))
    plan.append(("B", 4, held + tuple(B_PARAMS)))
    plan.append(("P", 5, held + tuple(B_PARAMS) + tuple(P_PARAMS)))
    return plan


def stage_size(n_global, d, d_max):
    """Sobol sample size of a stage with d free parameters: n_global d / d_max, at least
    min(32, n_global), rounded up to a power of two (a Sobol sample is balanced there)."""
    n = max(min(32.0, n_global), n_global * d / d_max)
    return int(2 ** math.ceil(math.log2(n) - 1e-9))


def distance(params, names=None):
    """(identifiable directions changed from Table 1, log-distance from it in decades).

    The count is :func:`stzlab.model.ranges.identifiable_changes` (r, G0, G1 counted in
    G0/(1+r), G1/(1+r)); the distance √Σ log10²(x/x_Table1) runs over ``names`` (default the
    search box), with r, G0, G1 replaced by G0/(1+r) and G1/(1+r)."""
    ref = load_params(REFERENCE)
    d2 = 0.0
    pairs = [(getattr(params, n), getattr(ref, n)) for n in (names or BOX) if n not in DEGENERATE]
    pairs += [(getattr(params, n) / (1 + params.r), getattr(ref, n) / (1 + ref.r)) for n in ("G0", "G1")]
    for a, b in pairs:
        if abs(a - b) > 1e-9 * max(abs(b), 1e-300):
            d2 += math.log10(a / b) ** 2 if a > 0 and b > 0 else 1.0
    return len(identifiable_changes(params, ref)), math.sqrt(d2)


def at_box_edge(params, box=None, tol=0.01):
    """{name: "low" | "high"} of parameters within ``tol`` of the box width (log width on a
    log axis) from an edge of the calibration box: a preset found there is pinned by the box."""
    out = {}
    for n, (lo, hi, log) in (box or BOX).items():
        v = getattr(params, n)
        f = (math.log(v / lo) / math.log(hi / lo)) if log and v > 0 else (v - lo) / (hi - lo)
        if 0 <= f <= tol:  # outside the box is preset_flags' "outside its plausible range"
            out[n] = "low"
        elif 1 - tol <= f <= 1:
            out[n] = "high"
    return out


#: the stated rule trading closeness against parsimony: an AIC with every claim's band width
#: as its standard error, criterion = score + 2 x (identifiable changes), score = Σ misfit²
#: (docs/reproduction.md). A change must bring the claims closer by 2 in Σ misfit² to pay.
CHANGE_PENALTY = 2.0


def criterion(score, n_changed):
    """The graded total ``score`` (Σ misfit², misfits in band widths) plus CHANGE_PENALTY per
    identifiable change: lower is better."""
    return score + CHANGE_PENALTY * n_changed


def rank_key(rec):
    """Sort key: most claims met, then lowest score, fewest changes, shortest distance."""
    return (-rec.n_met, rec.score, rec.n_changed, rec.distance)


def simplest_key(rec):
    """Sort key for the search's best set: lowest :func:`criterion`, then most claims met,
    fewest changes, shortest distance."""
    return (criterion(rec.score, rec.n_changed), -rec.n_met, rec.n_changed, rec.distance)


class Task(NamedTuple):
    """One parameter set to evaluate, with all a worker needs."""

    stage: str
    phase: str
    index: int
    x: dict  # the varied parameters' values (SI, Table 1's units)
    base_spec: str  # preset or parameter file the values apply to
    base_over: dict  # further overrides of the base
    claims: object  # explore.calibrate.Claims
    screen: bool  # skip runs the linear-stability prediction calls stable
    solver: dict  # explore.calibrate.SOLVER settings


def evaluate_point(task):
    """Worker: one Task -> one Evaluation (an invalid set is a record with an error)."""
    t0, c0 = time.perf_counter(), time.process_time()
    where = {"stage": task.stage, "phase": task.phase, "index": task.index, "x": task.x}
    try:
        params = load_params(task.base_spec, {**task.base_over, **task.x})
    except StzlabError as exc:
        return Evaluation(**where, score=math.inf, n_met=-1, error=str(exc), wall=time.perf_counter() - t0)
    n_changed, dist = distance(params)
    out = C.evaluate(params, task.claims, screen=task.screen, solver=task.solver)
    return dataclasses.replace(
        out,
        **where,
        n_changed=n_changed,
        distance=dist,
        criterion=criterion(out.score, n_changed),
        wall=time.perf_counter() - t0,
        cpu=time.process_time() - c0,
    )


class Search:
    """State of one staged search: claims, base parameters, solver, the log and its records."""

    def __init__(
        self,
        claims,
        log_path,
        plan=None,
        box=None,
        base_spec=REFERENCE,
        base_over=None,
        jobs=None,
        scheduler=None,
        seed=0,
        screen=True,
        solver=None,
        progress=None,
        starts=None,
    ):
        self.claims, self.plan = claims, list(plan or default_plan())
        for stage, _, names in self.plan:
            check_independent(names, f"stage {stage}:")
        self.box = dict(box or BOX)
        self.base_spec, self.base_over = base_spec, dict(base_over or {})
        self.jobs, self.scheduler, self.seed, self.screen = jobs, scheduler, seed, screen
        self.solver = {**C.SOLVER, **(solver or {})}
        self.progress, self.starts = progress, [dict(x) for x in starts or ()]
        header = L.header(
            claims,
            self.plan,
            self.box,
            load_params(base_spec, self.base_over),
            self.base_over,
            self.solver,
            seed,
            screen,
            self.starts,
        )
        self.log = L.open_log(log_path, header)
        self.records = [r for r in L.read_log(log_path) if isinstance(r, Evaluation)]
        self.cache = {(r.stage, L.x_key(r.x)): r for r in self.records}
        self.client, self._pool = None, None
        self._lock, self._stop = threading.RLock(), threading.Event()
        #: run the local searches of a stage side by side on the pool (False: one after another)
        self.concurrent_local = True
        if scheduler is not None:
            from distributed import Client

            self.client = scheduler if isinstance(scheduler, Client) else Client(scheduler)

    def pool(self):
        """The local worker processes, started once and kept warm (compiled kernels loaded)."""
        import os

        if self._pool is None and (self.jobs or os.cpu_count() or 1) > 1:
            self._pool = worker_pool(self.jobs)
        return self._pool

    def close(self):
        """Stop the worker processes and close a dask client this search opened."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        if self.client is not None and self.client is not self.scheduler:
            self.client.close()

    def task(self, stage, phase, index, x):
        return Task(stage, phase, index, x, self.base_spec, self.base_over, self.claims, self.screen, self.solver)

    def run_many(self, stage, phase, xs, start_index=0, parallel=True, pooled=False):
        """Evaluate the sets ``xs`` (cached ones are not re-evaluated); records in order.
        parallel=False evaluates in this process (the serial Nelder-Mead steps), or on the
        warm pool when ``pooled`` (a Nelder-Mead step of searches running side by side)."""
        keys = [(stage, L.x_key(x)) for x in xs]
        with self._lock:
            out = [self.cache[k] if k in self.cache else None for k in keys]  # noqa: SIM401 (test_architecture)
        todo = [(i, self.task(stage, phase, start_index + i, x)) for i, x in enumerate(xs) if out[i] is None]
        t0, n_runs, n_screened = time.perf_counter(), 0, 0
        jobs, scheduler = (self.jobs, self.client) if parallel else (1, None)
        pool = self.pool() if (parallel and scheduler is None and len(todo) > 1) or (pooled and todo) else None
        for j, rec in parallel_map(evaluate_point, [t for _, t in todo], jobs, scheduler, pool):
            out[todo[j][0]] = rec
            self._keep(rec)
            n_runs += len(rec.per_run)
            n_screened += rec.screened
            if self.progress and parallel:
                self.progress(stage, phase, len(todo))
        if todo:
            wall = time.perf_counter() - t0
            with self._lock:
                L.append(
                    self.log,
                    Rate(
                        stage=stage,
                        phase=phase,
                        n=len(todo),
                        wall=wall,
                        per_s=len(todo) / wall if wall > 0 else math.inf,
                        runs=n_runs,
                        screened_runs=n_screened,
                        workers=self.workers() if parallel else 1,
                    ),
                )
        return out

    def workers(self):
        import os

        return "dask" if self.scheduler is not None else (self.jobs or os.cpu_count())

    def _keep(self, rec):
        with self._lock:
            L.append(self.log, rec)
            self.records.append(rec)
            self.cache[(rec.stage, L.x_key(rec.x))] = rec

    def stage_box(self, names):
        return {n: self.box[n] for n in names}

    def run_stage(self, name, names, n_global, n_local, n_starts):
        box = self.stage_box(names)
        d_max = max(len(n) for _, _, n in self.plan)
        pts = sobol_points(box, stage_size(n_global, len(names), d_max), self.seed)
        recs = self.run_many(name, "global", pts)
        starts = sorted((r for r in recs if math.isfinite(r.score)), key=rank_key)[:n_starts]
        self.local_searches(name, box, [(k, s) for k, s in enumerate(starts) if s.score > 0 and n_local > 0], n_local)

    def local_searches(self, stage, box, starts, max_nfev):
        """Nelder-Mead from each (k, start record) of ``starts``. They are independent, so with a
        local pool of more than one worker they run side by side (one thread each, waiting on
        its evaluation in the pool: each search's sequence of sets is the serial one); else
        one after another in this process. An exception in one stops the others after their
        current evaluation."""
        if len(starts) < 2 or not self.concurrent_local or self.client is not None or self.pool() is None:
            for k, start in starts:
                self.local(stage, box, start, max_nfev, k)
            return
        self._stop.clear()
        with ThreadPoolExecutor(len(starts)) as threads:
            futures = [threads.submit(self.local, stage, box, start, max_nfev, k, True) for k, start in starts]
            try:
                for fut in futures:
                    fut.result()
            except BaseException:
                self._stop.set()
                raise

    def local(self, stage, box, start, max_nfev, k, pooled=False):
        """lmfit Nelder-Mead on score + 1e-4 x distance (the parsimony tie-breaker) from ``start``;
        ``pooled``: each evaluation on the worker pool (searches side by side)."""
        import lmfit

        pars = lmfit.Parameters()
        pars.add_many(*fit_axes(start.x, box))
        count = [0]

        def objective(p):
            if self._stop.is_set():
                raise StzlabError("local search stopped: another local search of the stage failed")
            x = {n: p[n].value for n in box}
            rec = self.run_many(stage, f"local{k}", [x], start_index=count[0], parallel=False, pooled=pooled)[0]
            count[0] += 1
            return rec.score + 1e-4 * rec.distance if math.isfinite(rec.score) else 1e6

        lmfit.minimize(objective, pars, method="nelder", max_nfev=max_nfev)

    def prune(self, level, names):
        """Prune the level's best set (:meth:`prune_record`)."""
        level_stages = {s for s, lv, _ in self.plan if lv == level}
        pool = [r for r in self.records if r.stage in level_stages | {f"prune{level}"} and math.isfinite(r.score)]
        return self.prune_record(min(pool, key=rank_key), names, f"prune{level}") if pool else None

    def prune_record(self, best, names, stage):
        """Reset changed parameters of ``best`` to Table 1, one at a time, while every claim it
        meets still holds (of the resets that keep them, the best ranked is kept; repeat)."""
        ref = load_params(REFERENCE)
        keep = {k for k, m in best.misfits.items() if m == 0}
        x = {n: best.x[n] if n in best.x else getattr(ref, n) for n in names}
        while True:
            changed = [n for n in names if abs(x[n] - getattr(ref, n)) > 1e-9 * abs(getattr(ref, n))]
            if not changed:
                return best
            recs = self.run_many(stage, "prune", [{**x, n: getattr(ref, n)} for n in changed])
            ok = [r for r in recs if keep <= {k for k, m in r.misfits.items() if m == 0}]
            if not ok:
                return best
            best = min(ok, key=rank_key)
            x = dict(best.x)

    def best(self, level=None):
        stages = {s for s, lv, _ in self.plan if level is None or lv <= level}
        stages |= {f"prune{lv}" for lv in range(1, (level or 99) + 1)} | {"start", "prune-start"}
        pool = [r for r in self.records if r.stage in stages and math.isfinite(r.score)]
        return min(pool, key=simplest_key) if pool else None

    def run(self, n_global, n_local, n_starts):
        """Run the plan level by level; stop after a level whose best set meets every claim."""
        if self.starts:  # given sets (e.g. an earlier search's preset): evaluate, then prune toward Table 1
            for k, rec in enumerate(self.run_many("start", "start", self.starts)):
                if math.isfinite(rec.score):
                    if n_local > 0 and rec.score > 0:
                        self.local("start", self.stage_box(list(rec.x)), rec, n_local, k)
                        rec = min(
                            (r for r in self.records if r.stage == "start" and math.isfinite(r.score)), key=rank_key
                        )
                    self.prune_record(rec, list(rec.x), "prune-start")
        levels = sorted({lv for _, lv, _ in self.plan})
        for level in levels:
            stages = [(s, n) for s, lv, n in self.plan if lv == level]
            for name, names in stages:
                self.run_stage(name, names, n_global, n_local, n_starts)
            self.prune(level, max((n for _, n in stages), key=len))
            best = self.best(level)
            if best is not None and best.passed:
                L.append(self.log, Stop(level=level, reason="every claim met"))
                break
        return self.best()


def pareto(records):
    """Non-dominated records over (claims met ↑, parameters changed ↓, distance ↓), one per
    (claims met, changed) cell, sorted by claims met then changes."""
    pool = [r for r in records if isinstance(r, Evaluation) and math.isfinite(r.score)]
    cells = {}
    for r in pool:
        key = (r.n_met, r.n_changed)
        if key not in cells or (r.distance, r.score) < (cells[key].distance, cells[key].score):
            cells[key] = r
    front = []
    for r in cells.values():
        dominated = any(
            o is not r
            and o.n_met >= r.n_met
            and o.n_changed <= r.n_changed
            and o.distance <= r.distance
            and (o.n_met, -o.n_changed, -o.distance) != (r.n_met, -r.n_changed, -r.distance)
            for o in cells.values()
        )
        if not dominated:
            front.append(r)
    return sorted(front, key=lambda r: (-r.n_met, r.n_changed, r.distance))


def dumps(rec):
    """One record's JSON line."""
    return json.dumps(rec.to_json(), default=float, allow_nan=True)
