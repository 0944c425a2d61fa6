"""xlook's r-file emulation: ``run(table, rfile, strict=False, fit=None)`` (docs/xlook.md).

``session`` (the r-file parser and the session that runs it on ``data.reduce`` steps) and
``commands`` (each xlook command's arguments and the step it maps to) and ``dispatch`` (the
table matching a command word to its handler, in xlook's order).
"""

from .session import Command, Session, XlookRun, parse, run

__all__ = ["Command", "Session", "XlookRun", "parse", "run"]
