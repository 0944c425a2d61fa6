"""``stzlab info FILE``: what a data file holds (format variant, rows, columns, sampling)."""

import json

from ..recordmeta import record_meta
from .read import add_input_arguments


def register(subparsers):
    p = subparsers.add_parser(
        "info",
        description="Describe a lab or stzlab data file: format variant, "
        "rows, columns with units, duration, sampling rates.",
    )
    add_input_arguments(p, out=False)
    p.add_argument("--json", action="store_true", help="print the description as JSON")
    p.set_defaults(func=run)


def duration(table):
    """Span of the record [s]: last minus first time, except that for look files whose time
    is the cumulative sample period the clock starts at 0, one period before the first
    sample (p655: 4500 s, first sample at t = 1 s)."""
    if "time" not in table or len(table) == 0:
        return None
    t = table["time"].to_numpy(dtype=float)
    start = 0.0 if record_meta(table).time_convention else t[0]
    return float(t[-1] - start)


def describe(table):
    """JSON-ready description of a table read by ``stzlab.data.read``; ``sampling_jitter``:
    the relative rms jitter of the time step (``meta.step_jitter``), gaps left out; ``gaps``:
    the logger dropouts (``meta.time_gaps``: first row after, start [s], length [s])."""
    from ..data import meta

    a = record_meta(table)
    time = table["time"] if "time" in table else None
    return {
        "source": a.source or None,
        "sha256": a.sha256 or None,
        "format": a.format or None,
        "variant": a.variant or None,
        "rows": int(len(table)),
        "columns": [{"name": c, "unit": a.unit(c)} for c in table.columns],
        "duration_s": duration(table),
        "time_range_s": [float(time.iloc[0]), float(time.iloc[-1])] if time is not None and len(time) else None,
        "sampling_rates_hz": list(a.sampling_rates_hz),
        "sampling_segments": [list(s) for s in a.sampling_segments],
        "sampling_jitter": (
            meta.step_jitter(time.to_numpy(dtype=float), list(a.sampling_segments)) if time is not None else None
        ),
        "gaps": (
            [{"row": g.row, "t_s": g.start, "length_s": g.length} for g in meta.time_gaps(time.to_numpy(dtype=float))]
            if time is not None
            else []
        ),
        "warnings": list(a.warnings) + list(a.plausibility),
    }


def gaps_line(gaps, shown=5):
    """'1 gap, 5 s at t = 120 s' for the ``gaps`` of ``describe`` (the first ``shown`` listed)."""
    each = ", ".join(f"{g['length_s']:.3g} s at t = {g['t_s']:.6g} s" for g in gaps[:shown])
    more = f", ... ({sum(g['length_s'] for g in gaps):.3g} s in all)" if len(gaps) > shown else ""
    return f"{len(gaps)} gap{'s' if len(gaps) > 1 else ''}, {each}{more}"


def header_names(path, fmt):
    """Column names of a text or Parquet table's header (None for other formats); ``fmt``:
    the file's format name."""
    from ..data.formats import parquet, text

    if fmt == "parquet":
        return parquet.column_names(path)
    if fmt != "text":
        return None
    head = [line for line in text.read_head(path, 101) if line.strip() and not line.lstrip().startswith("#")]
    return text.split(head[0], text.separator(head[0])[1]) if head else None


def describe_catalogue(table):
    """JSON-ready description of an event catalogue (``stzlab events --out``)."""
    from ..events.catalogue import catalogue_meta

    a = catalogue_meta(table)
    onset = table["t_onset"].to_numpy(dtype=float)
    classes = table["event_class"].astype(str).value_counts().to_dict() if len(table) else {}
    return {
        "source": a.source or None,
        "format": "catalogue",
        "variant": "stzlab events catalogue",
        "rows": int(len(table)),
        "n_events": int(len(table)),
        "columns": [{"name": c, "unit": a.units.get(c, "")} for c in table.columns],
        "onsets_s": [float(onset.min()), float(onset.max())] if len(onset) else None,
        "event_classes": {str(k): int(v) for k, v in classes.items()},
    }


def _print_catalogue(info):
    print(f"file      {info['source']}")
    print(f"format    event catalogue ({info['n_events']} event(s), one row each)")
    if info["onsets_s"] is not None:
        print(f"onsets    {info['onsets_s'][0]:g} .. {info['onsets_s'][1]:g} s")
    if info["event_classes"]:
        print("classes   " + ", ".join(f"{k}: {v}" for k, v in info["event_classes"].items()))
    print("columns")
    for c in info["columns"]:
        print(f"          {c['name']:<18} [{c['unit'] or '-'}]")


def run(args):
    import contextlib
    import io as _io

    from .. import data
    from ..events.catalogue import is_catalogue, read_catalogue
    from .read import read_for_command

    fmt = data.resolve(args.file, args.format, args.columns)[1]  # sniffed once, passed on
    if args.columns is None and args.format is None and is_catalogue(header_names(args.file, fmt.name) or ()):
        info = describe_catalogue(read_catalogue(args.file))
        if args.json:
            print(json.dumps(info, indent=2, ensure_ascii=False))
        else:
            _print_catalogue(info)
        return 0
    with contextlib.redirect_stderr(_io.StringIO()):  # info lists the warnings itself
        table = read_for_command(args.file, args, require=(), format=fmt)
    info = describe(table)
    if args.json:
        print(json.dumps(info, indent=2, ensure_ascii=False))
        return 0
    print(f"file      {info['source']}")
    print(f"sha256    {info['sha256']}")
    print(f"format    {info['format']} ({info['variant']})")
    print(f"rows      {info['rows']}")
    if info["duration_s"] is not None:
        t0, t1 = info["time_range_s"]
        print(f"time      {t0:g} .. {t1:g} s (duration {info['duration_s']:g} s)")
    rates = ", ".join(f"{r:g}" for r in info["sampling_rates_hz"]) or "-"
    print(f"sampling  {rates} Hz")
    for first, last, rate in info["sampling_segments"]:
        print(f"          rows {first}-{last}: {rate:g} Hz")
    if info["gaps"]:
        print(f"gaps      {gaps_line(info['gaps'])}")
    if info["sampling_jitter"]:  # an exact clock says nothing
        print(f"jitter    {100 * info['sampling_jitter']:.2g} % of the time step (rms, worst segment)")
    print("columns")
    for c in info["columns"]:
        print(f"          {c['name']:<18} [{c['unit'] or '-'}]")
    for w in info["warnings"]:
        print(f"warning   {w}")
    return 0
