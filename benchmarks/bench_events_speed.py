"""Speed of ``stzlab.events.detect`` with the compiled scanning passes against a baseline commit.

    python3 benchmarks/bench_events_speed.py                 # baseline f0a0d26 (numpy passes)
    python3 benchmarks/bench_events_speed.py --base REV --runs 3

Record: the synthetic ``fast`` shape (stzlab.testing.synthetic) over 360 s at 10 kHz (3.6 M
rows) and ``glass_beads`` over 3600 s at 10 Hz. Each run is a fresh process (baseline and
this tree alternating, so both see the same machine load) that reads the record, warms the
compiled code on a short slice and times one ``detect`` of the whole table (file reading
excluded); the table gives the median of the runs. Then a cProfile breakdown of one
``detect`` on this tree, and the JIT compile time on an empty numba cache. Writes
``reports/events_speed.md`` and ``reports/events_speed.json``.
"""

import argparse
import dataclasses
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
BASE = "f0a0d26"

TIMED = r"""
import sys, time, pandas as pd
from stzlab import events
table = pd.read_pickle(sys.argv[1])
events.detect(table.iloc[: min(len(table), 200_000)])  # compile or load the cached kernels
start = time.perf_counter()
cat = events.detect(table)
print(time.perf_counter() - start, len(cat))
"""

COLD = r"""
import sys, time, pandas as pd
start = time.perf_counter()
from stzlab import events
imported = time.perf_counter()
table = pd.read_pickle(sys.argv[1])
t0 = time.perf_counter(); events.detect(table); first = time.perf_counter() - t0
t0 = time.perf_counter(); events.detect(table); second = time.perf_counter() - t0
print(imported - start, first, second)
"""

PROFILE = r"""
import cProfile, pstats, sys, pandas as pd
from stzlab import events
table = pd.read_pickle(sys.argv[1])
events.detect(table.iloc[:200_000])
prof = cProfile.Profile()
prof.enable(); events.detect(table); prof.disable()
rows = []
for (f, line, name), (cc, nc, tt, ct, callers) in pstats.Stats(prof).stats.items():
    if "stzlab" in f or "percentile" in name or "median" in name or "to_numeric" in name:
        rows.append((ct, tt, nc, f.split("stzlab/")[-1].split("site-packages/")[-1] + ":" + name))
for row in sorted(rows, reverse=True)[:40]:
    print("%.4f\t%.4f\t%d\t%s" % row)
"""


def _records(tmp):
    sys.path.insert(0, str(ROOT))
    from stzlab.testing import synthetic

    out = {}
    for label, name, duration in (("10 kHz, 360 s", "fast", 360.0), ("10 Hz, 3600 s", "glass_beads", 3600.0)):
        rec = synthetic.generate(dataclasses.replace(synthetic.SHAPES[name], duration=duration))
        path = pathlib.Path(tmp) / f"{name}.pkl"
        rec.table.to_pickle(path)
        out[label] = (path, len(rec.table), len(rec.truth))
    return out


def _run(code, tree, path, env=None):
    env = dict(os.environ, PYTHONPATH=str(tree), **(env or {}))
    done = subprocess.run(
        [sys.executable, "-c", code, str(path)], env=env, cwd=tree, capture_output=True, text=True, check=True
    )
    return done.stdout


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default=BASE, help="baseline git revision (default %(default)s)")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    load = [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as tmp:
        base = pathlib.Path(tmp) / "base"
        base.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", args.base, "stzlab"], capture_output=True, check=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(base)], input=archive, check=True)
        records = _records(tmp)
        results = {}
        for label, (path, rows, truth) in records.items():
            times = {"base": [], "this": []}
            events = {}
            for _ in range(args.runs):
                for key, tree in (("base", base), ("this", ROOT)):
                    seconds, n = _run(TIMED, tree, path).split()
                    times[key].append(float(seconds))
                    events[key] = int(n)
            med = {k: statistics.median(v) for k, v in times.items()}
            results[label] = {
                "rows": rows,
                "truth_events": truth,
                "events": events,
                "seconds": times,
                "median_s": med,
                "M_samples_per_s": {k: rows / v / 1e6 for k, v in med.items()},
            }
            print(label, json.dumps(results[label]), flush=True)
        big = records["10 kHz, 360 s"][0]
        profile = _run(PROFILE, ROOT, big)
        with tempfile.TemporaryDirectory() as cache:  # empty numba cache, then the same one filled
            cold = [float(x) for x in _run(COLD, ROOT, big, {"NUMBA_CACHE_DIR": cache}).split()]
            warm = [float(x) for x in _run(COLD, ROOT, big, {"NUMBA_CACHE_DIR": cache}).split()]
    compile_s = {
        "cold_first_detect_s": cold[1],
        "cold_second_detect_s": cold[2],
        "warm_cache_first_detect_s": warm[1],
        "warm_cache_second_detect_s": warm[2],
    }
    load.append(os.getloadavg()[0])
    compile_s["load_average_start_end"] = load
    _report(args, results, profile, compile_s)


def _report(args, results, profile, compile_s):
    lines = [
        "# Event detector speed: compiled scanning passes",
        "",
        f"`python3 benchmarks/bench_events_speed.py --base {args.base} --runs {args.runs}`; "
        f"median of {args.runs} runs, each a fresh process, baseline and this tree alternating; "
        "one core; file reading excluded. 1-minute load average "
        f"{compile_s['load_average_start_end'][0]:.1f} at the start, "
        f"{compile_s['load_average_start_end'][1]:.1f} at the end (on {os.cpu_count()} cores: "
        "the absolute times scale with the load, the ratio much less).",
        "",
        "| record | rows | events (truth) | baseline s | this s | baseline M/s | this M/s | speed-up |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for label, r in results.items():
        m, v = r["median_s"], r["M_samples_per_s"]
        lines.append(
            f"| {label} | {r['rows']:,} | {r['events']['this']} ({r['truth_events']}) | "
            f"{m['base']:.3f} | {m['this']:.3f} | {v['base']:.2f} | {v['this']:.2f} | "
            f"{m['base'] / m['this']:.1f}x |"
        )
    lines += [
        "",
        "JIT: first `detect` of the 3.6 M record with an empty numba cache "
        f"{compile_s['cold_first_detect_s']:.2f} s (second {compile_s['cold_second_detect_s']:.2f} s); "
        f"with a filled cache, first {compile_s['warm_cache_first_detect_s']:.2f} s "
        f"(second {compile_s['warm_cache_second_detect_s']:.2f} s).",
        "",
        "Breakdown of one `detect` on the 3.6 M record (cProfile: cumulative s, own s, calls):",
        "",
        "```",
        profile.rstrip(),
        "```",
        "",
    ]
    reports = ROOT / "reports"
    reports.mkdir(exist_ok=True)
    for name, text in (
        ("events_speed.md", "\n".join(lines)),
        ("events_speed.json", json.dumps({"results": results, "compile": compile_s}, indent=1)),
    ):
        tmp = reports / f".{name}.tmp"
        tmp.write_text(text)
        os.replace(tmp, reports / name)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
