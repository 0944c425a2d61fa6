"""Benchmark of streaming slip-event detection (``stzlab events FILE``) on 10 kHz logs.

    python3 benchmarks/bench_events.py          # 3.6 M and 36 M samples (about 5 min)
    python3 benchmarks/bench_events.py --full   # adds 360 M samples (10 h at 10 kHz; ~12 GB on disk)
    python3 benchmarks/bench_events.py --quick  # 3.6 M only
    python3 benchmarks/bench_events.py --check  # 36 M, default chunk only: the <= 2.5 x floor check
    python3 benchmarks/bench_events.py --check --baseline REV  # and paired A/B against a git revision (or DIR)

Each record is a saw-tooth (linear stick of 8-12 s, 3 ms half-cosine drops of 0.3-0.6
MPa, 1e-3 MPa Gaussian noise) with constant normal stress and a slowly compacting layer,
written piece by piece to a Parquet file (time, shear_stress, normal_stress,
layer_thickness; 64 Ki-row groups, as ``stzlab`` writes), so generation never holds the
record either. Every measurement is a whole fresh process (interpreter start, imports,
work, exit), side by side in the same run:

- floor: read the four columns the catalogue needs (time, shear and normal stress, layer
  thickness) with pyarrow, batch by batch, and make one numpy pass over the stress (its
  minimum and maximum); and the same for time and shear stress alone. Its columns come
  through pyarrow's ``to_numpy``, which imports pandas (about 0.3 CPU-s), as a user's script
  would; the four-column floor read from the columns' buffers instead (no pandas), as
  ``stzlab events`` reads them, is reported beside it;
- events: ``stzlab events FILE --json --chunk-rows R`` (the CLI, whole);

medians of the repeats; peak RSS is each process's own maximum, CPU time its user + system
time (children included). The target (issue 32): at 36 M samples and the default chunk,
the events run within TARGET_RATIO x the 4-column floor's wall time and at least
TARGET_RATE samples per second of the whole process (start-up included). ``--baseline
DIR`` also runs DIR's ``stzlab events`` (another checkout) alternating with this tree's
in the same loop, and reports the paired ratios (this / baseline, per repeat). A true event is found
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
bare = len(sys.argv) > 3  # columns from their buffers: pyarrow's to_numpy imports pandas
for batch in f.iter_batches(batch_size=1 << 20, columns=names):
    arrays = [batch.column(k) for k in range(len(names))]
    if bare:
        cols = [np.frombuffer(a.buffers()[1], np.float64, len(a), 8 * a.offset) for a in arrays]
    else:
        cols = [a.to_numpy() for a in arrays]
    tau = cols[1]
    lo, hi, n = min(lo, tau.min()), max(hi, tau.max()), n + len(cols[0])
print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, n)
"""

#: the columns `stzlab events` reads from these logs (all the catalogue needs), and the
#: two the detection itself needs
#: issue 32's targets: events wall time <= TARGET_RATIO x the 4-column floor's at 36 M
#: samples, and >= TARGET_RATE samples/s including start-up
TARGET_RATIO = 2.5
TARGET_RATE = 15.0e6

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


