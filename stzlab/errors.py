"""One exception family for stzlab.

Every error raised for bad input is a :class:`StzlabError`; its message says what was
wrong, where (file, row, column, parameter) and what would be right. The CLI prints the
message on one line and exits with status 2.
"""


class StzlabError(Exception):
    """Base class of every error stzlab raises on purpose."""


class ParameterError(StzlabError, ValueError):
    """A model, apparatus or solver parameter is unknown, malformed or unphysical."""


class LoadingError(StzlabError, ValueError):
    """A loading history (segments, loading file) is malformed or unphysical."""


class SolverError(StzlabError, RuntimeError):
    """The integration failed; the message carries the solver's status and reason."""


class DataError(StzlabError, ValueError):
    """A data file or table cannot be read or has the wrong content."""


class FitError(StzlabError, RuntimeError):
    """A fit could not be set up or did not converge."""
