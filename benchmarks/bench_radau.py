"""Compiled radau5 against scipy's Radau on two stiff textbook problems.

Problems (tests/integrate/radau_testproblems.py, run on the test build of tests/integrate/radau_testbuild.py): van der Pol mu = 1e3 from (2, 0) to t = 3300 (two
relaxation periods of ~1614 and the settling after the fourth jump; 4 zero crossings of
y[0]) and Robertson kinetics to t = 1e5. Both solvers get the same rtol and per-component
atol = rtol * scale, the analytic Jacobian, and (scipy) a pure-Python right-hand side
calling the same kernel functions. Reported per rtol: median wall time of >= 5 runs,
accepted / rejected steps, RHS and Jacobian evaluations, and the error against a tight
reference (scipy Radau at rtol 1e-12; its distance to radau5 at rtol 1e-13 is shown as
what the reference is good to). The JIT compilation time is measured separately in fresh
interpreters: cold (empty numba cache) and warm (cache on disk).

Usage: python benchmarks/bench_radau.py [--repeat 5] [--rtols 1e-6 1e-9]
Writes reports/radau_testproblems.md and reports/radau_testproblems.json.
"""

import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

from stzlab.integrate.radau import constants as C

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "integrate"))
import radau_testbuild  # noqa: E402  (the integrator compiled with the test problems)

_build = radau_testbuild.load()
core, tp = _build.core, _build.testproblems

PROBLEMS = {
    "vdp": dict(
        title="van der Pol, mu = 1e3, t in [0, 3300]",
        model=tp.VDP,
        th=[1e3],
        y0=[2.0, 0.0],
        t_end=3300.0,
        scale=[1.0, 1e-3],
        rhs=tp.vdp_rhs,
        jac=tp.vdp_jac,
        events=True,
        t_out=np.linspace(0.0, 3300.0, 34),
    ),
    "robertson": dict(
        title="Robertson, t in [0, 1e5]",
        model=tp.ROBERTSON,
        th=[0.04, 3e7, 1e4, 0.5],
        y0=[1.0, 0.0, 0.0],
        t_end=1e5,
        scale=[1e-4, 1e-10, 1e-4],
        rhs=tp.robertson_rhs,
        jac=tp.robertson_jac,
        events=False,
        t_out=np.concatenate([[0.0], np.logspace(-4, 5, 28)]),
    ),
}

COLD_SNIPPET = """
import time, numpy as np
t0 = time.perf_counter()
import radau_testbuild
core = radau_testbuild.load().core
t1 = time.perf_counter()
core.radau5(90, np.array([1e3]), 0.0, np.array([2.0, 0.0]), 1.0, np.array([0.5]),
            core.options(1e-6, np.full(2, 1e-6), record_steps=True, max_steps=100000))
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def python_kernels(p):
    """scipy-style f(t, y) and jac(t, y) wrapping the same pure-Python kernels."""
    return tp.python_functions(p["rhs"], p["jac"], p["th"], len(p["y0"]))


def run_scipy(p, rtol):
    f, j = python_kernels(p)
    ev = (lambda t, y: y[0]) if p["events"] else None
    t0 = time.perf_counter()
    sol = solve_ivp(
        f,
        (0.0, p["t_end"]),
        np.asarray(p["y0"], float),
        method="Radau",
        jac=j,
        rtol=rtol,
        atol=rtol * np.asarray(p["scale"]),
        t_eval=p["t_out"],
        events=ev,
    )
    wall = time.perf_counter() - t0
    assert sol.success, sol.message
    return dict(
        wall=wall,
        y_out=sol.y.T,
        ev_t=sol.t_events[0] if ev else np.zeros(0),
        naccept=None,
        nfev=sol.nfev,
        njev=sol.njev,
        nlu=sol.nlu,
    )


def run_mine(p, rtol):
    t0 = time.perf_counter()
    opts = core.options(rtol, rtol * np.asarray(p["scale"]), max_steps=10**7, max_events=-1 if p["events"] else 0)
    res = core.radau5(
        p["model"], np.asarray(p["th"], float), 0.0, np.asarray(p["y0"], float), p["t_end"], p["t_out"], opts
    )
    wall = time.perf_counter() - t0
    st = res.stats
    assert res.status == C.SUCCESS, C.STATUS_MESSAGES[res.status]
    return dict(
        wall=wall,
        y_out=res.y_out,
        ev_t=res.ev_t,
        naccept=int(st[C.NACCEPT]),
        nreject=int(st[C.NREJECT]),
        nfev=int(st[C.NFEV]),
        njev=int(st[C.NJEV]),
        nlu=int(st[C.NLU]),
    )


def scipy_steps(p, rtol):
    """Accepted steps of scipy's Radau (solve_ivp reports them only without t_eval)."""
    f, j = python_kernels(p)
    sol = solve_ivp(
        f,
        (0.0, p["t_end"]),
        np.asarray(p["y0"], float),
        method="Radau",
        jac=j,
        rtol=rtol,
        atol=rtol * np.asarray(p["scale"]),
    )
    return len(sol.t) - 1


