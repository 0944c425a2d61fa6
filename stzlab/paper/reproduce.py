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
per finished notebook.
"""

import ast
import json
import pathlib
import sys
import time
from dataclasses import dataclass, field

from ..data.writers import write_text
from ..errors import DataError, ParameterError
from ..explore.progress import progress
from ..model.presets import PRESET_DIR, load_params
from . import staging
from .index import claims_html, role_summary, summary_line, write_index  # noqa: F401  (re-exported)

CLAIMS_MIME = "application/vnd.stzlab.claims+json"
KERNELSPEC = {"name": "python3", "display_name": "Python 3", "language": "python"}
PARAMETERS_TAG = "parameters"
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
CELL_TIMEOUT = 1800  # s per cell; a full-length fit can take minutes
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


def read_notebook(path):
    """The notebook source at ``path`` (jupytext percent ``.py``; any format jupytext reads)
    as a NotebookNode, with the python3 kernelspec when the source names none."""
    import jupytext

    nb = jupytext.read(str(path))
    nb.metadata.setdefault("kernelspec", dict(KERNELSPEC))
    return nb


def check_parameters(nb, values):
    """Raise ParameterError when ``nb`` has no cell tagged ``parameters``, when papermill
    cannot read a name that cell assigns (it skips a line with a second ``=``, e.g. in the
    comment), or when ``values`` names a variable that cell does not define (papermill only
    logs a warning, so a typo in ``--set`` would be ignored)."""
    from papermill import inspect_notebook

    cells = [c for c in nb.cells if PARAMETERS_TAG in c.get("metadata", {}).get("tags", [])]
    if not cells:
        raise ParameterError("notebook has no cell tagged 'parameters'")
    defined = set(inspect_notebook(nb))
    assigned = {
        t.id
        for node in ast.parse(cells[0].source).body
        if isinstance(node, ast.Assign)
        for t in node.targets
        if isinstance(t, ast.Name)
    }
    if assigned - defined:
        raise ParameterError(
            f"papermill cannot read parameter(s) {', '.join(sorted(assigned - defined))} "
            "of the parameters cell (one '=' per line, none in the comment)"
        )
    unknown = sorted(set(values) - defined)
    if unknown:
        raise ParameterError(
            f"unknown notebook parameter(s) {', '.join(unknown)}; this notebook has {', '.join(sorted(defined))}"
        )


def parameter_values(nb):
    """The effective parameters of an executed notebook: the defaults papermill reads from
    the ``parameters`` cell (:func:`papermill.inspect_notebook`), then the values it injected
    (recorded in ``nb.metadata.papermill.parameters``). A default that is not a Python
    literal is kept as its source text."""
    from papermill import inspect_notebook

    vals = {}
    for name, p in inspect_notebook(nb).items():
        try:
            vals[name] = ast.literal_eval(p["default"])
        except (ValueError, SyntaxError):
            vals[name] = p["default"]
    vals.update(nb.metadata.get("papermill", {}).get("parameters", {}))
    return vals


# --- in the notebook ------------------------------------------------------------------------
def show_claims(claims, figure_title="", values=None):
    """Display the claim table (HTML) with the rows as JSON under CLAIMS_MIME (read back by
    :func:`claims_from`), and return it as a DataFrame. ``values``: {name: number} measured
    in the run, published with the claims (tests and index.json read them)."""
    from IPython.display import display

    from .. import paper as scenes

    df = scenes.claims_frame(claims)
    data = {
        "figure": figure_title,
        "verdict": scenes.figure_verdict(claims),
        "claims": json.loads(df.to_json(orient="records", force_ascii=False)),
        "values": {k: _number(v) for k, v in (values or {}).items()},
    }
    display({"text/html": claims_html(data), "text/plain": df.to_string(index=False), CLAIMS_MIME: data}, raw=True)
    return df


def _number(v):
    """A JSON-safe float (None for missing or non-finite)."""
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if v == v and abs(v) != float("inf") else None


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


def claims_from(nb):
    """Claim payloads displayed by :func:`show_claims` in an executed notebook."""
    out = []
    for c in nb.cells:
        for o in c.get("outputs", []):
            if CLAIMS_MIME in o.get("data", {}):
                out.append(o["data"][CLAIMS_MIME])
    return out


def error_text(exc):
    """'Ename: value (cell starts: first line)' of a papermill execution error."""
    first = next((ln for ln in (exc.source or "").splitlines() if ln.strip()), "")
    return f"{exc.ename}: {exc.evalue} (cell starts: {first[:80]})"


def _kernel_manager(stderr, connection_file=None):
    """A kernel-manager class whose kernel process writes its stderr (start-up warnings) to
    the open file ``stderr`` (jupyter_client's hook for launching kernels differently) and,
    when given, its connection file (ports and HMAC key) at ``connection_file`` instead of a
    temporary file of jupyter_client's own in TMPDIR that an interrupted run cannot remove."""
    from jupyter_client.manager import AsyncKernelManager

    class LoggedKernelManager(AsyncKernelManager):
        def __init__(self, **kw):
            super().__init__(**kw)
            if connection_file and not self.connection_file:
                self.connection_file = str(connection_file)

        async def _async_launch_kernel(self, kernel_cmd, **kw):
            kw["stderr"] = stderr
            return await super()._async_launch_kernel(kernel_cmd, **kw)

    return LoggedKernelManager


def execute(path, values, output, cwd=None, timeout=CELL_TIMEOUT, kernel_log=None):
    """Execute the notebook source at ``path`` with papermill, ``values`` injected after its
    ``parameters`` cell; the executed notebook is written to ``output`` (.ipynb).

    Returns (executed nb, papermill's PapermillExecutionError or None). On an error the
    executed notebook carries papermill's error markers and the cells after the failing
    one are not run. The kernel's own stderr goes to the file ``kernel_log`` if given, and
    its connection file lies beside it (``<kernel_log>.connection.json``).
    """
    import nbformat
    import papermill

    nb = read_notebook(path)
    check_parameters(nb, values)
    log = open(kernel_log, "w", encoding="utf-8") if kernel_log else None  # noqa: SIM115
    connection = f"{kernel_log}.connection.json" if kernel_log else None
    extra = {"kernel_manager_class": _kernel_manager(log, connection)} if log else {}
    try:
        done = papermill.execute_notebook(
            nb,
            str(output),
            parameters=values,
            kernel_name=KERNELSPEC["name"],
            progress_bar=False,
            request_save_on_cell_execute=False,
            execution_timeout=timeout,
            cwd=str(cwd or pathlib.Path(path).parent),
            **extra,
        )
    except papermill.PapermillExecutionError as exc:
        return nbformat.read(str(output), as_version=4), exc
    finally:
        if log:
            log.close()
    return done, None


def export_html(nb, path, source=None):
    """Self-contained HTML (images embedded) of an executed notebook, written atomically. With
    ``source`` (the executed notebook's path relative to the report) it is a scientist's
    report: code cells hidden, a first line linking ``source``, which holds the code; without,
    the code is shown."""
    import nbformat
    from nbconvert import HTMLExporter

    if source:
        nb = nbformat.from_dict(nb)
        nb.cells.insert(
            0,
            nbformat.v4.new_markdown_cell(
                f"*Code cells are hidden in this report; the notebook with its code and outputs: [{source}]({source}).*"
            ),
        )
    hide = bool(source)
    body, _ = HTMLExporter(
        embed_images=True, exclude_input=hide, exclude_input_prompt=hide, exclude_output_prompt=hide
    ).from_notebook_node(nb)
    write_text(body, path)
    return path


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
