"""Benchmark of streaming slip-event detection (``stzlab events FILE``) on 10 kHz logs.

    python3 benchmarks/bench_events.py          # 3.6 M and 36 M samples (about 5 min)
    python3 benchmarks/bench_events.py --full   # adds 360 M samples (10 h at 10 kHz; ~12 GB on disk)
    python3 benchmarks/bench_events.py --quick  # 3.6 M only

Each record is a saw-tooth (linear stick of 8-12 s, 3 ms half-cosine drops of 0.3-0.6
MPa, 1e-3 MPa Gaussian noise) with constant normal stress and a slowly compacting layer,
written piece by piece to a Parquet file (time, shear_stress, normal_stress,
layer_thickness; 64 Ki-row groups, as ``stzlab`` writes), so generation never holds the
record either. Every measurement is a whole fresh process (interpreter start, imports,
work, exit), side by side in the same run:

- floor: read the four columns the catalogue needs (time, shear and normal stress, layer
  thickness) with pyarrow, batch by batch, and make one numpy pass over the stress (its
  minimum and maximum); and the same for time and shear stress alone;
- events: ``stzlab events FILE --json --chunk-rows R`` (the CLI, whole);

medians of the repeats; peak RSS is each process's own maximum. A true event is found
when a detected onset lies within 0.1 s of it (events are 8-12 s apart); the worst onset
error of the found ones is reported too. Writes reports/events_benchmark.md and .json.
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

ROOT = pathlib.Path(__file__).resolve().parents[1]
RATE_HZ = 1.0e4
NOISE_MPA = 1.0e-3
DROP_S = 3.0e-3
PIECE = 1 << 20  # rows generated and written at a time
GROUP = 1 << 16  # Parquet row group (as stzlab.data.write)

FLOOR = r"""
import resource, sys, time, numpy as np, pyarrow.parquet as pq
t0 = time.perf_counter()
f = pq.ParquetFile(sys.argv[1], pre_buffer=False)
names = sys.argv[2].split(",")
lo, hi, n = np.inf, -np.inf, 0
for batch in f.iter_batches(batch_size=1 << 20, columns=names):
    cols = [batch.column(k).to_numpy() for k in range(len(names))]
    tau = cols[1]
    lo, hi, n = min(lo, tau.min()), max(hi, tau.max()), n + len(cols[0])
print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, n)
"""

#: the columns `stzlab events` reads from these logs (all the catalogue needs), and the
#: two the detection itself needs
ALL_COLUMNS = "time,shear_stress,normal_stress,layer_thickness"
TWO_COLUMNS = "time,shear_stress"

#: the events run: the command as a user runs it (``python -m stzlab events ...``)
EVENTS = ["-m", "stzlab", "events"]


def true_onsets(duration, seed=0):
    """Onsets [s] and drops [MPa] of the saw-tooth (one more drop than onsets)."""
    rng = np.random.default_rng(seed)
    onsets = 5.0 + np.cumsum(rng.uniform(8.0, 12.0, int(duration / 8) + 2))
    onsets = onsets[onsets < duration - 1.0]
    return onsets, rng.uniform(0.3, 0.6, onsets.size + 1)


def piece(first, rows, onsets, drops, duration, rng):
    """Columns of rows first..first+rows-1 of the record."""
    t = (first + np.arange(rows)) / RATE_HZ
    ends = onsets + DROP_S
    k = np.searchsorted(onsets, t, side="right")
    prev_end = np.concatenate(([0.0], ends))[k]
    nxt = np.concatenate((onsets, [duration + 10.0]))[k]
    tau = 4.5 + drops[k] * (t - prev_end) / (nxt - prev_end)
    e = np.maximum(k - 1, 0)
    in_drop = (k > 0) & (t < ends[e])
    s = np.clip((t - onsets[e]) / DROP_S, 0.0, 1.0)
    tau = np.where(in_drop, 4.5 + drops[e] * (1 + np.cos(np.pi * s)) / 2, tau)
    tau += rng.normal(0.0, NOISE_MPA, t.size)
    sn = np.full(t.size, 8.0) + rng.normal(0.0, 1e-3, t.size)
    h = 2000.0 - 1e-3 * t + rng.normal(0.0, 0.05, t.size)
    return {"time": t, "shear_stress": tau, "normal_stress": sn, "layer_thickness": h}


def generate(path, samples, seed=0):
    """Write the record of ``samples`` rows to ``path``; returns (true onsets, seconds)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    duration = samples / RATE_HZ
    onsets, drops = true_onsets(duration, seed)
    rng = np.random.default_rng(seed + 1)
    start = time.perf_counter()
    schema = pa.schema([(n, pa.float64()) for n in ("time", "shear_stress", "normal_stress", "layer_thickness")])
    with pq.ParquetWriter(path, schema, compression="none", use_dictionary=False) as writer:
        for first in range(0, samples, PIECE):
            cols = piece(first, min(PIECE, samples - first), onsets, drops, duration, rng)
            writer.write_table(pa.table(cols, schema=schema), row_group_size=GROUP)
    return onsets, time.perf_counter() - start


