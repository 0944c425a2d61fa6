"""Which handler of :mod:`.commands` runs an xlook command word: the table in xlook's own order
of matching (event.c), by prefix or exact name, so ``mathint`` and ``math_int`` are
``math_int``, ``rr`` is ``r_row`` and ``ras`` is ``slope``, as in xlook; display commands are
skipped and the commands stzlab does not run become a warning."""

from .commands import (
    Problem,
    do_ec,
    do_math,
    do_math_int,
    do_name,
    do_offset_int,
    do_order,
    do_qi,
    do_r_col,
    do_r_row,
    do_read,
    do_slope,
    do_smooth,
    do_strain,
    do_summation,
    do_zero,
)


def skip(reason):
    return lambda s, c: s.skip(c, reason)


def unsupported(s, c):
    raise Problem("an xlook command stzlab does not run (docs/xlook.md lists the supported ones)")


def stop(s, c):
    s.stop(c)


_SHOW = skip("display or print command")


#: (names, exact match?, handler) in xlook's order of matching (event.c)
DISPATCH = [
    (
        ("kp", "kill_plot", "kill_window", "kw", "new_window", "nw", "aw", "activate_window", "ap", "activate_plot"),
        True,
        _SHOW,
    ),
    (("q",), True, stop),
    (("quit",), False, stop),
    (("set_path",), False, skip("sets xlook's file path")),
    (("doit",), False, unsupported),
    (("all",), False, skip("array allocation")),
    (("read",), False, do_read),
    (("append",), False, unsupported),
    (("write",), False, skip("writes an xlook file; use --out")),
    (("qi_tool", "fric_tool"), False, do_qi),
    (("plotover", "plotall", "plotsr", "plotauto", "pa", "plotlog", "plotsame", "plotscale", "plot"), False, _SHOW),
    (("examin", "head"), False, _SHOW),
    (("getaschead", "tasc", "stdasc", "simplex"), False, unsupported),
    (("offset_int",), False, do_offset_int),
    (("offset",), False, unsupported),
    (("zero",), False, do_zero),
    (("r_row_col", "rrc"), False, unsupported),
    (("r_row", "rr"), False, do_r_row),
    (("r_col",), False, do_r_col),
    (("name",), False, do_name),
    (("comment",), False, skip("column comment (metadata only)")),
    (("pdfauto", "pdf", "decimat", "peak", "curv"), False, unsupported),
    (("summation",), False, do_summation),
    (("findint", "trend_a", "trend"), False, _SHOW),
    (("r_trend", "z_max", "z_min", "r_mean", "compress", "positive", "r_spike"), False, unsupported),
    (("mathint", "math_int"), False, do_math_int),
    (("math",), False, do_math),
    (("interpolate",), False, unsupported),
    (("sort", "order"), False, do_order),
    (("polyfit",), False, unsupported),
    (("cs", "strain"), False, do_strain),
    (("ec",), False, do_ec),
    (
        (
            "cgt",
            "calc_geometric_thinning",
            "rgt",
            "geometric_thinning",
            "vc",
            "vol_cor",
            "deriv",
            "exp",
            "ln",
            "Power1",
            "Power2",
            "normal",
            "chisqr",
            "scchisqr",
            "rclow",
            "genexp",
            "gensin",
            "Poly4",
            "ExpLin",
            "log",
            "recip",
            "power",
            "col_power",
            "rcph",
            "trig",
            "sin",
            "cos",
            "tan",
            "asin",
            "acos",
            "atan",
        ),
        False,
        unsupported,
    ),
    (("slope", "ras"), False, do_slope),
    (("rsm", "cm", "mem", "median_smooth", "ms"), False, unsupported),
    (("smooth",), False, do_smooth),
    (("typeall", "type_all", "type", "stat"), False, _SHOW),
    (("qi",), False, do_qi),
    (("scm",), False, unsupported),
]


def handler(name):
    """(handler, matched xlook name) for a command word, or (None, None) when xlook does not
    know it (xlook ignores such a line without a message)."""
    for names, exact, func in DISPATCH:
        for n in names:
            if (name == n) if exact else name.startswith(n):
                return func, n
    return None, None
