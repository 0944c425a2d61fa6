"""Rebuild the ``glass-beads-8mpa`` preset with ``stzlab fit stz``'s own fit (issue 23 point 6).

There is no licensed raw record, so a record with the catalogued statistics of the PSU
glass-bead record at 8 MPa and 5.81 µm/s (issue 16; data/paper_claims.toml group
psu-glass-beads-8mpa) is synthesised by ``stzlab.testing.synthetic`` (shape
``glass_beads_catalogued``: independent of the STZ model) and fitted from the command's
defaults: Table 1 as the start, the default parameters (Table 1 "B" class plus r0), the
global stage, least squares. The preset is written with its provenance, and the paper's
claims are evaluated on it (reports/glass_beads_preset.md).

    python3 benchmarks/glass_beads_preset.py
"""

import json
import pathlib
import time

from stzlab.explore import calibrate
from stzlab.fitting.stz import fit_stz
from stzlab.model.presets import PRESET_DIR
from stzlab.testing import synthetic

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLAIMS = ROOT / "data" / "paper_claims.toml"
#: the varied parameters: Table 1's B class plus r0, the four the record's five statistics
#: determine (with B too, fit stz's default, the five are fitted by a degenerate set pinned at
#: the mu1 and mu2 range edges, |corr| > 0.97, that no longer stick-slips at 5 µm/s)
VARY = ("mu1", "mu2", "G0", "r0")
#: the claims file's record targets this preset is fitted to (its claims of the paper are predictions)
RECORD_TARGETS = [
    "record: recurrence 9.66 s",
    "record: stress drop 0.68 MPa",
    "record: friction at the peak 0.445",
    "record: friction at the trough 0.360",
    "record: stick-phase loading rate 0.082 MPa/s",
]
CATALOGUED = {"mu_drop": 0.085, "mu_peak": 0.445, "mu_trough": 0.360, "recurrence": 9.66, "loading_rate": 0.082}


def main():
    rec = synthetic.generate("glass_beads_catalogued")
    t0 = time.perf_counter()
    # the catalogue has no thickness drop: the synthetic layer_thickness column is not a measurement
    fit = fit_stz(rec.table.drop(columns="layer_thickness"), vary=list(VARY), normal_stress=8.0, say=print)
    wall = time.perf_counter() - t0
    vary = list(fit.values)
    changed = ", ".join(f"{n} = {getattr(fit.details.params, n):.4g}" for n in vary)
    doc = {
        "_description": f"stzlab fit stz --vary mu1,mu2,G0,r0 from Table 1 (varied {', '.join(vary)}: Table 1's "
        f"B class plus r0) on a synthetic record with the catalogued statistics of the PSU "
        f"glass-bead record at 8 MPa and 5.81 µm/s: {changed}; every other parameter is Table 1's",
        "_source": "benchmarks/glass_beads_preset.py (stzlab.testing.synthetic shape glass_beads_catalogued; "
        "catalogued values: issue 16, data/paper_claims.toml group psu-glass-beads-8mpa)",
        "_calibrated_on": RECORD_TARGETS,
        **fit.details.params.to_dict(),
    }
    (PRESET_DIR / "glass-beads-8mpa.json").write_text(json.dumps(doc, indent=2) + "\n")
    ev = calibrate.evaluate(fit.details.params, calibrate.load_targets(CLAIMS))
    lines = [
        "# glass-beads-8mpa, rebuilt by `stzlab fit stz`",
        "",
        "Made by `benchmarks/glass_beads_preset.py`: a 300 s, 10 Hz synthetic record "
        "(`stzlab.testing.synthetic`, shape `glass_beads_catalogued`, not the STZ model) with the catalogued "
        "statistics of the PSU glass-bead record at 8 MPa and 5.81 µm/s, fitted by `stzlab fit stz --vary mu1,mu2,G0,r0` from Table 1 "
        f"in {wall:.0f} s ({fit.nfev} least-squares runs after the global stage and Nelder-Mead).",
        "",
        f"Varied (Table 1's B class plus r0): {changed}. Every other parameter is Table 1's (r = 1).",
        "",
        "| statistic | catalogued | synthetic record (detector) | fitted model (detector) |",
        "|---|---|---|---|",
    ]
    for k, s in fit.details.statistics.items():
        lines.append(
            f"| {k} | {CATALOGUED.get(k, float('nan')):.4g} | {s['record']:.4g} ± {s['stderr']:.2g} | "
            f"{s['model']:.4g} |"
        )
    lines += [
        "",
        "The paper's claims on this set (`data/paper_claims.toml`, runs at 5 µm/s unless noted):",
        "",
        "| claim | misfit (0 = met) |",
        "|---|---|",
    ]
    lines += [f"| {name} | {m:.3g} |" for name, m in ev.misfits.items()]
    lines += [
        "",
        "Per run:",
        "",
        "| run | events after the first | recurrence [s] | stress drop [MPa] | thickness drop [µm] |",
        "|---|---|---|---|---|",
    ]
    for key, q in ev.per_run.items():
        lines.append(
            f"| {key} MPa | {q.n_events:.0f} | {q.recurrence:.3g} | {q.stress_drop:.3g} | {q.thickness_drop:.3g} |"
        )
    if fit.details.unconstrained:
        lines += [
            "",
            "Not constrained by the record: " + "; ".join(f"{k} ({v})" for k, v in fit.details.unconstrained.items()),
        ]
    out = ROOT / "reports" / "glass_beads_preset.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