def run(args, root=ROOT):
    """(stdout, wall seconds of the whole process: interpreter start, imports, work and
    exit, peak RSS [MB], CPU seconds: user + system) of ``python ARGS`` in a fresh process
    with ``root`` on the path and as its working directory: ``python -m`` puts the working
    directory first on the path, so from another checkout ``-m stzlab`` would import that
    checkout's stzlab, not ``root``'s (a baseline run would time this tree). Byte-code
    caching is on (as for a user), whatever this shell says."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, *map(str, args)], stdout=out, stderr=err, env=env, cwd=root)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if proc.returncode:
            raise RuntimeError(err.read().decode()[-2000:])
        return out.read().decode(), wall, usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime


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


def measure(path, onsets, chunk_rows, repeats, baseline=None):
    """Median floor (the four columns, and the two) and events runs, alternated; whole
    processes (and the floor's time after its imports). With a ``baseline`` tree, its
    events run too, in the same loop, and the paired ratios."""
    floors, floors2, bare, runs, base = [], [], [], [], []
    for _ in range(repeats):
        line, wall, _rss, cpu = run(["-c", FLOOR, path, ALL_COLUMNS])
        seconds, rss, _n = map(float, line.split())
        floors.append((wall, seconds, rss, cpu))
        line, wall, _rss, _cpu = run(["-c", FLOOR, path, TWO_COLUMNS])
        floors2.append((wall, float(line.split()[0])))
        _line, wall, _rss, cpu = run(["-c", FLOOR, path, ALL_COLUMNS, "bare"])
        bare.append((wall, cpu))
        command = [*EVENTS, path, "--json", "--chunk-rows", chunk_rows]
        if baseline is not None:
            text, wall, rss, cpu = run(command, root=baseline)
            base.append({"wall": wall, "cpu": cpu, "rss_mb": rss, "text": text})
        text, wall, rss, cpu = run(command)
        runs.append(
            {
                "wall": wall,
                "cpu": cpu,
                "rss_mb": rss,
                "text": text,
                "onsets": [e["t_onset"] for e in json.loads(text)["events"]],
            }
        )
    med = statistics.median
    paired = {}
    if base:
        paired = {
            "base_s": med(b["wall"] for b in base),
            "base_cpu_s": med(b["cpu"] for b in base),
            "paired_wall": [r["wall"] / b["wall"] for r, b in zip(runs, base)],
            "paired_cpu": [r["cpu"] / b["cpu"] for r, b in zip(runs, base)],
            "same_output": all(r["text"] == b["text"] for r, b in zip(runs, base)),
        }
    floor, wall = med(f[0] for f in floors), med(r["wall"] for r in runs)
    hits, extra, worst = found(onsets, runs[0]["onsets"])
    return {
        "chunk_rows": chunk_rows,
        "floor_s": floor,
        "floor_inside_s": med(f[1] for f in floors),
        "floor2_s": med(f[0] for f in floors2),
        "floor2_inside_s": med(f[1] for f in floors2),
        "floor_bare_s": med(f[0] for f in bare),
        "floor_bare_cpu_s": med(f[1] for f in bare),
        "floor_rss_mb": max(f[2] for f in floors),
        "events_s": wall,
        "ratio": wall / floor,
        "floor_cpu_s": med(f[3] for f in floors),
        "events_cpu_s": med(r["cpu"] for r in runs),
        "ratios": [r["wall"] / f[0] for r, f in zip(runs, floors)],
        "ratio2": wall / med(f[0] for f in floors2),
        "rss_mb": max(r["rss_mb"] for r in runs),
        "true": int(onsets.size),
        "found": hits,
        "spurious": extra,
        "worst_onset_ms": 1e3 * worst,
        "repeats": repeats,
        **paired,
    }


def target_lines(rows):
    """The issue-32 check at 36 M samples, default chunk (and the paired A/B against the
    baseline tree when it ran)."""
    r = next((r for r in rows if r["samples"] == 36_000_000 and r["chunk_rows"] == 2_000_000), None)
    if r is None:
        return []
    rate = r["samples"] / r["events_s"]
    verdict = {True: "met", False: "NOT met"}
    out = [
        "",
        (
            f"**Target at 36 M samples, default chunk** (medians of {r['repeats']}): events "
            f"{r['events_s']:.2f} s against the 4-column floor's {r['floor_s']:.2f} s, "
            f"**{r['ratio']:.2f} x** the floor (per repeat: {', '.join(f'{x:.2f}' for x in r['ratios'])}; "
            f"target <= {TARGET_RATIO}: {verdict[r['ratio'] <= TARGET_RATIO]}); "
            f"**{rate / 1e6:.1f} M samples/s** including start-up (target >= {TARGET_RATE / 1e6:.0f} M: "
            f"{verdict[rate >= TARGET_RATE]}). CPU: {r['events_cpu_s']:.2f} s against the floor's "
            f"{r['floor_cpu_s']:.2f} s ({r['events_cpu_s'] / r['floor_cpu_s']:.1f} x)."
        ),
    ]
    if "floor_bare_s" in r:
        out += [
            "",
            (
                f"The floor reads its columns with pyarrow's `to_numpy`, which imports pandas (about 0.3 CPU-s); "
                f"read from the columns' buffers instead (as `stzlab events` does) it takes {r['floor_bare_s']:.2f} s "
                f"({r['floor_bare_cpu_s']:.2f} CPU-s), and events is {r['events_s'] / r['floor_bare_s']:.2f} x that."
            ),
        ]
    if "base_s" in r:
        out += [
            "",
            (
                f"Paired against the baseline tree (its run alternating with this tree's, same loop): "
                f"wall {r['events_s']:.2f} s against {r['base_s']:.2f} s, CPU {r['events_cpu_s']:.2f} s "
                f"against {r['base_cpu_s']:.2f} s; this / baseline per repeat, wall "
                f"{', '.join(f'{x:.3f}' for x in r['paired_wall'])}, CPU "
                f"{', '.join(f'{x:.3f}' for x in r['paired_cpu'])} (median CPU ratio "
                f"{statistics.median(r['paired_cpu']):.3f}); outputs byte for byte the same: "
                f"{'yes' if r['same_output'] else 'NO'}."
            ),
        ]
    return out


def table_lines(rows):
    """The table of ``rows`` (CPU columns blank for rows measured before they existed)."""
    lines = [
        "| samples | chunk rows | events true / found / spurious | worst onset [ms] | events [s] | samples/s | floor, 4 columns [s] | × floor | floor, 2 columns [s] | × floor (2) | floor inside [s] | events CPU [s] | floor CPU [s] | × floor CPU | peak RSS [MB] | repeats |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        cpu = (
            f"{r['events_cpu_s']:.2f} | {r['floor_cpu_s']:.2f} | {r['events_cpu_s'] / r['floor_cpu_s']:.1f}"
            if "events_cpu_s" in r
            else " | | "
        )
        lines.append(
            f"| {r['samples']:,} | {r['chunk_rows']:,} | {r['true']} / {r['found']} / {r['spurious']} | "
            f"{r['worst_onset_ms']:.1f} | {r['events_s']:.2f} | {r['samples'] / r['events_s'] / 1e6:.2f} M | "
            f"{r['floor_s']:.2f} | {r['ratio']:.1f} | {r['floor2_s']:.2f} | {r['ratio2']:.1f} | "
            f"{r['floor_inside_s']:.2f} | {cpu} | {r['rss_mb']:.0f} | {r['repeats']} |"
        )
    return lines


def report(rows, generation, when, earlier=None):
    """The report; ``earlier``: the last full run's JSON, shown below a --check run's row."""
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
        *table_lines(rows),
    ]
    lines += target_lines(rows)
    if earlier:
        lines += [
            "",
            f"## The last full run ({earlier['when']}; its own tree and machine load)",
            "",
            *table_lines(earlier["rows"]),
        ]
    lines += scaling_lines((earlier or {}).get("rows", rows))
    lines += [
        "",
        "Generating each record (written piece by piece, never held whole): "
        + ", ".join(f"{n:,} samples {s:.0f} s ({b / 1e9:.1f} GB)" for n, s, b in generation)
        + ".",
        "",
        "Regenerate: `python3 benchmarks/bench_events.py [--full]`, or only the 36 M target check "
        "`python3 benchmarks/bench_events.py --check [--baseline REV]` (about a minute on a quiet "
        "machine, without --baseline; it keeps the last full run's table; `--baseline DIR|REV` adds a "
        "paired A/B against another checkout or git revision). Accuracy of the defaults on "
        "records with known truth: [events_accuracy.md](events_accuracy.md). Where the time goes "
        "(CPU per phase and per kernel, against the floor): [events_profile.md](events_profile.md).",
    ]
    return "\n".join(lines) + "\n"


def scaling_lines(rows):
    """How time and memory grow with the record (default chunk; when 36 M and 360 M ran)."""
    lines = []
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
    return lines


def last_full_run(path):
    """The last full run's JSON (when, rows, generation) from the report a --check run
    replaces, or None."""
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if old.get("check"):
        return old.get("earlier")
    return {k: old[k] for k in ("when", "rows", "generation")}


def baseline_tree(name, tmp):
    """The stzlab tree to compare with: the directory ``name``, or the git revision ``name``
    of this repository extracted under ``tmp`` (its numba cache is filled by the warm-up
    run)."""
    if pathlib.Path(name).is_dir():
        return pathlib.Path(name).resolve()
    tree = tmp / "baseline"
    tree.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", name], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="add the 360 M-sample record")
    ap.add_argument("--quick", action="store_true", help="3.6 M samples only")
    ap.add_argument(
        "--check",
        action="store_true",
        help="36 M samples at the default chunk only (the <= 2.5 x floor check, about a minute)",
    )
    ap.add_argument(
        "--baseline",
        default=None,
        metavar="DIR",
        help="another stzlab checkout, or a git revision of this repository (extracted into the "
        "temporary directory): its events runs alternate with this tree's (paired A/B)",
    )
    ap.add_argument("--tmp", default=None, help="directory for the generated records")
    args = ap.parse_args(argv)
    plan = [] if args.check else [(3_600_000, ((2_000_000, 3),))]
    if args.check:
        plan.append((36_000_000, ((2_000_000, 3),)))
    elif not args.quick:
        plan.append((36_000_000, ((2_000_000, 3), (1_000_000, 1), (4_000_000, 1), (8_000_000, 1))))
    if args.full:
        plan.append((360_000_000, ((2_000_000, 1),)))
    rows, generation = [], []
    with tempfile.TemporaryDirectory(dir=args.tmp, prefix="stzlab-bench-") as tmp:
        baseline = baseline_tree(args.baseline, pathlib.Path(tmp)) if args.baseline else None
        warm = pathlib.Path(tmp) / "warm.parquet"  # numba's on-disk cache filled before any timing
        generate(warm, 300_000)
        run([*EVENTS, warm, "--json"])
        if baseline is not None:
            run([*EVENTS, warm, "--json"], root=baseline)
        for samples, chunks in plan:
            path = pathlib.Path(tmp) / f"log_{samples}.parquet"
            onsets, seconds = generate(path, samples)
            generation.append((samples, seconds, path.stat().st_size))
            print(f"generated {samples:,} samples in {seconds:.0f} s", file=sys.stderr)
            for chunk_rows, repeats in chunks:
                r = measure(path, onsets, chunk_rows, repeats, baseline)
                r["samples"] = samples
                rows.append(r)
                print(json.dumps({k: v for k, v in r.items() if k != "onsets"}), file=sys.stderr)
            path.unlink()
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    out = ROOT / "reports"
    earlier = last_full_run(out / "events_benchmark.json") if args.check else None
    (out / "events_benchmark.md").write_text(report(rows, generation, when, earlier))
    (out / "events_benchmark.json").write_text(
        json.dumps(
            {
                "when": when,
                "check": args.check,
                "baseline": args.baseline,
                "rows": rows,
                "generation": generation,
                "earlier": earlier,
            },
            indent=2,
        )
    )
    print((out / "events_benchmark.md").read_text())


if __name__ == "__main__":
    main()
