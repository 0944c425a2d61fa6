"""Work-precision against the solvers a user who wants speed would pick, at matched error.

Every solver gets the project's own compiled model (``stzlab.model.stz.rhs`` / ``jac``, the
``register_jitable`` kernels): SUNDIALS CVODE (scikit-sundae, BDF, dense, numba RHS and the
analytic Jacobian), LSODA (numbalsoda, a numba cfunc RHS; LSODA forms its own Jacobian),
scipy ``solve_ivp`` Radau with a numba RHS and the analytic Jacobian, and stzlab's radau5.
Loading segments are integrated one after another with the state carried over (as
``stzlab.integrate.simulate`` does); atol = rtol x the model's atol scale (1e-3, 1e-3, 1e-9
for mu, chi, s_pl). LSODA takes one scalar atol, so it integrates s_pl in units of 1e-6 of
its own (scale 1e-3 like the others) and gets atol = rtol x 1e-3.

Cases: stick-slip (table1-r0x10, 8 MPa, 5 µm/s, 100 s), a velocity step (table1, 5 -> 50 µm/s,
60 s + 60 s), a hold (table1, slide 30 s, hold 100 s, slide 30 s) and a hard case (stick-slip
through a normal-stress step 8 -> 12 MPa, 60 s + 60 s, table1-r0x10). Reference: radau5 at
rtol 1e-12; CVODE at 1e-12 is the independent check (their difference is reported). Error =
max |Δmu| on a uniform 0.01 s grid; events = up-crossings of gdot_pl through the imposed
rate whose peak exceeds 10x it, onsets interpolated on the grid. A run *misplaces events* when
its count differs from the reference's or an onset is off by more than 0.1 s.

Matched error: for an error level E, each method's cheapest run (median CPU time of the
repeats) with error <= E that places every event; the ratio is its CPU time over radau5's
at the same E, each with its rtol. Optional dependencies (pip install '.[bench]'): a peer
that does not import is skipped with a note. Writes reports/work_precision_peers.{json,md}
and the peers section of reports/work_precision.md.

Usage: python benchmarks/work_precision_peers.py [--repeats 3] [--quick]
"""

import argparse
import json
import math
import pathlib
import statistics
import time

import numpy as np
from numba import njit

from stzlab import loading as L
from stzlab.integrate import simulate
from stzlab.model import stz
from stzlab.model.presets import load_params

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPORTS = ROOT / "reports"
DT = 0.01
RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
SLOW_RTOLS = (1e-4, 1e-6, 1e-8)  # scipy Radau (Python step loop): fewer points
LEVELS = (1e-3, 1e-5)  # matched error levels, max |Δmu|
CASES = {
    "stick-slip": ("table1-r0x10", L.constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0)),
    "velocity step": ("table1", L.velocity_steps(velocities=(5.0, 50.0), durations=(60.0, 60.0), normal_stress=8.0)),
    "hold": ("table1", L.slide_hold_slide(velocity=5.0, slide=30.0, holds=(100.0,), normal_stress=8.0)),
    "stress step (hard)": (
        "table1-r0x10",
        L.normal_stress_steps(normal_stresses=(8.0, 12.0), durations=(60.0, 60.0), velocity=5.0),
    ),
}
LSODA_SPL = 1e-6  # m: LSODA's unit of s_pl (its one atol then suits all three components)
MARKER = "<!-- peers: written by benchmarks/work_precision_peers.py -->"


@njit(cache=True)
def _rhs(t, y, th):
    out = np.empty(3)
    stz.rhs(t, y, th, out)
    return out


@njit(cache=True)
def _jac(t, y, th):
    out = np.empty((3, 3))
    stz.jac(t, y, th, out)
    return out


@njit(cache=True)
def _rhs_into(t, y, yp, ud):
    stz.rhs(t, y, ud[0], yp)


@njit(cache=True)
def _jac_into(t, y, yp, jj, ud):
    stz.jac(t, y, ud[0], jj)


