"""The compiled radau5 path of this checkout against a baseline checkout, side by side.

Each checkout runs in its own interpreter (two packages named stzlab cannot share one); the
rounds alternate between them so that both see the same machine load, and every number is a
median over all rounds. Cases go through the public ``simulate`` (the path users run): the
work-precision stick-slip case (table1-r0x10, 8 MPa, 5 µm/s, 100 s) at rtol 1e-6, 1e-8 (the
equal-error point of reports/work_precision.md) and 1e-10, the steady Table 1 case (300 s)
at 1e-8, and a velocity-step history. Besides wall times, the step and RHS counts and the
final state of both are compared (a pure refactoring changes none of them).

Usage: python benchmarks/radau_baseline.py BASELINE_DIR [--rounds 7] [--runs 3]
(e.g. ``git worktree add /tmp/radau-old <commit>``). Writes reports/radau_baseline.{json,md}.
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPORTS = ROOT / "reports"

WORKER = r"""
import json, sys, time
import numpy as np
from stzlab import loading as L
try:
    from stzlab.integrate import simulate
    from stzlab.model.presets import load_params
except ImportError:  # an older layout
    try:
        from stzlab.model.params import load_params
    except ImportError:
        from stzlab.params import load_params
    from stzlab.solve import simulate
try:  # lab units, keyword-only
    def steady(v, p, d):
        return L.constant_rate(velocity=v, normal_stress=p, duration=d)
    def steps(vs, ds, p):
        return L.velocity_steps(velocities=vs, durations=ds, normal_stress=p)
    steady(5.0, 8.0, 1.0)
except TypeError:  # an older API: SI, positional
    def steady(v, p, d):
        return L.constant_rate(v * 1e-6, p * 1e6, d)
    def steps(vs, ds, p):
        return L.velocity_steps([v * 1e-6 for v in vs], ds, p * 1e6)
CASES = {
    "stick-slip rtol 1e-6": ("table1-r0x10", steady(5.0, 8.0, 100.0), 1e-6),
    "stick-slip rtol 1e-8": ("table1-r0x10", steady(5.0, 8.0, 100.0), 1e-8),
    "stick-slip rtol 1e-10": ("table1-r0x10", steady(5.0, 8.0, 100.0), 1e-10),
    "steady rtol 1e-8": ("table1", steady(5.0, 8.0, 300.0), 1e-8),
    "velocity steps rtol 1e-8": ("table1", steps([5.0, 50.0, 5.0], [150.0, 20.0, 100.0], 8.0), 1e-8),
}
runs = int(sys.argv[1])
simulate(load_params("table1"), steady(5.0, 8.0, 1.0), method="radau5")  # load the compiled code
out = {}
for name, (preset, load, rtol) in CASES.items():
    grid = np.round(np.arange(0, load.duration + 1e-9, 0.01), 10)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        res = simulate(load_params(preset), load, method="radau5", rtol=rtol, t_eval=grid)
        times.append(time.perf_counter() - t0)
    out[name] = dict(times=times, nsteps=res.stats["nsteps"], nfev=res.stats["nfev"], events=len(res.events),
                     y_end=res.y[-1].tolist())
print(json.dumps(out))
"""


def worker(checkout, runs):
    env = dict(os.environ, PYTHONPATH=str(checkout))
    return json.loads(
        subprocess.run(
            [sys.executable, "-c", WORKER, str(runs)],
            env=env,
            cwd=str(checkout),
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    )


def _commit(checkout):
    out = subprocess.run(["git", "-C", str(checkout), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() or "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("baseline", type=pathlib.Path)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--runs", type=int, default=3, help="runs per case per round")
    args = ap.parse_args()
    checkouts = {"baseline": args.baseline.resolve(), "this": ROOT}
    for c in checkouts.values():
        worker(c, 1)  # compile / load the numba cache outside the timed rounds
    times = {k: {} for k in checkouts}
    last = {}
    for r in range(args.rounds):
        order = list(checkouts) if r % 2 == 0 else list(reversed(checkouts))
        for k in order:
            res = worker(checkouts[k], args.runs)
            for case, row in res.items():
                times[k].setdefault(case, []).extend(row["times"])
            last[k] = res
        print(f"round {r + 1}/{args.rounds}", flush=True)
    rows = []
    for case in last["this"]:
        b, t = last["baseline"][case], last["this"][case]
        mb, mt = statistics.median(times["baseline"][case]), statistics.median(times["this"][case])
        rows.append(
            dict(
                case=case,
                baseline_s=mb,
                this_s=mt,
                ratio=mt / mb,
                n=len(times["this"][case]),
                same_counts=(b["nsteps"], b["nfev"], b["events"]) == (t["nsteps"], t["nfev"], t["events"]),
                same_final_state=b["y_end"] == t["y_end"],
                nsteps=t["nsteps"],
                nfev=t["nfev"],
            )
        )
    REPORTS.mkdir(exist_ok=True)
    commits = {k: _commit(c) for k, c in checkouts.items()}
    rep = dict(baseline=commits["baseline"], this=commits["this"], rounds=args.rounds, runs=args.runs, rows=rows)
    (REPORTS / "radau_baseline.json").write_text(json.dumps(rep, indent=1))
    lines = [
        "# radau5: this checkout against a baseline\n",
        "Generated by `python benchmarks/radau_baseline.py BASELINE` (both checkouts in alternating rounds "
        f"of one run, {args.rounds} rounds x {args.runs} runs per case, medians; output on a 0.01 s grid, "
        "as in reports/work_precision.md).\n",
        f"Baseline: commit {commits['baseline']}; this: commit {commits['this']} (plus uncommitted changes, if any).\n",
        "| case | steps | RHS evals | baseline s | this s | this / baseline | same steps, evals, events | "
        "same final state (bitwise) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['nsteps']} | {r['nfev']} | {r['baseline_s']:.4f} | {r['this_s']:.4f} | "
            f"{r['ratio']:.3f} | {'yes' if r['same_counts'] else 'NO'} | "
            f"{'yes' if r['same_final_state'] else 'NO'} |"
        )
    (REPORTS / "radau_baseline.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