def errors(res, ref, p):
    """Scaled max error over t_out (|dy| / (|y_ref| + scale)) and max event-time error."""
    scale = np.asarray(p["scale"])
    e_out = float(np.max(np.abs(res["y_out"] - ref["y_out"]) / (np.abs(ref["y_out"]) + scale)))
    e_end = float(np.max(np.abs(res["y_out"][-1] - ref["y_out"][-1]) / (np.abs(ref["y_out"][-1]) + scale)))
    e_ev = None
    if p["events"]:
        if len(res["ev_t"]) != len(ref["ev_t"]):
            e_ev = float("inf")
        else:
            e_ev = float(np.max(np.abs(res["ev_t"] - ref["ev_t"]))) if len(ref["ev_t"]) else 0.0
    return dict(err_out=e_out, err_end=e_end, err_events=e_ev, n_events=len(res["ev_t"]))


def median_wall(fn, p, rtol, repeat, min_time=0.5):
    runs = [fn(p, rtol)]
    while len(runs) < repeat or (sum(r["wall"] for r in runs) < min_time and len(runs) < 200):
        runs.append(fn(p, rtol))
    out = runs[-1]
    out["wall"] = statistics.median(r["wall"] for r in runs)
    out["runs"] = len(runs)
    return out


def scan_mine(p, ref, repeat):
    """radau5 over rtol = 1e-3 ... 1e-13 (half decades): wall time and errors."""
    out = []
    for rtol in 10.0 ** np.arange(-3.0, -13.01, -0.5):
        res = median_wall(run_mine, p, rtol, repeat)
        out.append(
            dict(rtol=float(rtol), wall_s=res["wall"], naccept=res["naccept"], nfev=res["nfev"], **errors(res, ref, p))
        )
    return out


def equal_error(sci_row, scan):
    """Fastest radau5 run at least as accurate as a scipy run (t_out and event errors)."""
    ok = [
        s
        for s in scan
        if s["err_out"] <= sci_row["err_out"] and (s["err_events"] is None or s["err_events"] <= sci_row["err_events"])
    ]
    if not ok:
        return None
    best = min(ok, key=lambda s: s["wall_s"])
    return dict(
        rtol=best["rtol"],
        wall_s=best["wall_s"],
        err_out=best["err_out"],
        err_events=best["err_events"],
        speedup=sci_row["wall_s"] / best["wall_s"],
    )


def jit_times():
    """(import, first call) seconds in fresh interpreters: empty cache (cold) and warm cache."""
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests" / "integrate"), os.environ.get("PYTHONPATH", "")]),
    )
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, extra in (("cold", {"NUMBA_CACHE_DIR": tmp}), ("warm", {})):
            e = dict(env, **extra)
            if name == "warm":
                e.pop("NUMBA_CACHE_DIR", None)
                subprocess.run(
                    [sys.executable, "-c", COLD_SNIPPET], env=e, check=True, capture_output=True
                )  # make sure the on-disk cache exists
            txt = subprocess.run(
                [sys.executable, "-c", COLD_SNIPPET], env=e, check=True, capture_output=True, text=True
            ).stdout.split()
            out[name] = dict(import_s=float(txt[0]), first_call_s=float(txt[1]))
    return out


