"""The report of one lab record (``stzlab report``): provenance and sampling, its slip events,
RSF fits of the velocity steps found in it and an STZ fit, each a plain value the notebook
``notebooks/record_report.py`` shows and draws.

:func:`fit_stz_record` is the one place the STZ fit is called (start preset and varied
parameters default to :data:`FIT_START` and :data:`FIT_VARY`). :func:`report_json` is the
JSON the command writes next to the HTML; the notebook publishes it under
:data:`REPORT_MIME` (:func:`publish`) and the command reads it back from the executed
notebook (:func:`published`).
"""

import math
import os

import numpy as np

from .. import data, events
from ..data.meta import sha256
from ..errors import DataError, FitError
from ..events.catalogue import plain
from ..fitting import rsf, stz_defaults
from ..fitting.steps import detect_velocity_changes, window_from_table
from ..model.presets import load_params

REPORT_MIME = "application/vnd.stzlab.record-report+json"
#: STZ fit start and varied parameters: ``fit stz``'s own (``fitting.stz_defaults``: its
#: DEFAULT_START and, with None, its DEFAULT_VARY); the fit's global stage finds sets that
#: stick-slip under the record's loading when the start does not
FIT_START, FIT_VARY = stz_defaults.DEFAULT_START, None
#: velocity steps: rows kept for locating them (the change-point search is O(rows x changes)),
#: seconds of record before a step and load-point displacement [µm] after it in a fit window
#: (as the p655 report, paper/p655.py), fewest rows on either side, most steps fitted
STEP_SEARCH_ROWS, STEP_PRE, STEP_POST_SLIP, STEP_MIN_ROWS, MAX_STEPS = 4000, 20.0, 1000.0, 20, 6
#: most rows of a step window in its fit (every n-th row beyond: the report is an overview, a
#: study of one step fits it whole with ``stzlab fit rsf``)
STEP_FIT_ROWS = 3000
#: lowest load-point velocity [µm/s] that is a loading velocity, not a hold
HOLD_VELOCITY = 1e-3


def read_stick_slip(path, normal_stress=None, columns=None, format=None):
    """The record at ``path`` as every reading command reads it (``stzlab.data.read_record``,
    needing time [s] and shear_stress [MPa]), with a constant normal stress [MPa] when given;
    ``attrs["plausibility"]`` holds the reader's doubts (``data.plausible.check``)."""
    return data.read_record(
        path, format=format, columns=columns, require=("time", "shear_stress"), normal_stress=normal_stress
    )


def provenance(table, path):
    """File, sha256, format, rows, span [s], sampling rates [Hz], columns with units, the
    reader's warnings and plausibility doubts of a record read by :func:`read_stick_slip`."""
    attrs, t = table.attrs, table["time"].to_numpy(float)
    units = attrs.get("units", {})
    return {
        "file": os.path.abspath(path),
        "sha256": attrs.get("sha256") or sha256(path),
        "format": attrs.get("format"),
        "rows": int(len(table)),
        "time_span_s": [float(t[0]), float(t[-1])] if len(t) else None,
        "sampling_rates_hz": list(attrs.get("sampling_rates_hz", [])),
        "columns": [{"name": str(c), "unit": units.get(c, "")} for c in table.columns],
        "warnings": list(attrs.get("warnings", [])),
        "plausibility": list(attrs.get("plausibility", [])),
    }


def event_catalogue(table, detector=None):
    """(catalogue, summary, late statistics) of the record: ``events.detect`` with the
    detector settings ``detector`` (events.DetectorSettings or its fields as a dict; None:
    its defaults), ``events.summarize`` and ``events.late_statistics``. The detector's
    warnings are its notes (``attrs["warnings"]``), said by :func:`record_warnings`, not
    again here."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        cat = events.detect(table, events.DetectorSettings.of(detector))
    return cat, events.summarize(cat), events.late_statistics(cat)


def record_warnings(table, cat):
    """The lines the report says about the record: the reader's plausibility doubts and the
    detector's notes, each problem one line, said once (``data.plausible.said_once``)."""
    from ..data.plausible import said_once

    return said_once(table.attrs.get("plausibility", []), cat.attrs.get("warnings", []))


def plain_warnings():
    """Show every Python warning in the report as one line, 'warning: <message>', each
    message once: no source path and line of stzlab's or a library's code in the HTML."""
    import sys
    import warnings

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"warning: {' '.join(str(message).split())}", file=file or sys.stderr)

    warnings.showwarning = show
    warnings.simplefilter("once")


