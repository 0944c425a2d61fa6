"""Rebuild the paper's figures: execute the notebooks, export self-contained HTML reports.

The notebooks' source of truth is ``notebooks/<name>.py``, jupytext percent format (code as
code: linted, diffed, reviewed). ``build(out_dir, quick=False, only=None, overrides=None)``
reads each with jupytext and executes it with papermill (a fresh kernel per notebook):
papermill inserts an ``injected-parameters`` cell after the cell tagged ``parameters`` with
``quick``, ``figures_dir`` (``"figures"``: the kernel runs in the staging directory) and any
overrides, and records them in the notebook's metadata (read back with the defaults by
:func:`parameter_values`). Each executed notebook is written to ``<out>/logs/<name>.ipynb``
and exported with nbconvert to ``<out>/<name>.html`` (figures embedded, code cells hidden, a
link to the executed notebook); :mod:`.index` writes ``<out>/index.html`` and
``index.json``; ``<out>/logs/<name>.kernel.log`` holds the kernel's own stderr. Absolute
paths are scrubbed from every text file of the run (:func:`.staging.scrub`). A failing notebook is reported with
its cell and error and the others still run. The run is written into a staging directory
and published at the end (:mod:`.staging`): an interrupted run changes nothing, and a run
with a failed notebook replaces no earlier report. :func:`prepare` checks the selection,
the overrides and the notebooks before any work.

Notebooks publish their claim table by calling :func:`show_claims`, which displays an HTML
table and, under the MIME type :data:`CLAIMS_MIME`, the rows as JSON; the builder collects
them from the executed notebook. Progress goes to stderr: a bar on a terminal, and one line
per finished notebook. One notebook's reading, parameters, execution, claim table and HTML
export are :mod:`.notebook`'s (re-exported here: the notebooks call ``reproduce.show_claims``).
"""

import ast
import pathlib
import sys
import time
from dataclasses import dataclass, field

from ..errors import DataError, ParameterError
from ..explore.progress import progress
from ..model.presets import PRESET_DIR, load_params
from . import staging
from .index import claims_html, role_summary, summary_line, write_index  # noqa: F401  (re-exported)
from .notebook import (  # noqa: F401  (re-exported: the notebooks call reproduce.show_claims)
    CELL_TIMEOUT,
    CLAIMS_MIME,
    KERNELSPEC,
    PARAMETERS_TAG,
    check_parameters,
    claims_from,
    error_text,
    execute,
    export_html,
    parameter_values,
    read_notebook,
    show_claims,
)

#: the reports, in the paper's order; the key is the --only name
NOTEBOOKS = {
    "fig2": "fig2_velocity_step",
    "fig3": "fig3_slide_hold_slide",
    "fig4": "fig4_stick_slip_stress",
    "fig5": "fig5_model_vs_experiment",
    "fig6": "fig6_compactivity_thickness",
    "fig7": "fig7_plastic_rate",
    "fig8": "fig8_recurrence_vs_pressure",
    "p655": "p655_velocity_steps",
}
#: the paper's figures among the reports (the one list: tests and docs read it from here)
FIGURES = tuple(k for k in NOTEBOOKS if k.startswith("fig"))
#: exit status of ``stzlab reproduce``: all ran and every verdict passed / a notebook failed /
#: all ran but at least one figure's verdict is "fail"
EXIT_OK, EXIT_ERROR, EXIT_CLAIM_FAILED = 0, 1, 3


def notebooks_dir():
    """The repository's ``notebooks/`` (next to the package), else ``./notebooks``."""
    here = pathlib.Path(__file__).resolve().parents[2] / "notebooks"
    return here if here.is_dir() else pathlib.Path.cwd() / "notebooks"


def select(only=None):
    """{key: notebook name} for ``only`` (list of keys such as fig4 or notebook names)."""
    if not only:
        return dict(NOTEBOOKS)
    out = {}
    for key in only:
        key = key.strip()
        match = [k for k, v in NOTEBOOKS.items() if key in (k, v)]
        if not match:
            raise ParameterError(f"unknown report {key!r} in --only; use {', '.join(NOTEBOOKS)}")
        out[match[0]] = NOTEBOOKS[match[0]]
    return {k: v for k, v in NOTEBOOKS.items() if k in out}


#: notebook parameters that name a parameter preset or a JSON file of parameters
PRESET_PARAMETERS = ("preset", "reference")


def prepare(only=None, overrides=None, nb_dir=None):
    """Check a run before any work is done: (chosen {key: name}, overrides). Raises
    ParameterError for an empty or unknown ``only``, an override no selected notebook
    defines or a preset that does not exist, DataError for a missing notebook. A preset
    given as a file is made absolute (the notebooks run in their own directory)."""
    if only is not None and not [k for k in only if k.strip()]:
        raise ParameterError(f"--only names no report; use one or more of {', '.join(NOTEBOOKS)}")
    chosen = select(only)
    overrides = dict(overrides or {})
    for key in PRESET_PARAMETERS:
        value = overrides.get(key)
        if value is not None:
            try:
                load_params(str(value))
            except ParameterError as exc:  # no preset or file of that name, or a bad file
                raise ParameterError(f"--set {key}={value}: {exc}") from None
            if not (PRESET_DIR / f"{value}.json").is_file():
                overrides[key] = str(pathlib.Path(str(value)).resolve())
    nb_dir = pathlib.Path(nb_dir) if nb_dir else notebooks_dir()
    for name in chosen.values():
        path = nb_dir / f"{name}.py"
        if not path.is_file():
            raise DataError(f"--notebooks {nb_dir}: no notebook {name}.py")
        try:
            check_parameters(read_notebook(path), {"quick": True, "figures_dir": "", **overrides})
        except ParameterError as exc:
            raise ParameterError(f"--set: {path.name}: {exc}") from None
    return chosen, overrides