def run(args):
    """(stdout, wall seconds of the whole process: interpreter start, imports, work and
    exit, peak RSS [MB]) of ``python ARGS`` in a fresh process. Byte-code caching is on
    (as for a user), whatever this shell says."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, *map(str, args)], stdout=out, stderr=err, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if proc.returncode:
            raise RuntimeError(err.read().decode()[-2000:])
        return out.read().decode(), wall, usage.ru_maxrss / 1024


def found(onsets, detected, within=0.1):
    """(true events with a detected onset within ``within`` s, detected events matching
    none, largest onset error [s] of the matched)."""
    detected = np.sort(np.asarray(detected, dtype=float))
    if detected.size == 0:
        return 0, 0, float("nan")
    j = np.clip(np.searchsorted(detected, onsets), 0, detected.size - 1)
    near = np.minimum(np.abs(detected[j] - onsets), np.abs(detected[np.maximum(j - 1, 0)] - onsets))
    hit = near <= within
    return int(hit.sum()), int(detected.size - hit.sum()), float(near[hit].max()) if hit.any() else float("nan")


def measure(path, onsets, chunk_rows, repeats):
    """Median floor (the four columns, and the two) and events runs, alternated; whole
    processes (and the floor's time after its imports)."""
    floors, floors2, runs = [], [], []
    for _ in range(repeats):
        line, wall, _rss = run(["-c", FLOOR, path, ALL_COLUMNS])
        seconds, rss, _n = map(float, line.split())
        floors.append((wall, seconds, rss))
        line, wall, _rss = run(["-c", FLOOR, path, TWO_COLUMNS])
        floors2.append((wall, float(line.split()[0])))
        text, wall, rss = run([*EVENTS, path, "--json", "--chunk-rows", chunk_rows])
        runs.append({"wall": wall, "rss_mb": rss, "onsets": [e["t_onset"] for e in json.loads(text)["events"]]})
    med = statistics.median
    floor, wall = med(f[0] for f in floors), med(r["wall"] for r in runs)
    hits, extra, worst = found(onsets, runs[0]["onsets"])
    return {
        "chunk_rows": chunk_rows,
        "floor_s": floor,
        "floor_inside_s": med(f[1] for f in floors),
        "floor2_s": med(f[0] for f in floors2),
        "floor2_inside_s": med(f[1] for f in floors2),
        "floor_rss_mb": max(f[2] for f in floors),
        "events_s": wall,
        "ratio": wall / floor,
        "ratio2": wall / med(f[0] for f in floors2),
        "rss_mb": max(r["rss_mb"] for r in runs),
        "true": int(onsets.size),
        "found": hits,
        "spurious": extra,
        "worst_onset_ms": 1e3 * worst,
        "repeats": repeats,
    }


def report(rows, generation, when):
    lines = [
        "# Streaming slip-event detection benchmark",
        "",
        "`stzlab events FILE --json --chunk-rows R` on 10 kHz saw-tooth logs in Parquet (time, shear "
        "stress, normal stress, layer thickness; 3 ms drops of 0.3-0.6 MPa every 8-12 s, 1e-3 MPa "
        "noise). The catalogue needs all four columns (friction and thickness drops), so the floor "
        "is pyarrow reading those four columns plus one numpy pass over the stress; the floor "
        "reading only time and shear stress is shown too. Times are whole processes (interpreter "
        "start, imports, work, exit; `python -m stzlab events`, as a user runs it), each a fresh "
        "process, run side by side and alternated; the median of the repeats. 'floor inside' is "
        "the floor's time after its imports, for comparison with timings taken that way. Peak "
        "RSS is the events process's maximum.",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs shared (load average "
        f"{[round(x, 2) for x in os.getloadavg()]}), python {platform.python_version()}, "
        f"numpy {np.__version__}, {when}.",
        "",
        "| samples | chunk rows | events true / found / spurious | worst onset [ms] | events [s] | samples/s | floor, 4 columns [s] | × floor | floor, 2 columns [s] | × floor (2) | floor inside [s] | peak RSS [MB] | repeats |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['samples']:,} | {r['chunk_rows']:,} | {r['true']} / {r['found']} / {r['spurious']} | "
            f"{r['worst_onset_ms']:.1f} | {r['events_s']:.2f} | {r['samples'] / r['events_s'] / 1e6:.2f} M | "
            f"{r['floor_s']:.2f} | {r['ratio']:.1f} | {r['floor2_s']:.2f} | {r['ratio2']:.1f} | "
            f"{r['floor_inside_s']:.2f} | {r['rss_mb']:.0f} | {r['repeats']} |"
        )
    default = {r["samples"]: r for r in rows if r["chunk_rows"] == 2_000_000}
    if 36_000_000 in default and 360_000_000 in default:
        a, b = default[36_000_000], default[360_000_000]
        lines += [
            "",
            f"Scaling, default chunk: 10 x the samples took {b['events_s'] / a['events_s']:.1f} x the "
            f"time; peak RSS {b['rss_mb']:.0f} MB against {a['rss_mb']:.0f} MB "
            f"({100 * (b['rss_mb'] / a['rss_mb'] - 1):+.0f} %).",
        ]
        if 3_600_000 in default:  # the cost of the added samples, the fixed start-up cost taken out
            c = default[3_600_000]
            lines[-1] += (
                f" The samples added from 36 M to 360 M cost {(b['events_s'] - a['events_s']) / (a['events_s'] - c['events_s']):.1f} x "
                f"those added from 3.6 M to 36 M (linear: 10.0)."
            )
    lines += [
        "",
        "Generating each record (written piece by piece, never held whole): "
        + ", ".join(f"{n:,} samples {s:.0f} s ({b / 1e9:.1f} GB)" for n, s, b in generation)
        + ".",
        "",
        "Regenerate: `python3 benchmarks/bench_events.py [--full]`. Accuracy of the defaults on "
        "records with known truth: [events_accuracy.md](events_accuracy.md). Where the time goes "
        "(CPU per phase and per kernel, against the floor): [events_profile.md](events_profile.md).",
    ]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="add the 360 M-sample record")
    ap.add_argument("--quick", action="store_true", help="3.6 M samples only")
    ap.add_argument("--tmp", default=None, help="directory for the generated records")
    args = ap.parse_args(argv)
    plan = [(3_600_000, ((2_000_000, 3),))]
    if not args.quick:
        plan.append((36_000_000, ((2_000_000, 3), (1_000_000, 1), (4_000_000, 1), (8_000_000, 1))))
    if args.full:
        plan.append((360_000_000, ((2_000_000, 1),)))
    rows, generation = [], []
    with tempfile.TemporaryDirectory(dir=args.tmp, prefix="stzlab-bench-") as tmp:
        warm = pathlib.Path(tmp) / "warm.parquet"  # numba's on-disk cache filled before any timing
        generate(warm, 300_000)
        run([*EVENTS, warm, "--json"])
        for samples, chunks in plan:
            path = pathlib.Path(tmp) / f"log_{samples}.parquet"
            onsets, seconds = generate(path, samples)
            generation.append((samples, seconds, path.stat().st_size))
            print(f"generated {samples:,} samples in {seconds:.0f} s", file=sys.stderr)
            for chunk_rows, repeats in chunks:
                r = measure(path, onsets, chunk_rows, repeats)
                r["samples"] = samples
                rows.append(r)
                print(json.dumps(r), file=sys.stderr)
            path.unlink()
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    out = ROOT / "reports"
    (out / "events_benchmark.md").write_text(report(rows, generation, when))
    (out / "events_benchmark.json").write_text(
        json.dumps({"when": when, "rows": rows, "generation": generation}, indent=2)
    )
    print((out / "events_benchmark.md").read_text())


if __name__ == "__main__":
    main()
