"""The Axes and figures every plot draws on: ``_axes(ax)`` (the given Axes or a new 6 x 4.5
in figure's) and ``subplots`` (a grid of equal panels). Kept apart so that ``plot.records``
and the paper's figures (``plot/__init__``) share them without importing each other."""


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 4.5))
    return ax


def subplots(nrows=1, ncols=1, width=6.4, height=3.6, **kw):
    """A figure with nrows x ncols panels of ``width`` x ``height`` inches each; returns (fig, axes)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False,
                             constrained_layout=True, **kw)
    return fig, axes
