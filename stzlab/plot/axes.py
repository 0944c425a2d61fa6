"""The Axes and figures every plot draws on: ``_axes(ax)`` (the given Axes or a new 6 x 4.5
in figure's), ``subplots`` (a grid of equal panels) and ``plain_title`` (titles as plain
text). Kept apart so that ``plot.records``
and the paper's figures (``plot/__init__``) share them without importing each other."""


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 4.5))
    return ax


def subplots(nrows=1, ncols=1, width=6.4, height=3.6, **kw):
    """A figure with nrows x ncols panels of ``width`` x ``height`` inches each; returns (fig, axes)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False, constrained_layout=True, **kw
    )
    return fig, axes


def plain_title(target, text, **kw):
    """Set ``text`` as the title of an Axes (``set_title``) or a Figure (``suptitle``), as
    plain text: a file name's ``$``, ``^``, ``_`` or ``\\`` is drawn as written, never parsed
    as mathtext (where a ``$`` pair in a record's name stopped the drawing). Every title in
    stzlab.plot goes through here. Returns the Text."""
    setter = target.suptitle if hasattr(target, "suptitle") else target.set_title
    return setter("" if text is None else str(text), parse_math=False, **kw)