def parse_overrides(items):
    """NAME=VALUE strings -> {name: value}; VALUE is a Python literal (number, list, None,
    quoted string) or else taken as a plain string (a file path, a preset name)."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip().isidentifier():
            raise ParameterError(f"--set {item!r}: expected NAME=VALUE, e.g. preset=table1 or pressures=[4,8]")
        try:
            out[name.strip()] = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError):
            out[name.strip()] = value.strip()
    return out


# --- building -------------------------------------------------------------------------------
@dataclass
class Outcome:
    """Result of one notebook: key, name, status ('ok' / 'error'), verdict, claims payload,
    parameters, wall time [s], report path, failing cell index and error text."""

    key: str
    name: str
    status: str = "ok"
    verdict: str = "not tested"
    claims: list = field(default_factory=list)
    values: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    wall_time: float = 0.0
    report: str = ""
    cell: int = None
    error: str = ""


def run_notebook(key, name, nb_dir, out, values):
    """Execute one notebook source ``<nb_dir>/<name>.py`` with ``values`` and export its
    report into ``out``: an :class:`Outcome` (errors are recorded in it, not raised)."""
    import nbformat

    path = nb_dir / f"{name}.py"
    oc = Outcome(key, name)
    t0 = time.perf_counter()
    try:
        if not path.is_file():
            raise FileNotFoundError(f"{path} not found")
        nb, exc = execute(
            path, values, out / "logs" / f"{name}.ipynb", cwd=out, kernel_log=out / "logs" / f"{name}.kernel.log"
        )
        oc.parameters = parameter_values(nb)
        if exc is not None:
            oc.status, oc.cell, oc.error = "error", exc.cell_index, error_text(exc)
        payloads = claims_from(nb)
        oc.claims = [c for p in payloads for c in p["claims"]]
        oc.values = {k: v for p in payloads for k, v in p.get("values", {}).items()}
        verdicts = [p["verdict"] for p in payloads]
        oc.verdict = "fail" if "fail" in verdicts else "pass" if "pass" in verdicts else "not tested"
        if oc.status == "error":
            oc.verdict = "error"
        oc.report = f"{name}.html"
        export_html(nb, out / oc.report, source=f"logs/{name}.ipynb")
    except (ParameterError, OSError, nbformat.ValidationError, RuntimeError) as exc:
        oc.status, oc.verdict, oc.error = "error", "error", f"{type(exc).__name__}: {exc}"
    oc.wall_time = time.perf_counter() - t0
    return oc


def build(out_dir, quick=False, only=None, overrides=None, nb_dir=None, stream=None):
    """Execute the selected notebooks and write their HTML reports and the index.

    out_dir: output directory (created). quick: pass ``quick = True`` to every notebook.
    only: keys or names (see NOTEBOOKS). overrides: {parameter: value} for every selected
    notebook (a notebook without such a parameter fails with that message). stream: where
    progress goes (default stderr): a bar when it is a terminal, and one line per finished
    notebook. Everything is staged and published at the end (:func:`.staging.publish`).
    Returns the list of :class:`Outcome`.
    """
    stream = stream or sys.stderr
    out = pathlib.Path(out_dir)
    nb_dir = pathlib.Path(nb_dir) if nb_dir else notebooks_dir()
    chosen = select(only)
    stage = staging.open_stage(out)
    try:
        figs = stage / "figures"
        figs.mkdir()
        (stage / "logs").mkdir()
        values = {"quick": bool(quick), "figures_dir": "figures", **(overrides or {})}  # relative: cwd = stage
        outcomes, total = _run_all(chosen, nb_dir, stage, values, stream)
        write_index(stage, outcomes, quick, overrides or {}, total)
        staging.scrub(stage, {stage: ".", nb_dir.resolve().parent: "<repository>"})
        where = staging.publish(stage, out, complete=all(o.status == "ok" for o in outcomes))
    finally:
        staging.discard(stage)
    kept = "" if where == out else f" (a notebook failed: earlier reports in {out} left as they were)"
    print(f"{total:.1f} s{kept}", file=stream, flush=True)
    print(summary_line(outcomes, where), file=stream, flush=True)
    return outcomes


def _run_all(chosen, nb_dir, stage, values, stream):
    """Run the notebooks ``chosen`` into ``stage``: (outcomes, wall time [s])."""
    outcomes = []
    start = time.perf_counter()
    with progress(len(chosen), "reproduce", unit="notebook", stream=stream) as bar:
        for n, (key, name) in enumerate(chosen.items(), 1):
            bar.set_postfix_str(name)
            oc = run_notebook(key, name, nb_dir, stage, values)
            where = f" in cell {oc.cell}" if oc.cell is not None else ""
            tail = f"verdict {oc.verdict}" if oc.status == "ok" else f"ERROR{where}: {oc.error}"
            bar.write(f"[{n}/{len(chosen)}] {name}: {oc.status} ({oc.wall_time:.1f} s), {tail}", file=stream)
            bar.update()
            outcomes.append(oc)
    return outcomes, time.perf_counter() - start


def exit_status(outcomes, strict=False):
    """EXIT_ERROR if a notebook failed, else EXIT_OK: a figure whose verdict is fail is a
    finding shown in the index, not an error. With ``strict``, a failed verdict gives
    EXIT_CLAIM_FAILED."""
    if any(o.status != "ok" for o in outcomes):
        return EXIT_ERROR
    if strict and any(o.verdict == "fail" for o in outcomes):
        return EXIT_CLAIM_FAILED
    return EXIT_OK
