"""Accuracy of the slip-event detector's defaults on generated records with known truth.

For every named shape of ``stzlab.testing.synthetic`` (full length, three seeds), runs
``stzlab.events.detect`` with its defaults and scores the catalogue against the truth
(``synthetic.score``): precision, recall, largest onset error, largest relative stress-drop
error, relative error of the mean recurrence. Writes reports/events_accuracy.md and .json.

    python3 benchmarks/events_accuracy.py [--seeds 3]
"""

import argparse
import json
import pathlib
import time

import numpy as np

from stzlab import events
from stzlab.testing import synthetic

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(seeds):
    rows = []
    for name, shape in synthetic.SHAPES.items():
        scores, cost = [], []
        for seed in range(seeds):
            rec = synthetic.generate(shape, seed=shape.seed + seed)
            t0 = time.perf_counter()
            cat = events.detect(rec.table)
            cost.append(time.perf_counter() - t0)
            scores.append(synthetic.score(cat, rec.truth, shape.rate_hz))
        rows.append(
            {
                "shape": name,
                "rate_hz": shape.rate_hz,
                "duration_s": shape.duration,
                "drop_duration_s": list(shape.drop_duration),
                "noise": shape.noise,
                "events": int(np.sum([s["n_truth"] for s in scores])),
                "precision": min(s["precision"] for s in scores),
                "recall": min(s["recall"] for s in scores),
                "onset_error_max_s": max(s["onset_error_max"] for s in scores),
                "drop_error_max": max(s["drop_error_max"] for s in scores),
                "recurrence_error_max": max(s["recurrence_error"] for s in scores),
                "detect_s_median": float(np.median(cost)),
            }
        )
    return rows


def markdown(rows, seeds):
    out = [
        "# Slip-event detector: accuracy of the defaults on generated records",
        "",
        f"`python3 benchmarks/events_accuracy.py --seeds {seeds}`: every shape of "
        "`stzlab.testing.synthetic` at full length, seeds 0..{} added to the shape's seed; "
        "worst case over the seeds. Truth is measured by the generator on the noise-free "
        "record (docs/events.md §Synthetic records).".format(seeds - 1),
        "",
        "| shape | sampling | drop duration | noise / stress | events | precision | recall "
        "| onset error max | one sample | drop error max | recurrence error |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        d0, d1 = r["drop_duration_s"]
        out.append(
            f"| {r['shape']} | {r['rate_hz']:g} Hz | {d0:g}-{d1:g} s | {r['noise']:g} "
            f"| {r['events']} | {r['precision']:.3f} | {r['recall']:.3f} "
            f"| {1e3 * r['onset_error_max_s']:.1f} ms | {1e3 / r['rate_hz']:g} ms "
            f"| {100 * r['drop_error_max']:.1f} % | {100 * r['recurrence_error_max']:.2f} % |"
        )
    out += [
        "",
        "Targets (issue): precision and recall >= 0.98, onset error <= max(2 ms, one "
        "sample), stress drop within 5 %, recurrence within 2 %. Rows that miss one are "
        "discussed in docs/events.md §Limits.",
    ]
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    rows = run(args.seeds)
    (ROOT / "reports").mkdir(exist_ok=True)
    (ROOT / "reports" / "events_accuracy.json").write_text(json.dumps(rows, indent=2))
    (ROOT / "reports" / "events_accuracy.md").write_text(markdown(rows, args.seeds))
    print(markdown(rows, args.seeds))


if __name__ == "__main__":
    main()
