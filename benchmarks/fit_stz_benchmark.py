"""The default ``fit stz`` on 300 s, 10 Hz records: cost (wall, CPU of this process and its
pool workers, model evaluations, evaluations per CPU second) and what the fit reports
(varied set, residuals, dof, recovered values against the truth, out-of-sample block, slip
character, stick curvature). Writes reports/fit_stz_benchmark.md and .json.

Records:
* ``known-set``: stzlab's own solver, the glass-beads-8mpa set at 8 MPa and 5.81 µm/s, 2 kPa
  load-cell noise (the synthetic truth the recovery is judged against);
* ``independent-stick-slip``: the paper's equations integrated again by scipy BDF at rtol
  1e-10 (benchmarks/independent_stz.py, not stzlab's solver), a set that is none of the
  presets (glass-beads-8mpa with mu2 = 0.25, r0 = 2.1e-3), same loading and noise;
* ``slow-slip``: the project's kinematic quartz slow-slip shape (stzlab.testing.synthetic
  ``quartz_slow``: 0.15 MPa drops lasting about 1.5 s at 10 MPa); no STZ set we tried slips
  slowly, so this record is no STZ model at all.

Run: ``PYTHONPATH=$PWD python3 benchmarks/fit_stz_benchmark.py [--quick]`` (the machine's
load changes the wall time; the CPU time is the figure to compare with a budget).
"""

import json
import pathlib
import resource
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import independent_stz

from stzlab.fitting.stz import fit_stz
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.testing import synthetic

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOISE_MPA = 2e-3


def records(quick=False):
    """{name: (table, truth STZParams or None)}."""
    truth = load_params("glass-beads-8mpa")
    duration = 150.0 if quick else 300.0
    tb = simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=duration), dt=0.1).table()
    tb["shear_stress"] += np.random.default_rng(3).normal(0.0, NOISE_MPA, len(tb))
    tb["mu"] = tb["shear_stress"] / tb["normal_stress"]
    out = {"known-set": (tb[["time", "shear_stress", "normal_stress", "lp_disp", "mu"]], truth)}
    if quick:
        return out
    other = truth.replace(mu2=0.25, r0=2.1e-3)
    ind, _ = independent_stz.record(other, 5.81, 8.0, duration, noise_mpa=NOISE_MPA, seed=11)
    out["independent-stick-slip"] = (ind, other)
    slow = synthetic.generate(synthetic.SHAPES["quartz_slow"]).table
    out["slow-slip"] = (slow, None)
    return out


def cpu_seconds():
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, kids.ru_utime + kids.ru_stime


def run_one(name, table, truth):
    lines = []

    def say(text):
        print(f"{name}: {text}", file=sys.stderr, flush=True)

    def line(text):
        lines.append(time.perf_counter())
        say(text)

    t0, (c0, k0) = time.perf_counter(), cpu_seconds()
    fit = fit_stz(table, load_params("table1"), jobs=2, progress=line, say=say)
    wall, (c1, k1) = time.perf_counter() - t0, cpu_seconds()
    doc = fit.to_json()
    cpu = (c1 - c0) + (k1 - k0)
    row = {
        "record": name,
        "wall_s": wall,
        "cpu_s": cpu,
        "cpu_main_s": c1 - c0,
        "cpu_workers_s": k1 - k0,
        "evaluations": fit.details.evaluations,
        "evaluations_per_cpu_s": fit.details.evaluations / cpu,
        "varied": list(fit.values),
        "n_residuals": doc["n_residuals"],
        "n_varied": doc["n_varied"],
        "dof": doc["dof"],
        "chisqr": fit.chisqr,
        "redchi": fit.redchi,
        "model_rejected": doc.get("model_rejected"),
        "values": {
            k: {"value": v, "stderr": fit.stderr.get(k), "truth": None if truth is None else getattr(truth, k)}
            for k, v in fit.values.items()
        },
        "unconstrained": fit.details.unconstrained,
        "out_of_sample": doc["out_of_sample"],
        "slip_character": doc["slip_character"],
        "stick_curvature": doc["stick_curvature"],
        "doubts": fit.doubts(),
        "progress_lines": len(lines),
        "longest_silence_s": max(np.diff([t0, *lines, t0 + wall])),
    }
    if truth is not None:
        row["identifiable"] = {
            "mu1 - mu2": {"value": fit.values["mu1"] - fit.values["mu2"], "truth": truth.mu1 - truth.mu2}
        }
    return row


