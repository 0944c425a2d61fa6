"""Where the time of ``stzlab events`` goes, against the floor (pyarrow reading the four
columns the catalogue needs): CPU seconds per phase of one fresh process, and the share of
each compiled kernel and Python function in the chunk scan (pass 1, one thread, cProfile
with the process CPU clock). CPU time, not wall: the machine is shared.

    python3 benchmarks/events_profile.py [--samples 36000000]

The record is bench_events.py's saw-tooth (generated into a temporary directory unless
--record names one). Writes reports/events_profile.md and .json.
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPORTS = ROOT / "reports"

PHASES = r"""
import functools, gc, json, sys, time
gc.disable()  # as stzlab.cli.main: no collections during the imports, which are then frozen
marks, c, w = [], [time.process_time()], [time.perf_counter()]
def mark(label):
    marks.append((label, time.process_time() - c[0], time.perf_counter() - w[0]))
    c[0], w[0] = time.process_time(), time.perf_counter()
import numpy, pyarrow.parquet
mark("import numpy, pyarrow (the floor pays it too)")
import numba
mark("import numba")
from stzlab.cli import _events_files
from stzlab.events import plan as PL, store as ST, stream
from stzlab.events.detect import DETECTOR_COLUMNS
from stzlab.events.settings import DetectorSettings
from stzlab.data.store import open_store
mark("import stzlab.events, its CLI (kernels loaded lazily; no pandas)")
gc.freeze()
gc.enable()
threads = int(sys.argv[2])
with open_store(sys.argv[1], DETECTOR_COLUMNS) as s:
    blocks = ST.read_sample(s)
    sample = _events_files.sampled_table(blocks)
    plan = PL.make_plan(s, DetectorSettings.of(None).resolve, blocks)
    mark("sampled blocks, record defaults (make_plan; loads the first cached kernels, without numba's full set-up: jitcache.light_cache_loads)")
    parts = stream.cores(s.n_rows, 2_000_000)
    names = tuple(n for n in DETECTOR_COLUMNS if n in s.names)
    found = stream.fan_out(functools.partial(stream.scan_chunk, s, plan, names=names), parts, threads)
    mark("pass 1: read and scan every chunk (2 M rows each)")
    ev = stream.finish_events(s, plan, parts, found, names, threads)
    mark("pass 2 and merge")
print(json.dumps({"marks": marks, "pandas": "pandas" in sys.modules}))
"""

KERNELS = r"""
import cProfile, json, pstats, re, sys, time
from stzlab.data.store import open_store
from stzlab.events import plan as PL, store as ST, stream
from stzlab.events.detect import DETECTOR_COLUMNS
from stzlab.events.settings import DetectorSettings
with open_store(sys.argv[1], DETECTOR_COLUMNS) as s:
    plan = PL.make_plan(s, DetectorSettings.of(None).resolve, ST.read_sample(s))
    parts = stream.cores(s.n_rows, 2_000_000)
    names = tuple(n for n in DETECTOR_COLUMNS if n in s.names)
    stream.scan_chunk(s, plan, parts[0], names)
    pr = cProfile.Profile(time.process_time)
    pr.enable()
    for core in parts[1:]:
        stream.scan_chunk(s, plan, core, names)
    pr.disable()
st = pstats.Stats(pr)
rows = sorted(((v[2], f"{pathlib_name}:{fn}") for (pathlib_name, _, fn), v in
              ((k, v) for k, v in st.stats.items())), reverse=True)
total = sum(v[2] for v in st.stats.values())
print(json.dumps({"total": total, "rows_scanned": parts[-1][1] - parts[1][0],
                  "top": [(t, re.sub(r"^.*?/(?=stzlab/)", "", name.split("site-packages/")[-1])) for t, name in rows[:14]]}))
"""

FLOOR = r"""
import sys, time
c0 = time.process_time()
import numpy as np, pyarrow.parquet as pq
ci = time.process_time()
f = pq.ParquetFile(sys.argv[1], pre_buffer=False)
lo, hi = np.inf, -np.inf
for batch in f.iter_batches(batch_size=1 << 20, columns=["time", "shear_stress", "normal_stress", "layer_thickness"]):
    tau = batch.column(1).to_numpy()
    lo, hi = min(lo, tau.min()), max(hi, tau.max())
print(ci - c0, time.process_time() - ci)
"""


def _run(code, *argv):
    """The last stdout line of ``python -c code argv`` with this tree on the path and one
    OpenBLAS thread, as ``stzlab events`` runs (``cli._blas_threads``)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return (
        subprocess.run(
            [sys.executable, "-c", code, *map(str, argv)], env=env, check=True, capture_output=True, text=True
        )
        .stdout.strip()
        .splitlines()[-1]
    )


REPEATS = 3  # fresh processes per phase table and per floor; medians


