"""A light table of named numpy columns: what ``stzlab events`` works with instead of a
pandas DataFrame, so the command's path never imports pandas (0.3 CPU-s of serial start-up,
a fifth of the command's time on a 36 M-row log; tests/cli/test_events.py holds this).

The catalogue of a record (``detect.catalogue_store``) and the sampled blocks the reader's
plausibility checks look at are both :class:`Columns`; the Python API turns the catalogue
into the DataFrame it documents (:meth:`Columns.to_frame`), and so does the CLI when it
writes a table or draws one. Its ``attrs`` hold the typed metadata exactly as a DataFrame's
do (``recordmeta.attach``), so ``catalogue_meta`` / ``with_catalogue_meta`` serve both.
"""

import dataclasses
from dataclasses import dataclass, field

import numpy as np


@dataclass(eq=False)
class Columns:
    """Columns {name: 1-D numpy array, all of one length} in their order, and ``attrs``
    (the typed metadata's JSON layout, written by ``recordmeta.attach`` only).

    The part of the DataFrame interface the events command uses: ``len``, ``name in``,
    ``columns`` (the names), ``table[name]`` (the array, no copy) and ``table[[names]]``
    (the same arrays under those names).
    """

    data: dict
    attrs: dict = field(default_factory=dict)

    @property
    def columns(self):
        """The column names, in order (as ``DataFrame.columns``)."""
        return list(self.data)

    def __len__(self):
        return len(next(iter(self.data.values()))) if self.data else 0

    def __contains__(self, name):
        return name in self.data

    def __getitem__(self, key):
        if isinstance(key, list):
            return dataclasses.replace(self, data={name: self.data[name] for name in key})
        return self.data[key]

    def rows(self):
        """The rows as dicts of Python scalars (as ``DataFrame.to_dict(orient="records")``)."""
        names = list(self.data)
        values = [col.tolist() if isinstance(col, np.ndarray) else list(col) for col in self.data.values()]
        return [dict(zip(names, row)) for row in zip(*values)]

    def to_frame(self):
        """The DataFrame of these columns (pandas imported here), with the same metadata."""
        import pandas as pd

        from ..recordmeta import attach, attached

        frame = pd.DataFrame(dict(self.data))
        meta = attached(self)
        return frame if meta is None else attach(frame, meta)