def _segments(case):
    """[(th, t0, t1, transfer-from normal stress or None)] of a case, SI."""
    preset, load = CASES[case]
    params = load_params(preset)
    out, bounds, p_prev = [], load.boundaries, None
    for i, seg in enumerate(load.segments):
        move = p_prev if p_prev is not None and seg.normal_stress_si != p_prev else None
        out.append(
            (
                stz.pack(params, seg.normal_stress_si, seg.velocity_si),
                bounds[i],
                bounds[i + 1],
                move,
                seg.normal_stress_si,
            )
        )
        p_prev = seg.normal_stress_si
    return params, load, out


def _piecewise(case, step):
    """Integrate segment by segment with ``step(th, t_out, y0) -> (y_out, ok)``; grid output."""
    params, load, segs = _segments(case)
    grid = np.arange(0.0, load.boundaries[-1] + DT / 2, DT)
    y = np.asarray(stz.initial_state(params, load), dtype=float)
    ys = []
    for i, (th, t0, t1, move, p_new) in enumerate(segs):
        if move is not None:
            y = np.asarray(stz.transfer_state(y, move, p_new), dtype=float)
        last = i == len(segs) - 1
        inside = grid[(grid >= t0 - 1e-12) & ((grid < t1 - 1e-12) | last)]
        t_out = np.unique(np.concatenate([[t0], inside, [t1]]))
        y_out, ok = step(th, t_out, y)
        if not ok:
            return None
        keep = np.isin(t_out, inside)
        ys.append(y_out[keep])
        y = y_out[-1].copy()
    return np.concatenate(ys)


def run_radau5(case, rtol):
    params, load, _ = _segments(case)
    grid = np.arange(0.0, load.boundaries[-1] + DT / 2, DT)
    res = simulate(params, load, method="radau5", rtol=rtol, t_eval=grid)
    return res.y if res.ok else None


def run_cvode(case, rtol):
    from sksundae.cvode import CVODE

    def step(th, t_out, y0):
        solver = CVODE(
            _rhs_into,
            userdata=(th,),
            jacfn=_jac_into,
            rtol=rtol,
            atol=rtol * stz.SPEC.atol_scale,
            max_num_steps=200_000,
        )
        r = solver.solve(t_out, y0)
        return np.asarray(r.y), bool(r.success) and len(r.t) == len(t_out)

    return _piecewise(case, step)


def _lsoda_rhs():
    from numba import carray, cfunc, types

    sig = types.void(
        types.double, types.CPointer(types.double), types.CPointer(types.double), types.CPointer(types.double)
    )

    @cfunc(sig, cache=True)
    def rhs(t, u_, du_, p_):
        u, du = carray(u_, (3,)), carray(du_, (3,))
        y = np.empty(3)
        y[0], y[1], y[2] = u[0], u[1], u[2] * LSODA_SPL
        stz.rhs(t, y, carray(p_, (stz.NTH,)), du)
        du[2] /= LSODA_SPL

    return rhs.address


def run_lsoda(case, rtol, _addr=[]):  # noqa: B006 (the compiled cfunc's address, made once)
    from numbalsoda import lsoda

    if not _addr:
        _addr.append(_lsoda_rhs())

    def step(th, t_out, y0):
        u0 = y0 * np.array([1.0, 1.0, 1.0 / LSODA_SPL])
        u, ok = lsoda(_addr[0], u0, t_out, data=th, rtol=rtol, atol=rtol * 1e-3, mxstep=500_000)
        return u * np.array([1.0, 1.0, LSODA_SPL]), bool(ok)

    return _piecewise(case, step)


def run_scipy(case, rtol):
    from scipy.integrate import solve_ivp

    def step(th, t_out, y0):
        sol = solve_ivp(
            lambda t, y: _rhs(t, y, th),
            (t_out[0], t_out[-1]),
            y0,
            method="Radau",
            t_eval=t_out,
            rtol=rtol,
            atol=rtol * stz.SPEC.atol_scale,
            jac=lambda t, y: _jac(t, y, th),
        )
        return sol.y.T, sol.success and sol.y.shape[1] == len(t_out)

    return _piecewise(case, step)


