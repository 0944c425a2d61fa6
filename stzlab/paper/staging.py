"""Where a ``reproduce`` run writes: a private staging directory, published only at the end.

Every file of a run (reports, index, executed notebooks, kernel logs, figures) is written
into a staging directory: inside the output directory when it exists, else beside it.
Nothing in the output directory changes while the notebooks run, so an interrupted run
(Ctrl-C, SIGTERM: :mod:`stzlab.data.writers` removes the staging directory) leaves every
earlier report as it was. At the end :func:`publish` moves the run into place:

* a run whose notebooks all ran (verdicts pass or fail alike) replaces the earlier files
  of the same names, each by an atomic rename, all of them with signals held;
* a run in which a notebook failed replaces no existing file: if any file it would write
  exists already, the whole run goes to ``<out>/failed-<UTC time>/`` instead (its own
  index links its own reports), so that a broken run never hides a good report.
"""

import datetime
import os
import pathlib

from ..data import writers


def open_stage(out):
    """A new staging directory for a run writing to ``out`` (a path); ``out`` need not
    exist. Removed on SIGINT / SIGTERM; :func:`publish` or :func:`discard` ends it."""
    out = pathlib.Path(out)
    parent = out if out.is_dir() else out.parent
    parent.mkdir(parents=True, exist_ok=True)
    return pathlib.Path(writers.scratch_directory(".stzlab-reproduce-", dir=parent))


def discard(stage):
    """Remove a staging directory that was not published (nothing if it was)."""
    writers.release_directory(str(stage))


def _files(stage):
    return sorted(p.relative_to(stage) for p in stage.rglob("*") if p.is_file())


def publish(stage, out, complete):
    """Move the run in ``stage`` into ``out`` (see module doc); ``complete``: every notebook
    ran. Returns the directory that now holds the run's index."""
    out = pathlib.Path(out)
    try:
        with writers.signals_held():
            return _move(stage, out, complete)
    finally:
        discard(stage)  # after the held block: it puts the signal handlers back


def _move(stage, out, complete):
    if not out.exists():  # a new directory: the run appears whole, in one rename
        _as_made(stage)
        os.rename(stage, out)
        return out
    files = _files(stage)
    if not complete and any((out / f).exists() for f in files):
        failed = _failed_dir(out)
        _as_made(stage)
        os.rename(stage, failed)
        return failed
    for f in files:
        (out / f).parent.mkdir(parents=True, exist_ok=True)
        os.replace(stage / f, writers.target_of(out / f))
    return out


def _as_made(stage):
    """Give the private (0700) staging directory the mode of a directory made by mkdir."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)


def _failed_dir(out):
    """``<out>/failed-<UTC time>``, a name not in use."""
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
    path, n = out / f"failed-{stamp}", 1
    while path.exists():
        n += 1
        path = out / f"failed-{stamp}-{n}"
    return path


#: files of a run whose text :func:`scrub` rewrites
TEXT_SUFFIXES = (".html", ".json", ".ipynb", ".log", ".md", ".txt")


def roots(extra=None):
    """{absolute path: placeholder} that :func:`scrub` replaces: ``extra`` first, then the
    Python installation (``<python>``), the temporary directory (``<tmp>``) and the home
    directory (``~``)."""
    import site
    import sys
    import tempfile

    out = {str(pathlib.Path(k).resolve()): v for k, v in (extra or {}).items()}
    for k in [*site.getsitepackages(), site.getusersitepackages(), sys.prefix, sys.base_prefix]:
        out.setdefault(str(pathlib.Path(k).resolve()), "<python>")
    out.setdefault(str(pathlib.Path(tempfile.gettempdir()).resolve()), "<tmp>")
    out.setdefault(str(pathlib.Path.home().resolve()), "~")
    return {k: v for k, v in out.items() if k not in ("/", "")}


def scrub(stage, extra=None):
    """Replace every absolute path of :func:`roots` (``extra`` {path: placeholder} first, e.g.
    the staging directory by ".") in the run's text files: no report names the machine's
    directories, and the reports can be moved."""
    pairs = sorted(roots(extra).items(), key=lambda kv: -len(kv[0]))
    for path in pathlib.Path(stage).rglob("*"):
        if not path.is_file() or path.suffix not in TEXT_SUFFIXES:
            continue
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
        new = text
        for root, placeholder in pairs:
            new = new.replace(root + "/", placeholder + "/").replace(root, placeholder)
        if new != text:
            path.write_text(new, encoding="utf-8", errors="surrogateescape")
