"""The output policy: how stzlab writes any file (docs/io.md, "Outputs").

* ``check_output(path, suffixes)``: before any work, refuse (``DataError``) an output whose
  name has a suffix the writer cannot produce, that is a directory or not a regular file,
  whose directory is missing, or whose directory this process may not write (``os.access``:
  mode bits, read-only mounts, immutable directories). ``same_file`` compares paths after
  resolving links and by device and inode, so a symlink or hard link to an input counts as
  that input.
* ``atomic_output(path)``: data go to a temporary file in the target's directory, renamed
  over the target only when complete; the temporary file is removed on any exit, including
  SIGTERM and SIGINT (handlers that remove it, then re-raise the signal). A replaced file
  keeps its permission bits; a new file gets 0666 minus the umask.
* Symbolic links are written through: an output path that is a link replaces the file the
  link points to, and the link stays.
* ``staged()``: inside the block every rename waits until the block ends, so a command with
  several outputs replaces all of them or, when it fails, none.

The table writers (``stzlab.data.writers``) and every other writer go through
``atomic_output``.
"""

import contextlib
import errno
import os
import pathlib
import shutil
import signal
import stat
import tempfile
import threading

from ..errors import DataError
from ..jitcache import signals_deferred

FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
#: suffixes the table writer produces
TABLE_SUFFIXES = tuple(FORMATS)
#: Parquet row groups of 64 Ki rows, so that a reader fetches a few rows cheaply
ROW_GROUP_ROWS = 1 << 16

_LIVE = {}  # temporary file -> pid of the process that owns it
_STAGED = []  # stack of pending-rename lists, one per open staged() block
_SIGNALS = (signal.SIGTERM, signal.SIGINT)
_PREVIOUS = {}  # signal -> handler in place before ours


def target_of(path):
    """The file a write to ``path`` replaces: ``path`` with every symbolic link resolved."""
    return pathlib.Path(os.path.realpath(os.fspath(path)))


