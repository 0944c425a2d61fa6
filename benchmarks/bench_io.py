"""Reader throughput: a synthetic 10 kHz, 5-column log in every format, read by stzlab.data
and by the plain baseline (numpy.fromfile for binary, pandas.read_csv for text); and the
look binary -> Parquet conversion (``stzlab read FILE.look --out x.parquet``) side by side
with its floor (numpy.fromfile of the same bytes), the old path and compression choices.

    python3 benchmarks/bench_io.py            # 120 s at 10 kHz (1.2 M rows); conversion of
                                              # 2000 s (20 M rows, 400 MB); < 5 min
    python3 benchmarks/bench_io.py --full     # 1 hour at 10 kHz (36 M rows), the issue's size

Writes reports/io_benchmark.md and reports/io_benchmark.json (``--full``:
reports/io_benchmark_full.md / .json, so both sizes can be kept; ``--convert-only``: only the
conversion section of the existing report is rewritten). MB/s = file size / median
wall time of ``--repeat`` runs. The files go to a temporary directory that is removed.
"""

import argparse
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stzlab import data  # noqa: E402
from stzlab.data.formats import look, xlook_ascii  # noqa: E402

RATE_HZ = 10_000.0
CHUNK = 1_000_000  # rows per chunk for the data.iter_chunks rows
OLD_REF = "f0a0d26"  # the commit before the streamed conversion (look reader 270-390 MB/s)
BEFORE_REF = "5f3e125"  # the commit before the conversion was tuned (streamed 489 MB/s)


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
    reduced = pd.DataFrame(
        {
            "time": t,
            "lp_disp": np.round(5.0 * t + rng.normal(0, 0.05, rows), 4),
            "shear_stress": np.round(38.0 + 0.5 * np.sin(t) + rng.normal(0, 0.01, rows), 5),
            "normal_stress": np.round(75.0 + rng.normal(0, 0.01, rows), 5),
            "layer_thickness": np.round(4000.0 - 0.01 * t + rng.normal(0, 0.1, rows), 3),
        }
    )
    return counts, reduced


def _warm(path):
    """Read the file once so that timings measure parsing, not the disk."""
    with open(path, "rb") as handle:
        while handle.read(1 << 24):
            pass


