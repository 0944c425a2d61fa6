"""Progress bars for long work: sweeps, calibration searches, ``stzlab reproduce``.

One helper around tqdm, so that every long command shows the same bar on stderr (steps
done / total, rate, elapsed and estimated remaining time) and prints nothing at all when
stderr is not a terminal (a log file, a pipe, CI), where a bar would fill the log with
carriage returns.
"""

import sys

from tqdm import tqdm


def progress(total, label, *, unit="run", initial=0, enabled=None, stream=None):
    """A tqdm bar of ``total`` steps named ``label``: ``bar.update(n)`` advances it,
    ``bar.write(line)`` prints a line above it (also when the bar is hidden), ``bar.close()``
    or a ``with`` block ends it.

    unit: what a step is ("run", "point", "notebook"). initial: steps already done (a
    resumed search). enabled: None = show only when ``stream`` is a terminal; False = never.
    stream: default sys.stderr.
    """
    return tqdm(
        total=total,
        desc=label,
        unit=unit,
        initial=initial,
        file=stream or sys.stderr,
        disable=None if enabled is None else not enabled,
        dynamic_ncols=True,
        mininterval=0.5,
    )