def step_windows(table, max_steps=MAX_STEPS):
    """(rows, (v_before, v_after) [µm/s]) of each velocity step of the record: changes of the
    load-point velocity (``fitting.steps.detect_velocity_changes`` on at most
    STEP_SEARCH_ROWS rows) between two loading velocities (no holds), each window from
    STEP_PRE s before the step (or the previous change) to STEP_POST_SLIP µm after it (or the
    next change). Empty without lp_disp or mu."""
    if "lp_disp" not in table or "mu" not in table or len(table) < 2 * STEP_MIN_ROWS:
        return []
    t, lp = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    stride = max(1, len(t) // STEP_SEARCH_ROWS)
    velocities, changes = detect_velocity_changes(t[::stride], lp[::stride])
    edges = [t[0], *changes, t[-1]]
    out = []
    for i, tc in enumerate(changes):
        vb, va = velocities[i], velocities[i + 1]
        if min(vb, va) < HOLD_VELOCITY:
            continue
        lo, hi = max(edges[i], tc - STEP_PRE), min(edges[i + 2], tc + STEP_POST_SLIP / va)
        start, step, end = np.searchsorted(t, [lo, tc, hi])
        if min(step - start, end - step) >= STEP_MIN_ROWS:
            out.append(((int(start), int(end)), (float(vb), float(va))))
    return out[:max_steps]


def velocity_steps(table, law="aging", max_steps=MAX_STEPS, source="record"):
    """RSF fits (k fitted, ``fitting.rsf.fit_rsf_free_k``) of every step of
    :func:`step_windows`, each window thinned to at most STEP_FIT_ROWS rows: a list of
    {label, velocities [µm/s], t_step [s], result (FitResult) or None, note}."""
    out = []
    for (start, end), velocities in step_windows(table, max_steps):
        stride = max(1, -(-(end - start) // STEP_FIT_ROWS))
        rows = table.iloc[start:end:stride].reset_index(drop=True)
        try:
            w = window_from_table(
                rows,
                rows=(0, len(rows)),
                velocities=velocities,
                source=f"{source} rows {start}:{end}" + (f" (every {stride})" if stride > 1 else ""),
            )
            res = rsf.fit_rsf_free_k([w], law=law)
            note = "" if res.success else f"did not converge ({res.message})"
        except FitError as exc:
            w, res, note = None, None, str(exc)
        label = f"{velocities[0]:.3g} → {velocities[1]:.3g} µm/s"
        out.append(
            {
                "label": label,
                "velocities": velocities,
                "t_step": w.change_times[0] if w else math.nan,
                "result": res if res is not None and res.success else None,
                "note": note,
            }
        )
    return out


def fit_stz_record(table, params=None, vary=None, max_nfev=200, detector=None, objective=None, jobs=2):
    """The STZ fit of the record (``fitting.stz.fit_stz``: by default its waveform objective),
    started from the preset or file ``params`` (default FIT_START) with ``vary`` (default:
    the fit's own default set) varied, the record catalogued with ``detector``
    (events.DetectorSettings or its fields as a dict; the report's own catalogue): a
    FitResult; FitError when it did not converge."""
    from ..fitting.stz import fit_stz

    base = load_params(params or FIT_START)
    vary = list(vary) if vary else FIT_VARY
    result = fit_stz(
        table,
        base,
        vary,
        objective=objective or stz_defaults.OBJECTIVES[0],
        max_nfev=max_nfev,
        detector=events.DetectorSettings.of(detector),
        jobs=jobs,
    )
    if not result.success:
        raise FitError(f"the STZ fit did not converge after {result.nfev} evaluations ({result.message})")
    return result


def fit_skip_reason(catalogue):
    """Why the STZ fit is skipped for a record with this catalogue, or None: its event
    statistics need ``fitting.stz.MIN_LATE`` late events (after the first, a transient), the
    fit's own rule, so the report says so instead of failing in the fit."""
    from ..fitting.stz import MIN_LATE

    if len(catalogue) < MIN_LATE + 1:
        return (
            f"{len(catalogue)} slip event(s); an event-statistics fit needs at least {MIN_LATE + 1} "
            "(the first is a transient)"
        )
    return None


def overlay_of(table, result):
    """The fitted model against the record (``fitting.overlay.overlay`` of the best parameters)."""
    from ..fitting.overlay import overlay

    return overlay(table, result.details.params)


def cycles_of(table, result, detector=None):
    """The stacked cycles of the record and the fitted model (``fitting.overlay.cycle_overlay``)."""
    from ..fitting.overlay import cycle_overlay

    return cycle_overlay(table, result.details.params, events.DetectorSettings.of(detector))


def check_record(table, path, fit=True):
    """Raise DataError, before the notebook starts, when the record read by :func:`read_stick_slip`
    lacks what the report needs: for the STZ fit a lp_disp and a normal_stress column that
    holds the applied normal stress in MPa (``data.plausible.normal_stress_doubt``: the
    reader's doubt, turned into a refusal because the fit would run on it for minutes and
    fail or fit nonsense)."""
    from ..data.plausible import normal_stress_doubt

    if not fit:
        return
    missing = [c for c in ("lp_disp", "normal_stress") if c not in table]
    if missing:
        hint = "; give --normal-stress MPA" if "normal_stress" in missing else ""
        raise DataError(f"{path}: no {' or '.join(missing)} column for the STZ fit{hint}, or use --no-fit")
    doubt = normal_stress_doubt(table)
    if doubt:
        raise DataError(
            f"{path}: {doubt}; the STZ fit needs the applied normal stress in MPa: give "
            "--normal-stress MPA, or use --no-fit"
        )


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return plain(value)


def report_json(prov, summary, late, steps, fit=None, fit_start=None, overlay=None):
    """The JSON of ``stzlab report``: {"record": provenance, "summary": catalogue summary
    (``n_events`` ...), "late": late-event statistics, "velocity_steps": [...], "fit": the STZ
    fit (``FitResult.to_json`` with its start, best parameters and the overlay's per-event
    means of record and model) or null}; NaN as null."""
    doc = {
        "record": prov,
        "summary": summary,
        "late": late,
        "velocity_steps": [
            {
                "label": s["label"],
                "velocities_um_s": s["velocities"],
                "t_step_s": s["t_step"],
                "note": s["note"],
                "fit": s["result"].to_json() if s["result"] is not None else None,
            }
            for s in steps
        ],
        "fit": None,
    }
    if fit is not None:
        doc["fit"] = dict(fit.to_json(), start=fit_start or FIT_START, best=fit.details.params.to_dict())
        if overlay is not None:
            doc["fit"]["overlay"] = {"shift_s": overlay.shift, "statistics": overlay.statistics}
    return _plain(doc)


def publish(doc):
    """Display the report's JSON in the notebook under REPORT_MIME (read back by :func:`published`)."""
    from IPython.display import display

    display({REPORT_MIME: doc, "text/plain": f"report summary: {doc['summary']['n_events']} slip event(s)"}, raw=True)


def published(nb):
    """The JSON :func:`publish` displayed in the executed notebook ``nb``; None if none."""
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            if REPORT_MIME in o.get("data", {}):
                return o["data"][REPORT_MIME]
    return None


#: the notebook source of the report, in the repository's notebooks/ (as ``stzlab reproduce``)
NOTEBOOK = "record_report.py"


def output_names(record):
    """Names of the files ``stzlab report`` writes for ``record`` in its output directory:
    (<stem>.html, <stem>.json)."""
    stem = os.path.splitext(os.path.basename(os.fspath(record)))[0]
    return f"{stem}.html", f"{stem}.json"


def section_of(nb, index):
    """' (<heading>)': the report section holding cell ``index`` of the executed notebook (the
    last markdown heading above it), so a failure says which part of the record's report
    (its events, velocity steps, STZ fit) it came from; '' when there is none."""
    for cell in reversed(nb.cells[: max(0, int(index)) + 1]):
        if cell.get("cell_type") == "markdown":
            heading = next(
                (ln.lstrip("#").strip() for ln in cell.get("source", "").splitlines() if ln.startswith("#")), ""
            )
            if heading:
                return f" ({heading})"
    return ""


def build(record, out_dir, values, nb_dir=None):
    """Execute the report notebook for ``record`` with ``values`` (its parameters) in a
    scratch directory, then write ``<out_dir>/<stem>.html`` and ``<stem>.json`` (atomically,
    and only when the notebook ran to its end). Returns the JSON document; raises
    StzlabError with the failing cell's error otherwise."""
    import pathlib

    from ..data.writers import release_directory, scratch_directory, write_json
    from ..errors import StzlabError
    from . import reproduce

    record = pathlib.Path(record)
    source = pathlib.Path(nb_dir or reproduce.notebooks_dir()) / NOTEBOOK
    if not source.is_file():
        raise DataError(f"{source}: report notebook not found (run from the stzlab repository)")
    out = pathlib.Path(out_dir)
    tmp = scratch_directory("stzlab-report-")  # removed also when the run is interrupted
    try:
        params = {"record": str(record.resolve()), **values}
        try:
            nb, exc = reproduce.execute(
                source, params, pathlib.Path(tmp) / "report.ipynb", kernel_log=pathlib.Path(tmp) / "kernel.log", cwd=tmp
            )
        except RuntimeError as err:  # the kernel did not start or died (papermill, nbclient)
            raise StzlabError(f"{record}: the report notebook could not run: {' '.join(str(err).split())}") from None
        if exc is not None:
            raise StzlabError(
                f"{record}: the report failed in cell {exc.cell_index}{section_of(nb, exc.cell_index)}: "
                f"{exc.ename}: {' '.join(str(exc.evalue).split())}"
            )
        doc = published(nb)
        if doc is None:
            raise StzlabError(f"{record}: the report notebook published no summary")
        out.mkdir(parents=True, exist_ok=True)
        html, js = output_names(record)
        reproduce.export_html(nb, out / html)
        write_json(doc, out / js)
    finally:
        release_directory(tmp)
    return doc
