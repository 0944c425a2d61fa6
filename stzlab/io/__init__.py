"""Reading and writing tables (lab logs, simulations, catalogues).

``read(path, format=None)`` returns a tidy DataFrame with canonical column names and
metadata in ``DataFrame.attrs``; ``write(table, path)`` writes CSV or Parquet atomically.
"""

from .writers import write

__all__ = ["write"]
