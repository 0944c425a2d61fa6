"""Calibration speed: evaluations/s, wall and CPU per stage, and the idle fraction of the cores.

The evaluation is the one `stzlab calibrate data/paper_claims.toml` makes (its 5 runs: 2, 4, 6,
8 MPa at 5 µm/s and the record's 8 MPa at 5.81 µm/s, 200 s each, screened by the linear-
stability prediction). One stage (r, r0, p1 over their calibration box): the global Sobol sample on the
warm pool, then the local Nelder-Mead searches from its two best sets, measured one after
another (as before) and side by side on the pool (``Search.concurrent_local``), alternated
in the same run (A, B, A, B) so the shared machine's load hits both alike.

Idle fraction = 1 - Σ evaluation wall-s / (workers x wall): the share of the workers' time
with no evaluation to run (the gaps of the pipeline; a worker waiting for a core on the
shared machine counts as busy). CPU idle fraction = 1 - Σ evaluation CPU-s / (workers x
wall) includes the time other users' processes took. "Own-cores rate" = cores it can use x
evaluations / Σ evaluation CPU-s (cores: the workers in the global stage, 1 for searches one
after another, min(workers, searches) side by side): the rate the stage reaches with those
cores to itself and no gaps. Writes reports/calibration_speed.{json,md}.

Usage: python benchmarks/calibration_speed.py [--n-global 32] [--n-local 12] [--pairs 2] [--jobs 2]
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import tempfile
import time

from stzlab.explore import calibrate as C
from stzlab.explore import stages as S
from stzlab.model.ranges import sobol_points

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPORTS = ROOT / "reports"
CLAIMS = ROOT / "data" / "paper_claims.toml"
STAGE, NAMES = "r+r0+p1", ("r", "r0", "p1")  # the level-3 stage: its best sets integrate


def phase_stats(recs, wall, cpu_parent, workers):
    cpu, busy = sum(r.cpu for r in recs), sum(r.wall for r in recs)
    return {
        "evaluations": len(recs),
        "wall_s": wall,
        "per_s": len(recs) / wall,
        "eval_cpu_s": cpu,
        "parent_cpu_s": cpu_parent,
        "workers": workers,
        "idle_fraction": max(0.0, 1 - busy / (workers * wall)),
        "cpu_idle_fraction": max(0.0, 1 - cpu / (workers * wall)),
        "runs": sum(len(r.per_run) for r in recs),
        "screened_runs": sum(r.screened for r in recs),
    }


def timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-global", type=int, default=32)
    ap.add_argument("--n-local", type=int, default=12)
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report-only", action="store_true", help="rewrite the report from the last run's JSON")
    args = ap.parse_args()
    if args.report_only:
        write_md(json.loads((REPORTS / "calibration_speed.json").read_text()))
        return
    claims = C.load_targets(CLAIMS)
    box = {n: S.BOX[n] for n in NAMES}
    out = {
        "jobs": args.jobs,
        "cpu_count": os.cpu_count(),
        "n_global": args.n_global,
        "n_local": args.n_local,
        "runs_per_evaluation": len(claims.runs),
        "local": {"serial": [], "side_by_side": []},
    }
    with tempfile.TemporaryDirectory() as tmp:
        search = S.Search(claims, pathlib.Path(tmp) / "global.jsonl", plan=[(STAGE, 1, NAMES)], box=box, jobs=args.jobs)
        try:
            search.pool().submit(int, 0).result()  # start the workers before the clock
            pts = sobol_points(box, args.n_global, 0)
            wall, cpu = timed(lambda: search.run_many(STAGE, "global", pts))
            recs = [r for r in search.records if r.phase == "global"]
            out["global"] = phase_stats(recs, wall, cpu, args.jobs)
            best = sorted((r for r in recs if math.isfinite(r.score)), key=S.rank_key)[:2]
        finally:
            search.close()
        for i in range(args.pairs):
            for label, concurrent in (("serial", False), ("side_by_side", True)):
                s = S.Search(
                    claims, pathlib.Path(tmp) / f"{label}{i}.jsonl", plan=[(STAGE, 1, NAMES)], box=box, jobs=args.jobs
                )
                s.concurrent_local = concurrent
                try:
                    s.pool().submit(int, 0).result()
                    wall, cpu = timed(lambda s=s: s.local_searches(STAGE, box, list(enumerate(best)), args.n_local))
                    recs = [r for r in s.records if r.phase.startswith("local")]
                    out["local"][label].append(phase_stats(recs, wall, cpu, args.jobs))
                finally:
                    s.close()
                print(label, i, out["local"][label][-1], flush=True)
    out["load"] = [round(x, 2) for x in os.getloadavg()]
    ratios = [b["per_s"] / a["per_s"] for a, b in zip(out["local"]["serial"], out["local"]["side_by_side"])]
    out["local_speedup_paired"] = ratios
    (REPORTS / "calibration_speed.json").write_text(json.dumps(out, indent=1) + "\n")
    write_md(out)


def med(rows, key):
    return statistics.median(r[key] for r in rows)


def _row(name, rows, cores):
    own = statistics.median(cores * r["evaluations"] / r["eval_cpu_s"] for r in rows)
    return (
        f"| {name} | {rows[0]['evaluations']} | {med(rows, 'wall_s'):.1f} | {med(rows, 'per_s'):.2f} | "
        f"{med(rows, 'eval_cpu_s'):.1f} | {med(rows, 'parent_cpu_s'):.1f} | {med(rows, 'idle_fraction'):.2f} | "
        f"{med(rows, 'cpu_idle_fraction'):.2f} | {own:.1f} | "
        f"{rows[0]['screened_runs']} of {rows[0]['runs']} |"
    )


def _verdict(out):
    """The ≥ 10 evaluations/s target against what the run shows."""
    g, side = out["global"], out["local"]["side_by_side"]
    own_g = out["jobs"] * g["evaluations"] / g["eval_cpu_s"]
    own_l = statistics.median(min(out["jobs"], 2) * r["evaluations"] / r["eval_cpu_s"] for r in side)
    wall = min(g["per_s"], med(side, "per_s"))
    return (
        f"Target ≥ 10 evaluations/s in both stages on 2 cores: the CPU cost per evaluation allows "
        f"{own_g:.0f}/s in the global stage and {own_l:.0f}/s in the local stage (two searches side by side) "
        f"with both cores to the search; measured on the wall clock of this shared machine: {wall:.1f}/s at "
        f"the slowest. The local stage uses at most one core per search (`--starts`, default 2), and a "
        f"search's next set waits for its last evaluation (Nelder-Mead is sequential)."
    )


def write_md(out):
    r = out["local_speedup_paired"]
    lines = [
        "# Calibration speed",
        "",
        (
            "Generated by `python benchmarks/calibration_speed.py` (one run; the machine was shared, so CPU "
            "time is quoted beside wall time; definitions in the script's docstring)."
        ),
        "",
        (
            f"Evaluation: the {out['runs_per_evaluation']} runs of `data/paper_claims.toml` (200 s each, "
            f"screened). Stage {STAGE}, {out['jobs']} worker processes on {out['cpu_count']} cores; global "
            f"{out['n_global']} Sobol sets; local: 2 Nelder-Mead searches of {out['n_local']} evaluations each."
        ),
        "",
        (
            "| stage | evaluations | wall s | evaluations/s | evaluation CPU-s | parent CPU-s | idle fraction | "
            "CPU idle fraction | own-cores rate [eval/s] | runs screened |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|",
        _row("global (pool)", [out["global"]], out["jobs"]),
        _row(f"local, one search after another (median of {len(out['local']['serial'])})", out["local"]["serial"], 1),
        _row(f"local, searches side by side (median of {len(r)})", out["local"]["side_by_side"], min(out["jobs"], 2)),
        "",
        (
            "Paired local speed-up in evaluations/s (side by side / one after another, same pair): "
            + ", ".join(f"{x:.2f}×" for x in r)
            + f" (median {statistics.median(r):.2f}×)."
        ),
        "",
        f"Load average at the end of the run: {out['load']} (2 cores).",
        "",
        _verdict(out),
        "",
    ]
    (REPORTS / "calibration_speed.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