PEERS = {
    "radau5": (run_radau5, None),
    "CVODE": (run_cvode, "sksundae"),
    "LSODA": (run_lsoda, "numbalsoda"),
    "scipy Radau (numba RHS)": (run_scipy, "scipy"),
}


def onsets(case, y):
    """Event onsets [s] on the grid: up-crossings of gdot_pl - imposed rate whose peak is > 10x it."""
    _, load, segs = _segments(case)
    grid = np.arange(0.0, load.boundaries[-1] + DT / 2, DT)
    g, imp = np.empty(len(grid)), np.empty(len(grid))
    for th, t0, t1, _, _ in segs:
        sel = (grid >= t0 - 1e-12) & (grid <= t1 + 1e-12)
        imp[sel] = th[stz.GDOT]
        g[sel] = [stz.plastic_rate(m, c, th)[0] for m, c in y[sel, :2]]
    f = g - imp
    up = np.flatnonzero((f[:-1] <= 0) & (f[1:] > 0) & (imp[1:] > 0))
    out = []
    for k, i in enumerate(up):
        j = up[k + 1] if k + 1 < len(up) else len(f)
        if np.max(g[i:j]) > 10 * imp[i + 1]:
            out.append(grid[i] + DT * f[i] / (f[i] - f[i + 1]))
    return np.array(out)


def measure(case, method, rtol, repeats, ref_y, ref_on):
    fn = PEERS[method][0]
    walls, cpus, y = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        y = fn(case, rtol)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if y is None or cpus[-1] > 2.0:
            break
    row = {
        "case": case,
        "method": method,
        "rtol": rtol,
        "wall_s": statistics.median(walls),
        "cpu_s": statistics.median(cpus),
        "repeats": len(walls),
        "ok": y is not None,
    }
    if y is None or not np.all(np.isfinite(y)):
        row.update(ok=False, max_dmu=math.nan, events=-1, onset_err=math.nan, misplaced=True)
        return row
    on = onsets(case, y)
    n = min(len(on), len(ref_on))
    err = float(np.max(np.abs(on[:n] - ref_on[:n]))) if n else 0.0
    row.update(
        max_dmu=float(np.max(np.abs(y[:, 0] - ref_y[:, 0]))),
        events=len(on),
        onset_err=err,
        misplaced=bool(len(on) != len(ref_on) or err > 0.1),
    )
    return row


def matched(rows, case, level):
    """{method: cheapest row of the case with error <= level and no misplaced event}."""
    out = {}
    for r in rows:
        good = r["case"] == case and r["ok"] and not r["misplaced"] and r["max_dmu"] <= level
        if good and (r["method"] not in out or r["cpu_s"] < out[r["method"]]["cpu_s"]):
            out[r["method"]] = r
    return out


def available():
    notes, ok = {}, []
    for name, (_, module) in PEERS.items():
        try:
            if module:
                __import__(module)
            ok.append(name)
        except ImportError as exc:
            notes[name] = f"skipped: {exc} (pip install '.[bench]')"
    return ok, notes


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="one case, three rtols")
    ap.add_argument("--report-only", action="store_true", help="rewrite the reports from the last run's JSON")
    args = ap.parse_args()
    if args.report_only:
        out = json.loads((REPORTS / "work_precision_peers.json").read_text())
        write_md(out, list(out["references"]))
        return
    methods, notes = available()
    cases = list(CASES)[:1] if args.quick else list(CASES)
    rtols = (1e-4, 1e-6, 1e-8) if args.quick else RTOLS
    rows, refs = [], {}
    for case in cases:
        for m in methods:  # warm-up: compile/load every kernel outside the clock
            PEERS[m][0](case, 1e-4)
        ref_y = run_radau5(case, 1e-12)
        check = run_cvode(case, 1e-12) if "CVODE" in methods else None
        ref_on = onsets(case, ref_y)
        refs[case] = {
            "events": len(ref_on),
            "radau5_vs_cvode_max_dmu": float(np.max(np.abs(ref_y[:, 0] - check[:, 0]))) if check is not None else None,
            "radau5_vs_cvode_onset": float(np.max(np.abs(ref_on - onsets(case, check))))
            if check is not None and len(onsets(case, check)) == len(ref_on) and len(ref_on)
            else None,
        }
        print(case, refs[case], flush=True)
        for rtol in rtols:
            for m in methods:
                if m.startswith("scipy") and rtol not in SLOW_RTOLS:
                    continue
                rows.append(measure(case, m, rtol, args.repeats, ref_y, ref_on))
                print(json.dumps(rows[-1]), flush=True)
    out = {"rows": rows, "references": refs, "notes": notes, "levels": LEVELS}
    (REPORTS / "work_precision_peers.json").write_text(json.dumps(out, indent=1) + "\n")
    write_md(out, cases)


