"""Reader throughput: a synthetic 10 kHz, 5-column log in every format, read by stzlab.data
and by the plain baseline (numpy.fromfile for binary, pandas.read_csv for text).

    python3 benchmarks/bench_io.py            # 120 s at 10 kHz (1.2 M rows), < 3 min
    python3 benchmarks/bench_io.py --full     # 1 hour at 10 kHz (36 M rows), the issue's size

Writes reports/io_benchmark.md and reports/io_benchmark.json (``--full``:
reports/io_benchmark_full.md / .json, so both sizes can be kept). MB/s = file size / best
wall time of ``--repeat`` reads. The files go to a temporary directory that is removed.
"""

import argparse
import json
import os
import pathlib
import platform
import sys
import tempfile
import time

import numpy as np
import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stzlab import data  # noqa: E402
from stzlab.data import look, xlook_ascii  # noqa: E402

RATE_HZ = 10_000.0
CHUNK = 1_000_000  # rows per chunk for the data.iter_chunks rows


def _drain(path, rows):
    """Read ``path`` chunk by chunk, keeping nothing (the streaming use)."""
    n = 0
    for chunk in data.iter_chunks(path, rows=rows):
        n += len(chunk)
    return n


def synthetic(rows, seed=0):
    """Five channels of a 10 kHz log: raw look counts and the same as a reduced table."""
    rng = np.random.default_rng(seed)
    t = np.arange(1, rows + 1) / RATE_HZ
    counts = {
        "Time": np.ones(rows),  # sample period: 1 tick of 1e-4 s = 10 kHz
        "Vert_Disp": np.round(-30000 + 0.5 * t * 10 + rng.normal(0, 2, rows)),
        "Vert_Load": np.round(-20000 + 100 * np.sin(t) + rng.normal(0, 3, rows)),
        "Hor_Disp": np.round(-15000 + rng.normal(0, 2, rows)),
        "Hor_Load.": np.round(-9000 + rng.normal(0, 2, rows)),
    }
    reduced = pd.DataFrame({
        "time": t,
        "lp_disp": np.round(5.0 * t + rng.normal(0, 0.05, rows), 4),
        "shear_stress": np.round(38.0 + 0.5 * np.sin(t) + rng.normal(0, 0.01, rows), 5),
        "normal_stress": np.round(75.0 + rng.normal(0, 0.01, rows), 5),
        "layer_thickness": np.round(4000.0 - 0.01 * t + rng.normal(0, 0.1, rows), 3),
    })
    return counts, reduced


def _warm(path):
    """Read the file once so that timings measure parsing, not the disk."""
    with open(path, "rb") as handle:
        while handle.read(1 << 24):
            pass


def best_time(func, repeat):
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def run(seconds, repeat, workdir):
    rows = int(round(seconds * RATE_HZ))
    counts, reduced = synthetic(rows)
    results = []

    def record(name, path, ours, baseline, baseline_name):
        size = os.path.getsize(path)
        _warm(path)  # both readers then start from the page cache, not from the disk
        t_ours, t_base = best_time(ours, repeat), best_time(baseline, repeat)
        results.append({"format": name, "rows": rows, "columns": 5, "mb": size / 1e6,
                        "stzlab_s": t_ours, "stzlab_mb_s": size / 1e6 / t_ours,
                        "baseline": baseline_name, "baseline_s": t_base,
                        "baseline_mb_s": size / 1e6 / t_base, "ratio": t_ours / t_base})
        print(f"{name:>16}: {size / 1e6:8.1f} MB  stzlab {size / 1e6 / t_ours:8.1f} MB/s   "
              f"{baseline_name} {size / 1e6 / t_base:8.1f} MB/s", flush=True)

    for variant in ("look16-f32-be", "look32-f32-be", "look32-f64-le"):
        path = workdir / variant
        look.write(path, counts, variant=variant)
        head = look.inspect(path)
        dtype = f"{'>' if variant.endswith('be') else '<'}f{head['value_bytes']}"
        n = head["records"] * head["columns"]

        def baseline(path=path, dtype=dtype, n=n, offset=head["offset"]):
            return np.fromfile(path, dtype=dtype, count=n, offset=offset)

        record(variant, path, lambda path=path: data.read(path), baseline, "numpy.fromfile")
        if variant == "look32-f32-be":
            record(f"{variant} chunks", path, lambda path=path: _drain(path, CHUNK), baseline,
                   "numpy.fromfile")
        path.unlink()

    path = workdir / "export.txt"
    xlook_ascii.write(path, {c: reduced[c].to_numpy() for c in reduced},
                      units={"time": "sec", "lp_disp": "micron", "shear_stress": "MPa",
                             "normal_stress": "MPa", "layer_thickness": "micron"},
                      fmt={"time": "%12.9g"})  # 1e-4 s steps need > 7 digits past 1000 s
    record("xlook-ascii", path, lambda: data.read(path),
           lambda: pd.read_csv(path, sep=r"\s+", skiprows=5, header=None), "pandas.read_csv")
    path.unlink()

    for name, sep in (("csv", ","), ("tsv", "\t")):
        path = workdir / f"reduced.{name}"
        reduced.to_csv(path, sep=sep, index=False)
        record(name, path, lambda path=path: data.read(path),
               lambda path=path, sep=sep: pd.read_csv(path, sep=sep), "pandas.read_csv")
        if name == "csv":
            record("csv chunks", path, lambda path=path: _drain(path, CHUNK),
                   lambda path=path: pd.read_csv(path), "pandas.read_csv")
        path.unlink()
    return results


