"""xlook's r-file emulation: ``run(table, rfile, strict=False, fit=None)`` (docs/xlook.md).

``session`` (the r-file parser and the session that runs it on ``data.reduce`` steps) and
``commands`` (the table of xlook commands and how each maps to a step).
"""

from .session import Command, Session, XlookRun, parse, run

__all__ = ["Command", "Session", "XlookRun", "parse", "run"]