def _median_marks(runs):
    """[(label, median CPU s, median wall s)] per phase over the runs' marks."""
    return [
        (marks[0][0], statistics.median(m[1] for m in marks), statistics.median(m[2] for m in marks))
        for marks in zip(*runs)
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=36_000_000)
    ap.add_argument("--record", type=pathlib.Path, help="an existing saw-tooth Parquet record of --samples rows")
    ap.add_argument("--report-only", action="store_true", help="rewrite the report from the last run's JSON")
    args = ap.parse_args()
    if args.report_only:
        write_md(json.loads((REPORTS / "events_profile.json").read_text()))
        return
    with tempfile.TemporaryDirectory() as tmp:
        path = args.record
        if path is None:
            sys.path.insert(0, str(ROOT / "benchmarks"))
            import bench_events

            path = pathlib.Path(tmp) / "record.parquet"
            bench_events.generate(path, args.samples)
        _run(PHASES, path, 1)  # warm the caches (numba, the page cache)
        runs1, runs2, floors = [], [], []
        for _ in range(REPEATS):  # alternated, so a change of the machine's load hits all three
            runs1.append(json.loads(_run(PHASES, path, 1)))
            runs2.append(json.loads(_run(PHASES, path, 2)))
            floors.append([float(x) for x in _run(FLOOR, path).split()])
        kernels = json.loads(_run(KERNELS, path))
    out = {
        "samples": args.samples,
        "repeats": REPEATS,
        "phases_1_thread": _median_marks([r["marks"] for r in runs1]),
        "phases_2_threads": _median_marks([r["marks"] for r in runs2]),
        "pandas_imported": any(r["pandas"] for r in runs1 + runs2),
        "pass1": kernels,
        "floor_cpu": {
            "imports": statistics.median(f[0] for f in floors),
            "read": statistics.median(f[1] for f in floors),
        },
        "floor_read_range": [min(f[1] for f in floors), max(f[1] for f in floors)],
        "load": list(os.getloadavg()),
    }
    (REPORTS / "events_profile.json").write_text(json.dumps(out, indent=1) + "\n")
    write_md(out)


def _summary(p1, floor):
    """The serial start-up, the parallel scan and the best wall time two cores allow, against the floor."""
    cpu = [c for _, c, _ in p1]
    i = next(k for k, (label, _, _) in enumerate(p1) if label.startswith("pass 1"))
    shared, extra, scan, rest = cpu[0], sum(cpu[1:i]), cpu[i], sum(cpu[i + 1 :])
    best = shared + extra + scan / 2 + rest
    total = sum(floor.values())
    return (
        f"Against the floor's {total:.2f} CPU-s: {extra:.2f} CPU-s of start-up the floor does not pay ("
        f"numba, stzlab's imports, loading the cached kernels and the record defaults), all "
        f"serial, and a scan of {scan:.2f} CPU-s, {scan / floor['read']:.1f}× the floor's reading, which "
        f"threads share. With both cores to itself and a perfect split of the scan, a process takes about "
        f"{shared:.2f} + {extra:.2f} + {scan:.2f} / 2 + {rest:.2f} = {best:.2f} s: {best / total:.1f}× the floor. "
        + (
            f"≤ 2.5× the floor ({2.5 * total:.2f} s) needs about {best - 2.5 * total:.2f} s less"
            if best > 2.5 * total
            else f"That leaves {2.5 * total - best:.2f} s below 2.5× the floor ({2.5 * total:.2f} s)"
        )
        + f": the start-up alone is {extra / total:.1f}× the floor. Inside the scan the seeds at every scale "
        f"(`scale_seeds`) and pyarrow's reading of the chunks are the two largest items (table below)."
    )


def _pandas_line(out):
    """Whether the profiled process imported pandas, and what the floor pays for it."""
    said = "imported pandas" if out.get("pandas_imported") else "did not import pandas"
    return (
        f"The profiled `stzlab events` process {said} (the catalogue is `events.columns.Columns` until a "
        "DataFrame is needed; tests/cli/test_events.py holds this). The floor does: pyarrow's `to_numpy` "
        "imports pandas at its first call, about 0.3 CPU-s of the floor's reading."
    )


def write_md(out):
    p1, p2 = out["phases_1_thread"], out["phases_2_threads"]
    total1, total2 = sum(x[1] for x in p1), sum(x[1] for x in p2)
    floor = out["floor_cpu"]
    lines = [
        "# Where the time of `stzlab events` goes",
        "",
        (
            f"Generated by `python3 benchmarks/events_profile.py` on the {out['samples']:,}-sample saw-tooth of "
            "bench_events.py (Parquet, four columns), warm caches, each phase table and the floor the median "
            f"of {out.get('repeats', 1)} fresh processes, alternated. CPU seconds "
            f"(the machine was shared: load average {[round(x, 1) for x in out['load']]} on 2 cores, so wall "
            "times are not comparable)."
        ),
        "",
        "| phase | CPU s, 1 thread | CPU s, 2 threads | wall s, 2 threads |",
        "|---|---:|---:|---:|",
    ]
    for (label, c1, _), (_, c2, w2) in zip(p1, p2):
        label = label.split(" (1 thread")[0]
        lines.append(f"| {label} | {c1:.2f} | {c2:.2f} | {w2:.2f} |")
    lines += [
        f"| **total** | **{total1:.2f}** | **{total2:.2f}** | |",
        "",
        (
            f"The floor (pyarrow reading the same four columns, one numpy pass): {floor['imports']:.2f} CPU-s of "
            f"imports + {floor['read']:.2f} CPU-s of reading = {sum(floor.values()):.2f} CPU-s"
            + (
                " (its reading {:.2f}-{:.2f} CPU-s over the runs)".format(*out["floor_read_range"])
                if "floor_read_range" in out
                else ""
            )
            + f". stzlab events takes {total1 / sum(floor.values()):.1f}× the floor's CPU."
        ),
        "",
        "## Where the time goes",
        "",
        _summary(p1, floor),
        "",
        _pandas_line(out),
        "",
        f"## Pass 1 by function ({out['pass1']['rows_scanned']:,} rows, one thread, cProfile on the CPU clock)",
        "",
        "| CPU s (own time) | share | function |",
        "|---:|---:|---|",
    ]
    tot = out["pass1"]["total"]
    for t, name in out["pass1"]["top"]:
        lines.append(f"| {t:.3f} | {100 * t / tot:.0f} % | `{name}` |")
    lines.append("")
    (REPORTS / "events_profile.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
