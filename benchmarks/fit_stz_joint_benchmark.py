"""The joint ``fit stz`` of a record with two loadings, against an independent solver: cost
(wall, CPU of this process and its pool workers, machine load) and recovery, beside the fit of
each segment alone. Writes reports/fit_stz_joint_benchmark.md and .json.

Record: the paper's equations integrated again by scipy BDF at rtol 1e-10
(benchmarks/independent_stz.py, not stzlab's solver), glass-beads-8mpa with mu2 = 0.25 and
r0 = 2.1e-3 (it stick-slips at both loadings), 300 s at 5.0 µm/s and then 300 s at 5.81 µm/s
(the state carried over the step), 8 MPa, 10 Hz, 2 kPa load-cell noise.

Run: ``PYTHONPATH=$PWD python3 benchmarks/fit_stz_joint_benchmark.py``.
"""

import json
import os
import pathlib
import resource
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import independent_stz

from stzlab.fitting.stz import fit_stz
from stzlab.model.presets import load_params

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOADINGS = [(5.0, 8.0, 300.0), (5.81, 8.0, 300.0)]
NAMES = ("mu1", "mu2", "G0", "r0")


def cpu_seconds():
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def run(label, table, truth):
    load0, t0, c0 = os.getloadavg()[0], time.perf_counter(), cpu_seconds()
    fit = fit_stz(table, load_params("table1"), jobs=2, say=lambda s: print(f"{label}: {s}", file=sys.stderr))
    wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    doc = fit.to_json()
    params = {
        n: {"value": doc["params"][n]["value"], "stderr": doc["params"][n]["stderr"], "truth": getattr(truth, n)}
        for n in NAMES
    }
    for p in params.values():
        p["z"] = (p["value"] - p["truth"]) / p["stderr"] if p["stderr"] else None
    return {
        "label": label,
        "wall_s": wall,
        "cpu_s": cpu,
        "load_1min": [load0, os.getloadavg()[0]],
        "evaluations": doc["evaluations"],
        "n_residuals": doc["n_residuals"],
        "dof": doc["dof"],
        "chisqr": doc["chisqr"],
        "redchi": doc["chisqr"] / doc["dof"],
        "params": params,
        "segments": doc.get("segments", []),
        "out_of_sample": doc["out_of_sample"],
        "doubts": doc.get("doubts", []),
    }


def markdown(rows, truth):
    out = ["# The joint STZ fit of a two-velocity record (benchmarks/fit_stz_joint_benchmark.py)", ""]
    out += [__doc__.split("\n\n")[1].replace("\n", " "), ""]
    out += [f"Truth: {', '.join(f'{n} = {getattr(truth, n):.6g}' for n in NAMES)}.", ""]
    out += ["| fit | wall s | CPU s | load (1 min) | evaluations | residuals | dof | χ² | χ²/dof |", "|---" * 9 + "|"]
    for r in rows:
        load = "–".join(f"{v:.1f}" for v in r["load_1min"])
        out.append(
            f"| {r['label']} | {r['wall_s']:.0f} | {r['cpu_s']:.0f} | {load} | {r['evaluations']} | "
            f"{r['n_residuals']} | {r['dof']} | {r['chisqr']:.1f} | {r['redchi']:.2f} |"
        )
    out += ["", "Recovered values (value ± σ, (value − truth)/σ):", ""]
    out += ["| fit | " + " | ".join(NAMES) + " |", "|---" * (len(NAMES) + 1) + "|"]
    for r in rows:
        cells = [f"{p['value']:.6g} ± {p['stderr']:.2g} ({p['z']:+.1f})" for p in r["params"].values()]
        out.append(f"| {r['label']} | " + " | ".join(cells) + " |")
    for r in rows:
        if r["segments"]:
            out += ["", f"Segments of the {r['label']} fit:", ""]
            out += ["| segment | time s | events | residuals | χ² | dof | χ²/dof | probability |", "|---" * 8 + "|"]
            out += [
                f"| {s['label']} | {s['t_start']:.1f}–{s['t_end']:.1f} | {s['n_events']} | {s['n_residuals']} | "
                f"{s['chisqr']:.1f} | {s['dof']:.1f} | {s['redchi']:.2f} | {s['probability']:.2g} |"
                for s in r["segments"]
            ]
        out += ["", f"Out of sample ({r['label']}):", ""]
        out += [
            f"- {o['label']} ({o['velocity']:.3g} µm/s, {o['normal_stress']:.3g} MPa): {o['regime']}"
            + (f", recurrence {o['recurrence']:.3g} s" if o["recurrence"] else "")
            for o in r["out_of_sample"]
        ]
        out += [f"- doubt: {d}" for d in r["doubts"]]
    return "\n".join(out) + "\n"


def main():
    truth = load_params("glass-beads-8mpa").replace(mu2=0.25, r0=2.1e-3)
    table = independent_stz.stepped_record(truth, LOADINGS, seed=21)
    step = LOADINGS[0][2]
    rows = [run("joint", table, truth)]
    start = rows[0]["segments"][1]["t_start"]  # the second segment after its transient, as the joint fit takes it
    rows.append(run("5 µm/s alone", table[table.time <= step].reset_index(drop=True), truth))
    rows.append(run("5.81 µm/s alone", table[table.time >= start].reset_index(drop=True), truth))
    (ROOT / "reports" / "fit_stz_joint_benchmark.json").write_text(json.dumps(rows, indent=2, default=float) + "\n")
    (ROOT / "reports" / "fit_stz_joint_benchmark.md").write_text(markdown(rows, truth))


if __name__ == "__main__":
    main()
