"""One report notebook: its source read with jupytext, its ``parameters`` cell checked and read
back, its execution by papermill in a fresh kernel (the kernel's stderr and connection file
kept beside the log), the claim table it publishes (:func:`show_claims`, under
:data:`CLAIMS_MIME`; :func:`claims_from` reads it back) and its self-contained HTML export.
:mod:`.reproduce` runs the selected notebooks with these."""

import ast
import pathlib

from ..data.writers import write_text
from ..errors import ParameterError
from .index import claims_html

CLAIMS_MIME = "application/vnd.stzlab.claims+json"


KERNELSPEC = {"name": "python3", "display_name": "Python 3", "language": "python"}


PARAMETERS_TAG = "parameters"


CELL_TIMEOUT = 1800  # s per cell; a full-length fit can take minutes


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
    from .claims import as_shown

    df = scenes.claims_frame(claims)
    data = {
        "figure": figure_title,
        "verdict": scenes.figure_verdict(claims),
        "claims": [dict(c.__dict__) for c in map(as_shown, claims)],  # base_pool stays an int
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
