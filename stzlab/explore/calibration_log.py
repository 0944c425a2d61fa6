"""The JSON-lines log of a calibration: what it belongs to, and every evaluated set.

Line 1 is a header: the targets file's SHA-256, the stage plan (varied names and ranges),
the base parameters, the solver settings, the seed and the screening switch. A rerun with
the same log resumes only when all of these agree; otherwise it refuses with one line
naming what differs (a log written for other targets would report scores it never
computed). Later lines are ``eval`` records (one parameter set), ``rate`` records
(evaluations per second of a batch) and ``stop`` records. The header's ``id`` (a digest of
the fields a resume checks) is written into every record as ``log``, and a resume checks
every line, so records pasted from another search's log are refused too (naming the line).
Logs of version 2 (before ids) still resume, with the header check only.
"""

import dataclasses
import gzip
import hashlib
import json
import math
import os
import pathlib

from ..errors import ParameterError
from .records import Header, Rate, from_json

VERSION = 3
#: logs of the version before record ids: they resume (their records carry no id to check)
LEGACY = 2
#: header fields that must agree for a resume, with how a mismatch is named
CHECKED = {
    "targets_sha256": "targets file",
    "plan": "varied names or ranges (stages)",
    "params": "base parameters",
    "solver": "solver settings",
    "seed": "seed",
    "screen": "screening",
    "starts": "--start sets",
}


def header(claims, plan, box, params, overrides, solver, seed, screen, starts=()):
    """The header line: what the log belongs to (targets digest, plan, parameters, solver,
    seed, screening, start sets) and its ``id``."""
    digest = hashlib.sha256(pathlib.Path(claims.path).read_bytes()).hexdigest() if claims.path else ""
    head = Header(
        version=VERSION,
        targets=str(claims.path),
        targets_sha256=digest,
        plan=[{"stage": s, "level": lv, "box": {n: list(box[n]) for n in names}} for s, lv, names in plan],
        params=params.to_dict(),
        overrides={k: str(v) for k, v in overrides.items()},
        solver=dict(solver),
        seed=seed,
        screen=bool(screen),
        starts=list(starts),
    )
    return dataclasses.replace(head, id=log_id(head))


def log_id(head):
    """Digest of the header fields a resume checks (CHECKED): the id every record carries."""
    text = json.dumps({k: _normal(getattr(head, k)) for k in CHECKED}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _normal(value):
    return json.loads(json.dumps(value, default=float))


def open_log(path, head):
    """Create the log with ``head``, or check that an existing one belongs to the same search."""
    path = pathlib.Path(path)
    if path.is_dir():
        raise ParameterError(f"--log {path}: is a directory")
    if not path.exists() or path.stat().st_size == 0:
        if not path.parent.is_dir():
            raise ParameterError(f"--log {path}: directory {path.parent} does not exist")
        append(path, head)
        return path
    with open(path, "rb") as fh:
        first = fh.readline()
    old = _parse(first)
    if not isinstance(old, Header):
        raise ParameterError(f"--log {path}: not a calibration log (no header line); give a new --log file")
    if old.version not in (VERSION, LEGACY):
        raise ParameterError(
            f"--log {path}: written by calibration log version {old.version}, "
            f"this is version {VERSION}; give a new --log file"
        )
    for key, what in CHECKED.items():
        if _normal(getattr(old, key)) != _normal(getattr(head, key)):
            raise ParameterError(
                f"--log {path}: written for other {what} than this run; resume only with the same "
                "targets, --vary/--range, --params/--param, solver and --seed, or give a new --log"
            )
    _check_records(path, old.id)  # a legacy header has none, nor have its records
    _drop_partial_line(path)
    return path


def _check_records(path, head_id):
    """ParameterError naming the first complete line after the header that is not a record
    of this log (unreadable, a second header, or another search's ``log`` id)."""
    with open(path, "rb") as fh:
        lines = fh.read().split(b"\n")[1:-1]  # the last piece is empty or an unfinished line
    for n, line in enumerate(lines, start=2):
        rec = _parse(line)
        if rec is None or isinstance(rec, Header) or rec.log != head_id:
            why = (
                "is not a record of a calibration log"
                if rec is None
                else "is a second header"
                if isinstance(rec, Header)
                else "is a record of another search (its log id differs from the header's)"
            )
            raise ParameterError(
                f"--log {path}: line {n} {why}; a log resumes only with the records its own "
                "search wrote: give a new --log"
            )


def _drop_partial_line(path):
    """Cut a last line left unfinished by a killed run, so that appends start on a new line."""
    with open(path, "rb+") as fh:
        data = fh.read()
        if data and not data.endswith(b"\n"):
            fh.truncate(data.rfind(b"\n") + 1)


def _parse(line):
    """The typed record of one log line (records.from_json), None when it is not one."""
    try:
        return from_json(json.loads(line))
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None


def read_lines(path):
    """Every JSON object of a JSON-lines file (a ``.gz`` file is read compressed); lines that
    are not JSON (a truncated last line) are skipped. The boundary for logs of other tools."""
    path = pathlib.Path(path)
    if not path.exists():
        return []
    text = gzip.decompress(path.read_bytes()).decode() if path.suffix == ".gz" else path.read_text()
    out = []
    for line in text.splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def read_log(path):
    """Typed records (records.Evaluation, Rate, Stop) of a calibration log after its header (a
    ``.gz`` log is read compressed); a truncated last line is ignored."""
    recs = [from_json(doc) for doc in read_lines(path)]
    return [r for r in recs if r is not None and not isinstance(r, Header)]


def read_header(path):
    with open(path) as fh:
        return _parse(fh.readline())


def append(path, rec):
    """Append one record (a line) to the log, flushed to disk; a record other than the
    header is stamped with the header's id (``log``)."""
    if not isinstance(rec, Header):
        rec = dataclasses.replace(rec, log=read_header(path).id)
    with open(path, "a") as fh:
        fh.write(json.dumps(rec.to_json(), default=float, allow_nan=True) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def x_key(x):
    """A hashable key of a parameter set (12 significant digits), for resuming."""
    return tuple(sorted((k, float(f"{v:.12g}")) for k, v in x.items()))


def rates(records):
    """Evaluations per second over the ``rate`` records (total evaluations / total wall)."""
    rs = [r for r in records if isinstance(r, Rate)]
    n, wall = sum(r.n for r in rs), sum(r.wall for r in rs)
    return {"evaluations": n, "wall": wall, "per_s": n / wall if wall > 0 else math.nan}