def median_time(func, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def run(seconds, repeat, workdir):
    rows = int(round(seconds * RATE_HZ))
    counts, reduced = synthetic(rows)
    results = []

    def record(name, path, ours, baseline, baseline_name):
        size = os.path.getsize(path)
        _warm(path)  # both readers then start from the page cache, not from the disk
        t_ours, t_base = median_time(ours, repeat), median_time(baseline, repeat)
        results.append(
            {
                "format": name,
                "rows": rows,
                "columns": 5,
                "mb": size / 1e6,
                "stzlab_s": t_ours,
                "stzlab_mb_s": size / 1e6 / t_ours,
                "baseline": baseline_name,
                "baseline_s": t_base,
                "baseline_mb_s": size / 1e6 / t_base,
                "ratio": t_ours / t_base,
            }
        )
        print(
            f"{name:>16}: {size / 1e6:8.1f} MB  stzlab {size / 1e6 / t_ours:8.1f} MB/s   "
            f"{baseline_name} {size / 1e6 / t_base:8.1f} MB/s",
            flush=True,
        )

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
            record(f"{variant} chunks", path, lambda path=path: _drain(path, CHUNK), baseline, "numpy.fromfile")
        path.unlink()

    path = workdir / "export.txt"
    xlook_ascii.write(
        path,
        {c: reduced[c].to_numpy() for c in reduced},
        units={
            "time": "sec",
            "lp_disp": "micron",
            "shear_stress": "MPa",
            "normal_stress": "MPa",
            "layer_thickness": "micron",
        },
        fmt={"time": "%12.9g"},
    )  # 1e-4 s steps need > 7 digits past 1000 s
    record(
        "xlook-ascii",
        path,
        lambda: data.read(path),
        lambda: pd.read_csv(path, sep=r"\s+", skiprows=5, header=None),
        "pandas.read_csv",
    )
    path.unlink()

    for name, sep in (("csv", ","), ("tsv", "\t")):
        path = workdir / f"reduced.{name}"
        reduced.to_csv(path, sep=sep, index=False)
        record(
            name,
            path,
            lambda path=path: data.read(path),
            lambda path=path, sep=sep: pd.read_csv(path, sep=sep),
            "pandas.read_csv",
        )
        if name == "csv":
            record(
                "csv chunks",
                path,
                lambda path=path: _drain(path, CHUNK),
                lambda path=path: pd.read_csv(path),
                "pandas.read_csv",
            )
        path.unlink()
    return results


# --- look binary -> Parquet -------------------------------------------------------------

#: name -> (what it runs, Python statement timed in a fresh process; {look}, {out} filled in)
CONVERSIONS = {
    "numpy.fromfile (floor)": (
        "np.fromfile of the data bytes, one call, the floor",
        "np.fromfile({look!r}, dtype='>f4', offset={offset})",
    ),
    "hashlib.sha256": ("meta.sha256 of the file (what every read must also do)", "meta.sha256({look!r})"),
    "old: read + write": (
        f"stzlab at {OLD_REF}: data.write(data.read(look)) (pandas -> arrow, snappy, statistics on every column)",
        "data.write(data.read({look!r}), {out!r})",
    ),
    "new: read + write": (
        "data.write(data.read(look)): whole table, the new writer",
        "data.write(data.read({look!r}), {out!r})",
    ),
    "new: streamed (lz4, split floats)": (
        "convert.look_to_parquet: chunks of 2^18 rows, the default (what stzlab read runs)",
        "convert.look_to_parquet({look!r}, {out!r})",
    ),
    "streamed, lz4": (
        "the same, floats PLAIN-encoded",
        "writers.PARQUET_SPLIT_FLOATS = False; convert.look_to_parquet({look!r}, {out!r})",
    ),
    "streamed, snappy, split floats": (
        "the same, snappy",
        "writers.PARQUET_COMPRESSION = 'snappy'; convert.look_to_parquet({look!r}, {out!r})",
    ),
    "streamed, uncompressed": (
        "the same, no compression, floats PLAIN",
        "writers.PARQUET_COMPRESSION = 'none'; writers.PARQUET_SPLIT_FLOATS = False; "
        "convert.look_to_parquet({look!r}, {out!r})",
    ),
    "before: streamed": (
        f"stzlab at {BEFORE_REF}: convert.look_to_parquet (DataFrame chunks, file truncated on opening)",
        "convert.look_to_parquet({look!r}, {out!r})",
    ),
    "before: stzlab read (CLI main)": (
        f"stzlab at {BEFORE_REF}: cli.main(['read', look, '--out', x.parquet]) in process",
        "from stzlab.cli import main; main(['read', {look!r}, '--out', {out!r}])",
    ),
    "old: stzlab read (CLI main)": (
        f"stzlab at {OLD_REF}: cli.main(['read', look, '--out', x.parquet]) in process",
        "from stzlab.cli import main; main(['read', {look!r}, '--out', {out!r}])",
    ),
    "new: stzlab read (CLI main)": (
        "the same now: streams (plausibility, staged rename)",
        "from stzlab.cli import main; main(['read', {look!r}, '--out', {out!r}])",
    ),
    "imports only": ("the process's imports alone (subtract from peak RSS)", "pass"),
}
_PRELUDE = (
    "import os, sys, time; sys.path.insert(0, {root!r}); import numpy as np; "
    "from stzlab import data; from stzlab.data import meta, writers{more}; "
    "c = os.times(); t = time.perf_counter(); {stmt}; t = time.perf_counter() - t; "
    "e = os.times(); cpu = e.user + e.system - c.user - c.system; "
    "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')]; "
    "print(cpu, hwm[0].split()[1] if hwm else 'nan', t)"
)


def _timed_process(stmt, root, more=", convert"):
    """(wall seconds, CPU seconds of all its threads, peak RSS [MB]) of ``stmt`` in a fresh
    Python process, timed after its imports. The peak is the process's VmHWM (Linux; NaN
    elsewhere): getrusage's maxrss would carry the benchmark's own peak across fork and
    exec."""
    code = _PRELUDE.format(root=str(root), more=more, stmt=stmt)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    out = proc.stdout.read()
    if proc.wait():
        raise RuntimeError(f"benchmark process failed: {stmt}")
    cpu, hwm_kb, seconds = out.split()[-3:]
    return float(seconds), float(cpu), float(hwm_kb) / 1024.0


def _old_tree(workdir, ref=OLD_REF):
    """stzlab as of ``ref``, extracted into ``workdir`` (None when git cannot give it)."""
    dest = workdir / f"at-{ref}"
    try:
        blob = subprocess.run(
            ["git", "-C", str(ROOT), "archive", ref, "stzlab"], check=True, capture_output=True
        ).stdout
        dest.mkdir()
        subprocess.run(["tar", "-x", "-C", str(dest)], input=blob, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return dest


def convert_run(rows, repeat, workdir):
    """Side-by-side medians of every CONVERSIONS entry on one look32-f32-be file of ``rows``
    rows x 5 channels (runs interleaved round-robin, so load from other jobs is shared)."""
    counts, _ = synthetic(rows)
    path = workdir / "big.look"
    look.write(path, counts, variant="look32-f32-be")
    del counts
    head, size = look.inspect(path), os.path.getsize(path)
    trees = {"old": _old_tree(workdir), "before": _old_tree(workdir, BEFORE_REF)}
    runs = {name: [] for name in CONVERSIONS if trees.get(name.split(":")[0], ROOT) is not None}
    written = {}
    _warm(path)
    for _ in range(repeat):
        for name in runs:
            out = workdir / "out.parquet"
            out.unlink(missing_ok=True)
            stmt = CONVERSIONS[name][1].format(look=str(path), out=str(out), offset=head["offset"])
            tree = trees.get(name.split(":")[0])
            root, more = (tree, "") if name.startswith("old") else (tree or ROOT, ", convert")
            runs[name].append(_timed_process(stmt, root, more))
            written[name] = out.stat().st_size / 1e6 if out.exists() else None
    path.unlink()
    results = []
    for name, got in runs.items():
        seconds = float(np.median([t for t, _, _ in got]))
        results.append(
            {
                "method": name,
                "what": CONVERSIONS[name][0],
                "rows": rows,
                "channels": 5,
                "mb": size / 1e6,
                "median_s": seconds,
                "runs_s": [t for t, _, _ in got],
                "cpu_s": float(np.median([c for _, c, _ in got])),
                "mb_s": size / 1e6 / seconds if name != "imports only" else None,
                "peak_rss_mb": max(r for _, _, r in got),
                "output_mb": written[name],
            }
        )
        print(
            f"{name:>36}: {seconds:7.3f} s  {size / 1e6 / max(seconds, 1e-9):8.0f} MB/s  "
            f"cpu {results[-1]['cpu_s']:6.3f} s  peak RSS {results[-1]['peak_rss_mb']:6.0f} MB",
            flush=True,
        )
    return results


def convert_lines(conv, repeat):
    """The report's conversion section (markdown lines)."""
    r0 = conv[0]
    lines = [
        "",
        "## look binary -> Parquet (`stzlab read FILE.look --out x.parquet`)",
        "",
        f"One look32-f32-be file of {r0['rows']:,} rows x 5 float32 channels "
        f"({r0['mb']:.0f} MB; the period column makes 6 table columns: float64 time, "
        f"5 x float32). Each row is a fresh Python process timed after its imports; "
        f"rows run interleaved, {repeat} rounds, median shown; MB/s of look file bytes; "
        "peak RSS of the process (imports included: see 'imports only'). Output read back "
        "equals stzlab.data.read(look), values and attrs (tests/data/test_convert.py).",
        "",
        "| method | what | median wall s | MB/s | CPU s (all threads) | peak RSS MB | output MB |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in conv:
        mbs = "" if r["mb_s"] is None else f"{r['mb_s']:.0f}"
        size = "" if r["output_mb"] is None else f"{r['output_mb']:.0f}"
        lines.append(
            f"| {r['method']} | {r['what']} | {r['median_s']:.3f} | {mbs} | "
            f"{r['cpu_s']:.2f} | {r['peak_rss_mb']:.0f} | {size} |"
        )
    return lines + _convert_summary({r["method"]: r for r in conv})


def _convert_summary(by):
    """A paragraph of ratios read off the conversion table (so it stays true on a rerun)."""
    new, floor = by["new: streamed (lz4, split floats)"], by["numpy.fromfile (floor)"]
    plain = by["streamed, uncompressed"]
    out = [
        "",
        f"1-minute load average after these runs: {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} CPUs. Wall-clock MB/s follow the CPU share other jobs leave; "
        "CPU s (user + system, all threads) vary less. "
        f"Streamed conversion (the default): {new['mb_s']:.0f} MB/s, "
        f"{floor['mb_s'] / new['mb_s']:.1f}x the floor's time; "
        f"{new['cpu_s']:.2f} CPU s, of which sha256 alone is "
        f"{by['hashlib.sha256']['cpu_s']:.2f} s "
        f"({new['mb'] / new['cpu_s']:.0f} MB of look file per CPU second).",
    ]
    cli = by["new: stzlab read (CLI main)"]
    out[-1] += f" `stzlab read` (CLI main, in process): {cli['mb_s']:.0f} MB/s, {cli['cpu_s']:.2f} CPU s."
    if "before: streamed" in by:
        was, was_cli = by["before: streamed"], by.get("before: stzlab read (CLI main)")
        out[-1] += (
            f" Before the tuning ({BEFORE_REF}), in the same rounds: streamed "
            f"{was['mb_s']:.0f} MB/s, {was['cpu_s']:.2f} CPU s"
            + (f"; CLI {was_cli['mb_s']:.0f} MB/s, {was_cli['cpu_s']:.2f} CPU s" if was_cli else "")
            + "."
        )
    if "old: read + write" in by:
        old = by["old: read + write"]
        out[-1] += (
            f" The old path: {old['mb_s']:.0f} MB/s, {old['cpu_s']:.2f} CPU s "
            f"({old['mb'] / old['cpu_s']:.0f} MB per CPU second), peak RSS "
            f"{old['peak_rss_mb']:.0f} MB (new: {new['peak_rss_mb']:.0f} MB, bounded by the "
            "chunk size, not the file)."
        )
    out[-1] += (
        f" Compression: lz4 with byte-stream-split floats writes {new['output_mb']:.0f} MB "
        f"for {plain['output_mb']:.0f} MB uncompressed at {new['cpu_s']:.2f} vs "
        f"{plain['cpu_s']:.2f} CPU s, so it is the default (writers.PARQUET_COMPRESSION)."
    )
    return out


def report(results, seconds, repeat, wall, name="io_benchmark", conv=()):
    meta = {
        "seconds": seconds,
        "rate_hz": RATE_HZ,
        "repeat": repeat,
        "wall_s": wall,
        "load_average_1min_at_end": os.getloadavg()[0],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pandas": pd.__version__,
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    lines = [
        "# Reader throughput (benchmarks/bench_io.py)",
        "",
        f"Synthetic log: {seconds:g} s at {RATE_HZ:g} Hz = {results[0]['rows']:,} rows x 5 columns; "
        f"median of {repeat} reads; {meta['cpus']} CPUs shared; Python {meta['python']}, "
        f"numpy {meta['numpy']}, pandas {meta['pandas']}. stzlab.data.read includes sha256 of "
        f"the file, content detection and all checks (NaN, time monotonic, trailing zeros). "
        f"'chunks' rows stream the file through data.iter_chunks({CHUNK:,} rows) and keep nothing.",
        "",
        "| format | file MB | stzlab.data.read s | stzlab MB/s | baseline | baseline s | baseline MB/s | stzlab / baseline time |",
        "|---|---:|---:|---:|---|---:|---:|---:|",
    ]
    for r in results:
        lines.append(
            f"| {r['format']} | {r['mb']:.1f} | {r['stzlab_s']:.3f} | {r['stzlab_mb_s']:.0f} | "
            f"{r['baseline']} | {r['baseline_s']:.3f} | {r['baseline_mb_s']:.0f} | "
            f"{r['ratio']:.2f} |"
        )
    lines += [
        "",
        f"Total benchmark wall time {wall:.0f} s; 1-minute load average at the end "
        f"{meta['load_average_1min_at_end']:.1f} on {meta['cpus']} CPUs (other jobs share "
        f"the machine, so absolute MB/s vary from run to run; compare within a row).",
    ]
    if conv:
        lines += convert_lines(conv, repeat)
    lines.append("")
    out = ROOT / "reports"
    out.mkdir(exist_ok=True)
    (out / f"{name}.md").write_text("\n".join(lines), encoding="utf-8")
    (out / f"{name}.json").write_text(
        json.dumps({"meta": meta, "results": results, "conversion": list(conv)}, indent=2)
    )
    print(f"wrote {out / (name + '.md')}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="1 hour at 10 kHz (36 M rows)")
    parser.add_argument("--seconds", type=float, default=120.0, help="log length [s] (default 120)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing (median is kept)")
    parser.add_argument(
        "--convert-rows",
        type=int,
        default=None,
        help="rows of the look -> Parquet file (default 20 M, --full 36 M; 0: skip)",
    )
    parser.add_argument(
        "--convert-only",
        action="store_true",
        help="skip the reader table; rewrite only the conversion section of the report",
    )
    args = parser.parse_args(argv)
    seconds = 3600.0 if args.full else args.seconds
    conv_rows = args.convert_rows if args.convert_rows is not None else (36_000_000 if args.full else 20_000_000)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="stzlab-bench-") as tmp:
        results = [] if args.convert_only else run(seconds, args.repeat, pathlib.Path(tmp))
        conv = convert_run(conv_rows, args.repeat, pathlib.Path(tmp)) if conv_rows else []
    name = "io_benchmark_full" if args.full else "io_benchmark"
    if not args.convert_only:
        report(results, seconds, args.repeat, time.perf_counter() - start, name=name, conv=conv)
    elif conv:
        replace_conversion(conv, args.repeat, name)


def replace_conversion(conv, repeat, name):
    """``--convert-only``: rewrite the conversion section of an existing report (and the
    "conversion" entry of its JSON), keeping the reader table and its measurements."""
    out = ROOT / "reports"
    md, js = out / f"{name}.md", out / f"{name}.json"
    head = md.read_text(encoding="utf-8").split("\n## look binary -> Parquet")[0].rstrip("\n")
    md.write_text("\n".join([head] + convert_lines(conv, repeat) + [""]), encoding="utf-8")
    stored = json.loads(js.read_text()) if js.exists() else {}
    stored["conversion"] = list(conv)
    stored.setdefault("meta", {})["conversion_load_average_1min_at_end"] = os.getloadavg()[0]
    js.write_text(json.dumps(stored, indent=2))
    print(f"wrote the conversion section of {md}")


if __name__ == "__main__":
    main()