def markdown(rows):
    intro = (
        "Default varied set, from the Table 1 start, 2 worker processes (benchmarks/fit_stz_benchmark.py). "
        "The machine is shared: CPU time (this process and its workers) is the cost; wall time is as measured."
    )
    header = (
        "| record | wall [s] | CPU [s] | evaluations | evaluations / CPU s | residuals | varied | dof | "
        "reduced chi-square |"
    )
    out = [
        "# fit stz: default fit of 300 s, 10 Hz records",
        "",
        intro,
        "",
        header,
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['record']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['evaluations']} | "
            f"{r['evaluations_per_cpu_s']:.2f} | {r['n_residuals']} | {r['n_varied']} | {r['dof']} | "
            f"{r['redchi']:.3g} |"
        )
    for r in rows:
        out += ["", f"## {r['record']}", ""]
        if r.get("model_rejected"):  # its σ mean nothing: the JSON keeps them, the table does not
            out += [f"Model rejected: {r['model_rejected']}.", ""]
        out += ["| parameter | fitted | σ | truth |", "|---|---|---|---|"]
        for k, v in r["values"].items():
            sig = "–" if v["stderr"] is None or r.get("model_rejected") else f"{v['stderr']:.3g}"
            tru = "–" if v["truth"] is None else f"{v['truth']:.5g}"
            out.append(f"| {k} | {v['value']:.5g} | {sig} | {tru} |")
        out += [
            "",
            "Out of sample:",
            "",
            "| run | v [µm/s] | σn [MPa] | regime | recurrence [s] | μ range |",
            "|---|---|---|---|---|---|",
        ]
        for o in r["out_of_sample"]:
            rec = "–" if o["recurrence"] is None else f"{o['recurrence']:.3g}"
            mu = "–" if o["mu_min"] is None else f"{o['mu_min']:.3f}–{o['mu_max']:.3f}"
            out.append(
                f"| {o['label']} | {o['velocity']:.3g} | {o['normal_stress']:.3g} | {o['regime']} | {rec} | {mu} |"
            )
        out += ["", "Slip character (median duration, peak slip rate, fall rate, class):", ""]
        for side, c in r["slip_character"].items():
            if c:
                bound = "≤ " if c["duration_upper_bound"] else ""
                psr = "–" if c["peak_slip_rate"] is None else f"{c['peak_slip_rate']:.3g} µm/s"
                out.append(f"- {side}: {bound}{c['duration']:.3g} s, {psr}, {c['fall_rate']:.3g} MPa/s, {c['class']}")
        for side, c in r["stick_curvature"].items():
            if c:
                out.append(f"- stick curvature, {side}: early/late rate {c['ratio']:.3g}")
        out += ["", "Doubts:", ""] + [f"- {d}" for d in r["doubts"]] if r["doubts"] else ["", "Doubts: none"]
    return "\n".join(out) + "\n"


def main(argv):
    quick = "--quick" in argv
    only = [a for a in argv if not a.startswith("--")]
    rows = []
    for name, (table, truth) in records(quick).items():
        if only and name not in only:
            continue
        rows.append(run_one(name, table, truth))
        print(
            f"{name}: {rows[-1]['wall_s']:.1f} s wall, {rows[-1]['cpu_s']:.1f} s CPU, "
            f"{rows[-1]['evaluations']} evaluations",
            flush=True,
        )
    reports = ROOT / "reports"
    reports.mkdir(exist_ok=True)
    (reports / "fit_stz_benchmark.json").write_text(json.dumps(rows, indent=2, default=float) + "\n")
    (reports / "fit_stz_benchmark.md").write_text(markdown(rows))


if __name__ == "__main__":
    main(sys.argv[1:])
