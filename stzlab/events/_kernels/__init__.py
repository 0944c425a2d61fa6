"""Compiled passes of the slip-event detector (numba), used by :mod:`..scan` and :mod:`..signal`.

Each kernel does the arithmetic of the numpy expression it replaces in the same order
(same operands, same sequential sums, the same clipped ``searchsorted`` indices found with
pointers that only move forward), so seeds, candidate indices and threshold decisions are
those of the array code; see tests/events/test_kernels.py. Units are those of the inputs
(s, MPa).

Modules: :mod:`.common` (compile options, searches, an interval's integral), :mod:`.integral`
(the running integral), :mod:`.grid` and :mod:`.seeds` (the per-scale seeds), :mod:`.walks`
(block rates, peak/trough walks, glitch rises, quiet lines, outliers), :mod:`.rows` (a
chunk's row checks). Caching: numba's
``cache=True`` tracks only each function's own file, and these functions call across the
package's files, so :func:`stzlab.jitcache.ensure_fresh` runs here, at import, over every
file of the package. ``error_model = "numpy"``: a division by zero gives inf/NaN as in
numpy instead of raising.
"""

import pathlib

from ... import jitcache
from . import common, grid, integral, rows, seeds, walks
from .common import readonly
from .grid import GRID_BLOCK, seed_inputs
from .integral import (
    CHECKPOINT,
    integral_arrays,
    integral_checkpoints,
    integral_points,
    running_integral,
    running_integral_into,
    trapezoid_weights,
)
from .rows import window_rows
from .seeds import scale_seeds
from .walks import block_rate, bracket, extend_all, glitch_rises, outside, quiet_line

__all__ = [
    "CHECKPOINT",
    "GRID_BLOCK",
    "block_rate",
    "bracket",
    "extend_all",
    "glitch_rises",
    "integral_arrays",
    "integral_checkpoints",
    "integral_points",
    "outside",
    "quiet_line",
    "readonly",
    "running_integral",
    "running_integral_into",
    "scale_seeds",
    "seed_inputs",
    "trapezoid_weights",
    "window_rows",
]


def source_files():
    """Source files whose code is compiled into the cached functions of this package."""
    return sorted(pathlib.Path(__file__).resolve().parent.glob("*.py"))


_DISPATCHERS = jitcache.cached_dispatchers(common, grid, integral, rows, seeds, walks)
jitcache.ensure_fresh(_DISPATCHERS, source_files())
jitcache.light_cache_loads(_DISPATCHERS)  # loading the cached kernels needs no full numba set-up
jitcache.skip_blas_probe()  # these kernels need no BLAS: spare numba's start-up scipy.linalg