def check_output(path, suffixes=None, label=None):
    """Raise DataError unless ``path`` can be written as an output; return its target.

    suffixes: allowed name endings (lower case, e.g. ('.csv', '.parquet')), None for any;
    label: how the message names the path (default the path itself, e.g. '--out x.csv').
    """
    path = pathlib.Path(path)
    label = label or str(path)
    target = target_of(path)
    if target.is_dir():
        raise DataError(f"{label}: is a directory, expected an output file name")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        shown = repr(path.suffix) if path.suffix else "no suffix"
        raise DataError(f"{label}: cannot write a file with {shown}; use {' or '.join(suffixes)}")
    if target.exists() and not target.is_file():
        raise DataError(f"{label}: is not a regular file; refusing to replace it")
    parent = target.parent
    if not parent.is_dir():
        raise DataError(f"{label}: output directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise DataError(f"{label}: output directory {parent} is not writable")
    if target.exists() and not os.access(target, os.W_OK):
        raise DataError(f"{label}: is read-only; refusing to replace it")
    return target


def as_path(path, what="path"):
    """``path`` (str, bytes or os.PathLike) as a pathlib.Path; DataError for anything else."""
    try:
        return pathlib.Path(os.fsdecode(path))
    except TypeError:
        raise DataError(
            f"{what} must be a file name (str, bytes or os.PathLike), got {type(path).__name__} {path!r:.60}"
        ) from None


def check_destination(path):
    """``check_output`` for a table (.csv, .parquet): fail fast, before long work."""
    return check_output(path, TABLE_SUFFIXES)


def same_file(a, b):
    """True when paths ``a`` and ``b`` name one file: same device and inode when both exist
    (hard links, symbolic links), else the same path after resolving links."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return target_of(a) == target_of(b)


def _mode_for(target):
    """Permission bits for the file that replaces ``target``: its own when it exists."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _discard(tmp):
    _LIVE.pop(tmp, None)
    if os.path.isdir(tmp):
        shutil.rmtree(tmp, ignore_errors=True)
        return
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


def scratch_directory(prefix, dir=None):
    """A private temporary directory (work files, or outputs staged under ``dir`` to be
    renamed into place) that SIGTERM and SIGINT remove like temporary outputs;
    :func:`release_directory` removes it when done."""
    tmp = tempfile.mkdtemp(prefix=prefix, dir=None if dir is None else os.path.abspath(dir))  # absolute: cwd may change
    _LIVE[tmp] = os.getpid()
    _guard_signals(True)
    return tmp


def release_directory(tmp):
    """Remove a :func:`scratch_directory` and its contents."""
    _discard(tmp)
    _guard_signals(False)


def remove_temporaries():
    """Remove every temporary file and scratch directory this process still holds (the
    signal handlers' cleanup; ``stzlab.cli`` calls it before it exits on a signal)."""
    for tmp, owner in list(_LIVE.items()):
        if owner == os.getpid():
            _discard(tmp)


def signals_held():
    """A block in which SIGINT and SIGTERM wait (renames of outputs that belong together:
    a signal sees all of them replaced or none); they are delivered when it ends."""
    return signals_deferred(_SIGNALS)


def _on_signal(signum, frame):
    """Remove this process's temporary files, then let the signal do what it did before. A
    previous handler that says it cleans up itself (``stzlab.cli``'s, which first stops the
    children, such as a notebook kernel still writing into a scratch directory, then removes
    the temporaries) is handed the signal at once."""
    previous = _PREVIOUS.get(signum, signal.SIG_DFL)
    if getattr(previous, "removes_temporaries", False):
        previous(signum, frame)
        return
    remove_temporaries()
    if callable(previous):
        previous(signum, frame)  # SIGINT's default raises KeyboardInterrupt
        return
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def _guard_signals(on):
    """Install the cleanup handlers while temporary files are live (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if on and not _PREVIOUS:
        for sig in _SIGNALS:
            _PREVIOUS[sig] = signal.signal(sig, _on_signal)
    elif not on and _PREVIOUS and not _LIVE:
        for sig, previous in _PREVIOUS.items():
            signal.signal(sig, previous if previous is not None else signal.SIG_DFL)
        _PREVIOUS.clear()


def disk_full(exc):
    """True when the OSError ``exc`` says the disk (or the quota) is full: ENOSPC or EDQUOT,
    arrow's wording of them, or numpy's short write ("N requested and M written")."""
    text = str(exc)
    return isinstance(exc, OSError) and (
        exc.errno in (errno.ENOSPC, errno.EDQUOT)
        or "No space left" in text
        or "quota exceeded" in text.lower()
        or ("requested and" in text and "written" in text)
    )


def _free(directory):
    try:
        free = shutil.disk_usage(directory).free
    except OSError:
        return "unknown"
    return f"{free / 1e6:.3g} MB" if free >= 1e5 else f"{free} bytes"


def disk_full_error(path, directory, doing, advice):
    """The one message of a write that ran out of room: the file, where, how much room is
    left, what was being done and what to do."""
    return DataError(f"{path}: disk full in {directory} ({_free(directory)} free) while {doing}; {advice}")


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary file name beside the target of ``path``; rename it over the target
    when the block succeeds (at the end of an enclosing ``staged()`` block, if any), delete
    it on any failure or signal."""
    target = check_output(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    _LIVE[tmp] = os.getpid()
    _guard_signals(True)
    try:
        yield tmp
        os.chmod(tmp, _mode_for(target))
        if _STAGED:
            _STAGED[-1].append((tmp, target))
        else:
            os.replace(tmp, target)
            _LIVE.pop(tmp, None)
    except BaseException as exc:
        _discard(tmp)
        if disk_full(exc):
            raise disk_full_error(
                path, target.parent, "writing it", "nothing was written (free some space or write elsewhere)"
            ) from None
        raise
    finally:
        _guard_signals(False)


@contextlib.contextmanager
def staged():
    """Hold every ``atomic_output`` rename made inside the block until it ends: all outputs
    appear together on success; on any exception none of them does."""
    pending = []
    _STAGED.append(pending)
    try:
        yield
    except BaseException:
        for tmp, _ in pending:
            _discard(tmp)
        raise
    finally:
        _STAGED.remove(pending)
    if _STAGED:  # nested: the outer block decides
        _STAGED[-1].extend(pending)
        return
    try:
        with signals_held():
            for tmp, target in pending:
                os.replace(tmp, target)
                _LIVE.pop(tmp, None)
    finally:
        for tmp, _ in pending:
            _discard(tmp)
        _guard_signals(False)