def fmt(x, spec=".3g"):
    if x is None:
        return "–"
    return format(x, spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtols", type=float, nargs="+", default=[1e-6, 1e-9])
    ap.add_argument("--out", default=str(ROOT / "reports" / "radau_testproblems"))
    args = ap.parse_args()

    jit = jit_times()
    core.radau5(
        90,
        np.array([1e3]),
        0.0,
        np.array([2.0, 0.0]),
        1.0,
        np.array([0.5]),
        core.options(1e-6, np.full(2, 1e-6), max_steps=1000),
    )  # load the compiled code
    rows, refs, scans = [], {}, {}
    for name, p in PROBLEMS.items():
        ref = run_scipy(p, 1e-12)
        ref_check = run_mine(p, 1e-13)
        refs[name] = dict(wall=ref["wall"], vs_radau5_1e13=errors(ref_check, ref, p))
        for rtol in args.rtols:
            mine = median_wall(run_mine, p, rtol, args.repeat)
            sci = median_wall(run_scipy, p, rtol, args.repeat)
            sci["naccept"] = scipy_steps(p, rtol)
            for solver, res in (("radau5 (compiled)", mine), ("scipy Radau", sci)):
                rows.append(
                    dict(
                        problem=name,
                        rtol=rtol,
                        solver=solver,
                        wall_s=res["wall"],
                        runs=res["runs"],
                        naccept=res["naccept"],
                        nreject=res.get("nreject"),
                        nfev=res["nfev"],
                        njev=res["njev"],
                        nlu=res["nlu"],
                        **errors(res, ref, p),
                    )
                )
            rows[-2]["speedup"] = sci["wall"] / mine["wall"]
            print(
                f"{name} rtol={rtol:g}: radau5 {mine['wall']:.4g} s, scipy {sci['wall']:.4g} s, "
                f"x{rows[-2]['speedup']:.0f}",
                flush=True,
            )
        scans[name] = scan_mine(p, ref, args.repeat)
        for r in rows:
            if r["problem"] == name and r["solver"] == "scipy Radau":
                r["equal_error"] = equal_error(r, scans[name])

    meta = dict(
        python=platform.python_version(),
        machine=platform.machine(),
        cpus=os.cpu_count(),
        date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    )
    out = pathlib.Path(args.out)
    write_atomic(
        out.with_suffix(".json"),
        json.dumps(dict(meta=meta, jit=jit, references=refs, rows=rows, radau5_scan=scans), indent=1),
    )
    write_atomic(out.with_suffix(".md"), markdown(meta, jit, refs, rows, scans))


def markdown(meta, jit, refs, rows, scans):
    lines = [
        "# Compiled radau5 vs scipy Radau on stiff test problems",
        "",
        f"Generated by `benchmarks/bench_radau.py` ({meta['date']}, Python {meta['python']}, "
        f"{meta['cpus']} CPUs shared with other jobs: wall times are indicative, ratios more robust).",
        "",
        "Both solvers: same rtol, atol = rtol × scale per component, analytic Jacobian; scipy calls "
        "the same kernel functions as pure Python. Wall time = median of the runs shown "
        "(compiled code already loaded). Errors are against scipy Radau at rtol = 1e-12: "
        "*err t_out* = max over the output grid and components of |Δy| / (|y_ref| + scale), "
        "*err end* the same at t_end, *err events* = max |Δt| of the zero crossings of y[0] [time units].",
        "",
        "| problem | rtol | solver | wall [s] | runs | steps | rejected | nfev | njev | nLU | err t_out | err end | err events | speed-up |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['problem']} | {r['rtol']:g} | {r['solver']} | {r['wall_s']:.3g} | {r['runs']} | "
            f"{r['naccept']} | {fmt(r['nreject'], 'd')} | {r['nfev']} | {r['njev']} | {r['nlu']} | "
            f"{r['err_out']:.2g} | {r['err_end']:.2g} | {fmt(r['err_events'], '.2g')} | "
            f"{fmt(r.get('speedup'), '.0f')} |"
        )
    lines += [
        "",
        "Speed-up = scipy wall time / radau5 wall time at the same rtol (same row pair). "
        "Equal rtol does not guarantee equal error, so the comparison is repeated at equal error:",
        "",
        "## Speed-up at equal or better error",
        "",
        "For each scipy run, the fastest radau5 run (rtol scanned 1e-3 … 1e-13 in half decades) "
        "whose t_out error and event-time error are both at most scipy's.",
        "",
        "| problem | scipy rtol | scipy wall [s] | scipy err t_out | radau5 rtol | radau5 wall [s] | radau5 err t_out | speed-up |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        eq = r.get("equal_error")
        if r["solver"] != "scipy Radau":
            continue
        if eq is None:
            lines.append(f"| {r['problem']} | {r['rtol']:g} | {r['wall_s']:.3g} | {r['err_out']:.2g} | – | – | – | – |")
        else:
            lines.append(
                f"| {r['problem']} | {r['rtol']:g} | {r['wall_s']:.3g} | {r['err_out']:.2g} | "
                f"{eq['rtol']:.2g} | {eq['wall_s']:.3g} | {eq['err_out']:.2g} | {eq['speedup']:.0f} |"
            )
    lines += [
        "",
        "## radau5 tolerance scan",
        "",
        "| problem | rtol | wall [s] | steps | nfev | err t_out | err events |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, scan in scans.items():
        for s in scan:
            lines.append(
                f"| {name} | {s['rtol']:.2g} | {s['wall_s']:.3g} | {s['naccept']} | {s['nfev']} | "
                f"{s['err_out']:.2g} | {fmt(s['err_events'], '.2g')} |"
            )
    lines += [""]
    lines += ["## Reference", ""]
    for name, ref in refs.items():
        c = ref["vs_radau5_1e13"]
        lines.append(
            f"- {PROBLEMS[name]['title']}: scipy Radau rtol 1e-12 took {ref['wall']:.3g} s; "
            f"radau5 at rtol 1e-13 differs from it by {c['err_out']:.2g} (t_out)"
            + (f", {c['err_events']:.2g} in event times" if c["err_events"] is not None else "")
            + ": errors below this are not resolved."
        )
    lines += [
        "",
        "## JIT compilation (fresh interpreter)",
        "",
        "| cache | import [s] | first call [s] |",
        "|---|---|---|",
    ]
    for name, j in jit.items():
        lines.append(f"| {name} | {j['import_s']:.3g} | {j['first_call_s']:.3g} |")
    lines += [
        "",
        "*cold*: empty numba cache (`NUMBA_CACHE_DIR` pointed at a fresh directory), the "
        "first call compiles; *warm*: the on-disk cache in `stzlab/__pycache__` is loaded.",
        "",
    ]
    return "\n".join(lines)


def write_atomic(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


if __name__ == "__main__":
    main()
