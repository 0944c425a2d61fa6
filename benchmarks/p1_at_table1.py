"""What the logged calibrations reach with p1 at Table 1's 2000 Pa (eq (10) not refitted).

Reads every logged set (stzlab.paper.base_rates.logged_sets: the staged, start and targeted
searches of reports/calibration/, re-scored against data/paper_claims.toml), keeps those whose
p1 is Table 1's 2000 Pa (not varied, or varied back to within 1 %), and reports per target how
many meet it, the most targets met together and the best sets. Writes reports/p1_at_table1.md.
Usage: python benchmarks/p1_at_table1.py
"""

import collections
import math
import pathlib

from stzlab.explore import calibrate
from stzlab.paper import base_rates

ROOT = pathlib.Path(__file__).resolve().parents[1]
TABLE1_P1 = 2000.0


def main():
    files = tuple(str(f) for f in base_rates.log_files())
    targets = str(ROOT / "data" / "paper_claims.toml")
    sets = base_rates.logged_sets(files, targets)
    keep = [s for s in sets if abs(float(s.x.get("p1", s.base.get("p1", TABLE1_P1))) / TABLE1_P1 - 1) < 0.01]
    claims = calibrate.load_targets(targets)
    fitted = [t.name for t in claims.targets if t.role == "target"]
    per = collections.Counter(n for s in keep for n, m in s.misfits.items() if m == 0)
    regime = ("stick-slip at 4-8 MPa", "steady sliding at 2 MPa and below")
    with_regime = [s for s in keep if all(s.misfits.get(n) == 0 for n in regime)]
    best = sorted(
        keep,
        key=lambda s: (
            -sum(s.misfits.get(n) == 0 for n in fitted),
            sum(min(s.misfits.get(n, 2.0), 2.0) ** 2 for n in fitted),
        ),
    )[:5]
    lines = [
        "# Calibrations with p1 at Table 1's value (2000 Pa)\n",
        (
            f"Made by `python benchmarks/p1_at_table1.py` from {len(sets)} logged sets of `reports/calibration/`; "
            f"{len(keep)} of them keep p1 = 2000 Pa (the staged search's stages r, r0, r+r0 and the sets varied "
            "without p1). No new search was run.\n"
        ),
        "| target | sets meeting it |",
        "|---|---|",
    ]
    lines += [f"| {t.name} ({t.role}) | {per.get(t.name, 0)} |" for t in claims.targets]
    lines += [
        "",
        (
            f"Sets with Fig 4's regime (stick-slip at 4-8 MPa and steady at 2 MPa): **{len(with_regime)}**; "
            f"of these with the 8 MPa recurrence in 10-20 s: "
            f"**{sum(s.misfits.get('recurrence 10-20 s at 8 MPa') == 0 for s in with_regime)}**.\n"
        ),
        "Best sets (most calibration targets met, then the graded distance):\n",
        "| targets met | graded distance | varied values |",
        "|---|---|---|",
    ]
    for s in best:
        met = sum(s.misfits.get(n) == 0 for n in fitted)
        dist = sum(min(s.misfits.get(n, 2.0), 2.0) ** 2 for n in fitted)
        lines.append(
            f"| {met} of {len(fitted)} | {dist:.3g} | "
            + ", ".join(f"{k} = {v:.4g}" for k, v in s.x.items() if isinstance(v, float) and math.isfinite(v))
            + " |"
        )
    (ROOT / "reports" / "p1_at_table1.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
