"""Benchmark of ``stzlab.events.detect`` on synthetic 10 kHz stick-slip records.

    python3 benchmarks/bench_events.py          # 36 s and 6 min records (< 2 min)
    python3 benchmarks/bench_events.py --full   # adds the 1-hour record: 36 M samples

Each record is a saw-tooth (linear stick of 8-12 s, 3 ms half-cosine drops of
0.3-0.6 MPa) plus 1e-3 MPa Gaussian load-cell noise. Reports wall time, samples/s, peak
memory and whether every true event was found (onset within 2 ms), to
``reports/events_benchmark.md`` and ``reports/events_benchmark.json``.
"""

import argparse
import json
import os
import pathlib
import platform
import resource
import sys
import tempfile
import time

import numpy as np
import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stzlab import events  # noqa: E402

RATE_HZ = 1.0e4
NOISE_MPA = 1.0e-3
DROP_S = 3.0e-3


def sawtooth(duration, seed=0):
    """(table, true onsets) of a noisy 10 kHz saw-tooth record lasting ``duration`` s."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * RATE_HZ)) / RATE_HZ
    onsets = 5.0 + np.cumsum(rng.uniform(8.0, 12.0, int(duration / 8) + 2))
    onsets = onsets[onsets < duration - 1.0]
    drops = rng.uniform(0.3, 0.6, onsets.size + 1)
    ends = onsets + DROP_S
    k = np.searchsorted(onsets, t, side="right")  # onsets at or before each sample
    prev_end = np.concatenate(([0.0], ends))[k]
    nxt = np.concatenate((onsets, [duration + 10.0]))[k]
    tau = 4.5 + drops[k] * (t - prev_end) / (nxt - prev_end)  # stick: linear loading
    e = np.maximum(k - 1, 0)
    in_drop = (k > 0) & (t < ends[e])
    s = np.clip((t - onsets[e]) / DROP_S, 0.0, 1.0)
    tau = np.where(in_drop, 4.5 + drops[e] * (1 + np.cos(np.pi * s)) / 2, tau)
    tau += rng.normal(0.0, NOISE_MPA, t.size)
    return pd.DataFrame({"time": t, "shear_stress": tau}), onsets


def run_one(duration):
    table, onsets = sawtooth(duration)
    n = len(table)
    start = time.perf_counter()
    cat = events.detect(table)
    seconds = time.perf_counter() - start
    found = cat.t_onset.to_numpy()
    ok = found.size == onsets.size and bool(np.all(np.abs(found - onsets) <= 2e-3))
    return {"record_s": duration, "samples": n, "events_true": int(onsets.size),
            "events_found": int(found.size), "all_found_within_2ms": ok,
            "seconds": round(seconds, 3), "samples_per_s": round(n / seconds),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)}


def _atomic_write(path, text):
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="include the 1-hour, 36 M-sample record")
    args = parser.parse_args(argv)
    durations = [36.0, 360.0] + ([3600.0] if args.full else [])
    rows = []
    for duration in durations:
        rows.append(run_one(duration))
        print(json.dumps(rows[-1]), flush=True)
    meta = {"python": platform.python_version(), "numpy": np.__version__,
            "machine": platform.machine(), "cpus": os.cpu_count(),
            "load_average": [round(x, 2) for x in os.getloadavg()],
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    reports = ROOT / "reports"
    reports.mkdir(exist_ok=True)
    _atomic_write(reports / "events_benchmark.json",
                  json.dumps({"meta": meta, "results": rows}, indent=2) + "\n")
    lines = ["# stzlab.events.detect benchmark", "",
             "Synthetic 10 kHz stick-slip (saw-tooth, 3 ms drops, 1e-3 MPa noise), default settings.",
             f"Machine: {meta['machine']}, {meta['cpus']} CPUs shared (load average "
             f"{meta['load_average']}), python {meta['python']}, numpy {meta['numpy']}, "
             f"{meta['date_utc']} UTC.", "",
             "| record [s] | samples | events true / found | all within 2 ms | time [s] | samples/s | peak RSS [MB] |",
             "|---:|---:|---:|:---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['record_s']:g} | {r['samples']:,} | {r['events_true']} / {r['events_found']} | "
                     f"{'yes' if r['all_found_within_2ms'] else 'NO'} | {r['seconds']:.2f} | "
                     f"{r['samples_per_s']:,} | {r['peak_rss_mb']:,} |")
    lines += ["", "Peak RSS is the process maximum so far (it includes building the record).",
              "Regenerate: `python3 benchmarks/bench_events.py --full`.", "",
              "Accuracy of the defaults, shape × sampling → precision, recall, onset error, drop error,",
              "recurrence error on generated records with known truth:",
              "[events_accuracy.md](events_accuracy.md) (`python3 benchmarks/events_accuracy.py`).", ""]
    _atomic_write(reports / "events_benchmark.md", "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
