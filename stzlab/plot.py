"""All plotting (matplotlib). Functions take ``ax=None`` and return the Axes; never show()."""

import numpy as np

REGIME_STYLE = {
    "steady": ("tab:blue", "o", "steady sliding"),
    "periodic": ("tab:red", "s", "periodic stick-slip"),
    "irregular": ("tab:orange", "D", "irregular stick-slip"),
    "few-events": ("tab:purple", "^", "1-2 events (run too short)"),
    "failed": ("black", "x", "solver failed"),
}

AXIS_LABELS = {"normal_stress": "normal stress [MPa]", "velocity": "load-point velocity [µm/s]"}


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 4.5))
    return ax


def regime_map(table, x, y, ax=None, title=None, log_x=False, log_y=False):
    """Regime of each sweep point in the (x, y) plane, recurrence [s] annotated where periodic."""
    ax = _axes(ax)
    for regime, (color, marker, label) in REGIME_STYLE.items():
        sel = table[table.regime == regime]
        if len(sel):
            ax.scatter(sel[x], sel[y], c=color, marker=marker, s=70, label=label, edgecolors="k", linewidths=0.5)
    if "recurrence" in table:
        for _, row in table[table.regime.isin(["periodic", "irregular"])].iterrows():
            if np.isfinite(row.recurrence):
                ax.annotate(f"{row.recurrence:.3g} s", (row[x], row[y]), textcoords="offset points", xytext=(5, 5), fontsize=7)
    ax.set_xlabel(AXIS_LABELS.get(x, x))
    ax.set_ylabel(AXIS_LABELS.get(y, y))
    if log_x:
        ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or "STZ stability map")
    return ax


def save(fig_or_ax, path, dpi=120):
    """Save a figure (or an Axes' figure) to ``path`` atomically (temp name, then rename)."""
    import os
    import pathlib
    import tempfile

    fig = getattr(fig_or_ax, "figure", fig_or_ax)
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