def ratio_table(out, cases):
    lines = [
        "| case | error level (max abs Δmu) | method | rtol | CPU s | wall s | CPU ratio to radau5 |",
        "|---|---|---|---|---|---|---|",
    ]
    for case in cases:
        for level in out["levels"]:
            best = matched(out["rows"], case, level)
            base = best.get("radau5")
            for m in PEERS:
                r = best.get(m)
                if r is None:
                    lines.append(f"| {case} | {level:.0e} | {m} | — | — | — | no run reaches it |")
                    continue
                ratio = f"{r['cpu_s'] / base['cpu_s']:.1f}×" if base else "—"
                lines.append(
                    f"| {case} | {level:.0e} | {m} | {r['rtol']:.0e} | {r['cpu_s']:.4f} | {r['wall_s']:.4f} | {ratio} |"
                )
    return lines


def write_md(out, cases):
    lines = [
        MARKER,
        "## Peers at matched error",
        "",
        (
            "Generated by `python benchmarks/work_precision_peers.py` (one run, side by side). Every solver "
            "calls the project's compiled kernels (`stz.rhs`, `stz.jac`); see the script's docstring for the "
            "cases, reference and event rule. CPU time is the median of the repeats (the machine was shared). "
            "Each figure names the rtol of the run it comes from."
        ),
        "",
    ]
    for case, ref in out["references"].items():
        dmu, onset = ref["radau5_vs_cvode_max_dmu"], ref["radau5_vs_cvode_onset"]
        agree = f"CVODE at rtol 1e-12 agrees to max |Δmu| = {dmu:.1e}" if dmu is not None else "no CVODE check"
        agree += f", onsets to {onset:.1e} s" if onset is not None else ""
        lines.append(
            f"- **{case}**: reference radau5 at rtol 1e-12, {ref['events']} events; {agree} "
            "(what the reference is good to)."
        )
    for name, note in out["notes"].items():
        lines.append(f"- {name}: {note}")
    lines += ["", "### Matched error", ""] + ratio_table(out, cases)
    lines += [
        "",
        "### Every run",
        "",
        ("| case | method | rtol | CPU s | wall s | max abs Δmu | events | onset err [s] | misplaces events |"),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in out["rows"]:
        lines.append(
            f"| {r['case']} | {r['method']} | {r['rtol']:.0e} | {r['cpu_s']:.4f} | {r['wall_s']:.4f} | "
            f"{r['max_dmu']:.2e} | {r['events']} | {r['onset_err']:.2e} | "
            f"{'**YES**' if r['misplaced'] else 'no'} |"
        )
    text = "\n".join(lines) + "\n"
    (REPORTS / "work_precision_peers.md").write_text(text)
    main_md = REPORTS / "work_precision.md"
    old = main_md.read_text()
    head = old.split(MARKER)[0].rstrip() + "\n\n" if MARKER in old else old.rstrip() + "\n\n"
    main_md.write_text(head + text)


if __name__ == "__main__":
    main()
