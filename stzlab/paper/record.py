"""The report of one lab record (``stzlab report``): provenance and sampling, its slip events,
RSF fits of the velocity steps found in it and an STZ fit, each a plain value the notebook
``notebooks/record_report.py`` shows and draws.

:func:`fit_stz_record` is the one place the STZ fit is called (start preset and varied
parameters default to :data:`FIT_START` and :data:`FIT_VARY`). :func:`report_json` is the
JSON the command writes next to the HTML; the notebook publishes it under
:data:`REPORT_MIME` (:func:`publish`) and the command reads it back from the executed
notebook (:func:`published`).
"""

import os

from .. import data, events
from ..data.meta import sha256
from ..errors import DataError, FitError
from ..events.catalogue import catalogue_meta, plain
from ..fitting import stz_defaults
from ..model.presets import load_params
from ..recordmeta import record_meta

REPORT_MIME = "application/vnd.stzlab.record-report+json"
#: STZ fit start and varied parameters: ``fit stz``'s own (``fitting.stz_defaults``: its
#: DEFAULT_START and, with None, its DEFAULT_VARY); the fit's global stage finds sets that
#: stick-slip under the record's loading when the start does not
FIT_START, FIT_VARY = stz_defaults.DEFAULT_START, None
#: most velocity steps fitted (the report is an overview; ``stzlab fit rsf`` fits every step)
MAX_STEPS = 6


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
    meta, t = record_meta(table), table["time"].to_numpy(float)
    units = meta.units
    return {
        "file": os.path.abspath(path),
        "sha256": meta.sha256 or sha256(path),
        "format": meta.format or None,
        "rows": int(len(table)),
        "time_span_s": [float(t[0]), float(t[-1])] if len(t) else None,
        "sampling_rates_hz": list(meta.sampling_rates_hz),
        "columns": [{"name": str(c), "unit": units.get(c, "")} for c in table.columns],
        "warnings": list(meta.warnings),
        "plausibility": list(meta.plausibility),
    }


def event_catalogue(table, detector=None):
    """(catalogue, summary, late statistics) of the record: ``events.detect`` with the
    detector settings ``detector`` (events.DetectorSettings or its fields as a dict; None:
    its defaults), ``events.summarize`` and ``events.late_statistics``. The detector's
    warnings are its notes (``CatalogueMeta.warnings``), said by :func:`record_warnings`, not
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

    return said_once(list(record_meta(table).plausibility), list(catalogue_meta(cat).warnings))


def plain_warnings():
    """Show every Python warning in the report as one line, 'warning: <message>', each
    message once: no source path and line of stzlab's or a library's code in the HTML."""
    import sys
    import warnings

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"warning: {' '.join(str(message).split())}", file=file or sys.stderr)

    warnings.showwarning = show
    warnings.simplefilter("once")


def velocity_steps(table, law="aging", max_steps=MAX_STEPS, source="record"):
    """RSF fits of the first ``max_steps`` velocity steps of the record, found and fitted as
    ``stzlab fit rsf FILE`` does (``fitting.rsf_steps.fit_steps``: the same windows, detrend
    rule, routes, a − b and one detection of the record's slip events): a list of
    :class:`~stzlab.fitting.rsf_steps.StepFit`. A record without a friction column has it
    formed from its stresses, as every reading command does (``data.meta.derive_shear_stress``:
    mu = shear_stress / normal_stress); empty without lp_disp or either."""
    from ..data.meta import derive_shear_stress
    from ..fitting.rsf_steps import fit_steps

    if "mu" not in table:
        table = table.copy()
        derive_shear_stress(table, {}, ("mu",), [])
    if "lp_disp" not in table or "mu" not in table:
        return []
    return fit_steps(table, law, source=source, max_steps=max_steps)


def step_label(fit):
    """'v1 → v2 µm/s' of a :class:`~stzlab.fitting.rsf_steps.StepFit`."""
    return f"{fit.step.v_before:.3g} → {fit.step.v_after:.3g} µm/s"


def step_rows(steps):
    """One row per step for the report's table: the step, the fit window and pre-step window
    used (time [s]), the reported detrend, a − b with its uncertainty and sign, a, b, Dc, k."""
    rows = []
    for f in steps:
        r, p = f.result, f.routes[0]
        row = {
            "step": step_label(f),
            "t_step [s]": f.step.t_step,
            "window [s]": f"{p.window[0]:.6g}–{p.window[1]:.6g}",
            "pre-step lp_disp [µm]": f"{p.pre_lp[0]:.6g}–{p.pre_lp[1]:.6g}",
            "detrend": p.detrend,
            "a − b": f.a_minus_b,
            "σ(a − b)": f.a_minus_b_stderr,
            "sign determined": f.sign_determined,
            "note": p.note or f.sign_words() or f.k_note,
        }
        if r is not None:
            row.update({n: r.values[n] for n in ("a", "b", "Dc", "k") if n in r.values})
        rows.append(row)
    return rows


def fit_stz_record(
    table, params=None, vary=None, max_nfev=stz_defaults.DEFAULT_MAX_NFEV, detector=None, objective=None, jobs=2
):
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
    """The fitted model against the record (``fitting.overlay.overlay`` of the best parameters;
    of a joint fit, against its reference segment: ``fitting.stz_segments.reference_rows``)."""
    from ..fitting.overlay import overlay
    from ..fitting.stz_segments import reference_rows

    return overlay(reference_rows(table, result), result.details.params)


def cycles_of(table, result, detector=None):
    """The stacked cycles of the record (of a joint fit, its reference segment) and the fitted
    model (``fitting.overlay.cycle_overlay``)."""
    from ..fitting.overlay import cycle_overlay
    from ..fitting.stz_segments import reference_rows

    return cycle_overlay(reference_rows(table, result), result.details.params, events.DetectorSettings.of(detector))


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
    (``n_events`` ...), "late": late-event statistics, "velocity_steps": [the step's JSON of
    ``fit rsf FILE --json`` (docs/rsf.md §6) with label, velocities_um_s, t_step_s, note and
    its primary route's ``FitResult.to_json`` as "fit"], "fit": the STZ
    fit (``FitResult.to_json`` with its start, best parameters and the overlay's per-event
    means of record and model) or null}; NaN as null."""
    doc = {
        "record": prov,
        "summary": summary,
        "late": late,
        "velocity_steps": [
            {
                "label": step_label(s),
                "velocities_um_s": [s.step.v_before, s.step.v_after],
                "t_step_s": s.step.t_step,
                "note": s.routes[0].note,
                **s.to_json(),
                "fit": s.result.to_json() if s.result is not None else None,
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


def notebook_name(record):
    """Name of the executed notebook ``stzlab report`` writes beside the HTML (<stem>.ipynb):
    the HTML hides the code cells and links it, as the reproduce reports do."""
    return os.path.splitext(os.path.basename(os.fspath(record)))[0] + ".ipynb"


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
    scratch directory, then write ``<out_dir>/<stem>.html`` (code cells hidden), ``<stem>.ipynb``
    (the executed notebook, with its code) and ``<stem>.json`` (atomically, and only when the
    notebook ran to its end). Returns the JSON document; raises
    StzlabError with the failing cell's error otherwise."""
    import pathlib

    import nbformat

    from ..data.writers import (
        release_directory,
        scratch_directory,
        write_json,
        write_text,
    )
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
        write_text(nbformat.writes(nb), out / notebook_name(record))
        reproduce.export_html(nb, out / html, source=notebook_name(record))
        write_json(doc, out / js)
    finally:
        release_directory(tmp)
    return doc