def report(results, seconds, repeat, wall, name="io_benchmark"):
    meta = {"seconds": seconds, "rate_hz": RATE_HZ, "repeat": repeat, "wall_s": wall,
            "load_average_1min_at_end": os.getloadavg()[0],
            "python": platform.python_version(), "numpy": np.__version__,
            "pandas": pd.__version__, "machine": platform.machine(),
            "cpus": os.cpu_count()}
    lines = [
        "# Reader throughput (benchmarks/bench_io.py)",
        "",
        f"Synthetic log: {seconds:g} s at {RATE_HZ:g} Hz = {results[0]['rows']:,} rows x 5 columns; "
        f"best of {repeat} reads; {meta['cpus']} CPUs shared; Python {meta['python']}, "
        f"numpy {meta['numpy']}, pandas {meta['pandas']}. stzlab.data.read includes sha256 of "
        f"the file, content detection and all checks (NaN, time monotonic, trailing zeros). "
        f"'chunks' rows stream the file through data.iter_chunks({CHUNK:,} rows) and keep nothing.",
        "",
        "| format | file MB | stzlab.data.read s | stzlab MB/s | baseline | baseline s | baseline MB/s | stzlab / baseline time |",
        "|---|---:|---:|---:|---|---:|---:|---:|",
    ]
    for r in results:
        lines.append(f"| {r['format']} | {r['mb']:.1f} | {r['stzlab_s']:.3f} | {r['stzlab_mb_s']:.0f} | "
                     f"{r['baseline']} | {r['baseline_s']:.3f} | {r['baseline_mb_s']:.0f} | "
                     f"{r['ratio']:.2f} |")
    lines += ["", f"Total benchmark wall time {wall:.0f} s; 1-minute load average at the end "
              f"{meta['load_average_1min_at_end']:.1f} on {meta['cpus']} CPUs (other jobs share "
              f"the machine, so absolute MB/s vary from run to run; compare within a row).", ""]
    out = ROOT / "reports"
    out.mkdir(exist_ok=True)
    (out / f"{name}.md").write_text("\n".join(lines), encoding="utf-8")
    (out / f"{name}.json").write_text(json.dumps({"meta": meta, "results": results}, indent=2))
    print(f"wrote {out / (name + '.md')}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="1 hour at 10 kHz (36 M rows)")
    parser.add_argument("--seconds", type=float, default=120.0, help="log length [s] (default 120)")
    parser.add_argument("--repeat", type=int, default=3, help="reads per timing (best is kept)")
    args = parser.parse_args(argv)
    seconds = 3600.0 if args.full else args.seconds
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="stzlab-bench-") as tmp:
        results = run(seconds, args.repeat, pathlib.Path(tmp))
    report(results, seconds, args.repeat, time.perf_counter() - start,
           name="io_benchmark_full" if args.full else "io_benchmark")


if __name__ == "__main__":
    main()
