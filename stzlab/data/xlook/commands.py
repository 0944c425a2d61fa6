"""The xlook commands an r-file may hold: argument lists, checks and the recipe step each
becomes (facts from xlook's cmds.c, event.c, array.c, special.c, look_funcs.c; docs/xlook.md).

Each handler takes the session and the command and either applies one recipe step through
``session.apply`` or raises :class:`Problem`; the session turns a problem into a warning
naming the line (xlook prints a message and goes on) or, with ``strict``, an error.
Which handler a command word runs (by prefix, in xlook's own order) is the table of
:mod:`.dispatch`.
"""

from dataclasses import dataclass

#: xlook's law letters after the command ("qi.d"): d aging (Dieterich), r slip (Ruina)
LAWS = {"r": "slip", "d": "aging"}


class Problem(Exception):
    """A command xlook would reject or that stzlab cannot run: becomes a warning."""


@dataclass(frozen=True)
class QiRequest:
    """One ``qi``/``qi_tool`` fit as xlook reads it (rows are rows of the table at that
    point of the r-file; columns are table keys). Units as in the r-file: displacement µm,
    k [1/µm] (friction per µm), v0, v1 [µm/s], Dc1, Dc2 [µm]; dc2 < 0 means one state."""

    line: int
    command: str
    law: str
    disp: str
    mu: str
    out: int
    first: int
    vs: int
    last: int
    weight_row: int
    end_weight_row: int
    lin_term: float
    tol: float
    lam: float
    wc: float
    k: float
    v0: float
    v1: float
    mu0: float
    a: float
    b1: float
    dc1: float
    b2: float
    dc2: float

    @property
    def states(self):
        return 1 if self.dc2 < 0 else 2


def _int(token, what):
    try:
        return int(token)
    except ValueError:
        raise Problem(f"{what} must be an integer, got {token!r}") from None


def _num(token, what):
    try:
        return float(token)
    except ValueError:
        raise Problem(f"{what} must be a number, got {token!r}") from None


def _need(c, n, names):
    if len(c.args) != n:
        raise Problem(f"{c.name} takes {n} arguments ({names}), got {len(c.args)}")


def _name(name):
    if name.startswith("no_val"):
        raise Problem("'no_val' is xlook's name for an empty column (xlook: Name Error)")
    return name


def do_math(s, c, ranged=False):
    names = "col op value|col =|: out" + (" first last" if ranged else "") + " name unit"
    _need(c, 9 if ranged else 7, names)
    col, op, val, form, out = (
        _int(c.args[0], "column"),
        c.args[1],
        _num(c.args[2], "value"),
        c.args[3],
        _int(c.args[4], "out column"),
    )
    if op not in "+-*/" or len(op) != 1:
        raise Problem(f"illegal operation {op!r}; use + - * /")
    if form not in ("=", ":"):
        raise Problem(f"{form!r} must be '=' (value is a number) or ':' (value is a column)")
    s.col_in(col)
    other = s.col_in(int(val)) if form == ":" else None
    s.col_out(out)
    first, last = s.rows(_int(c.args[5], "first row"), _int(c.args[6], "last row"), col) if ranged else (0, s.n - 1)
    name, unit = _name(c.args[-2]), c.args[-1]
    spec = {
        "step": "math",
        "column": s.key(col),
        "op": op,
        "to": s.key(out),
        "start": first,
        "stop": last,
        "unit": unit,
    }
    if other is None:
        spec["value"] = val
        zeros = 0  # the math step refuses a constant divisor of 0
    else:
        spec["other"] = other
        zeros = int((s.values(int(val))[first : last + 1] == 0).sum())
    if op == "/" and zeros:
        s.warn(
            c,
            f"division by zero in {zeros} row(s): inf/NaN there, as in xlook (labs add a "
            f"tiny constant to the divisor first, e.g. p655_r's '+ 1e-7')",
            strict=False,
        )
    s.apply(c, spec, out, name, unit)


def do_math_int(s, c):
    do_math(s, c, ranged=True)


def do_summation(s, c):
    _need(c, 4, "col out name unit")
    col, out = s.col_in(_int(c.args[0], "column")), _int(c.args[1], "out column")
    s.col_out(out)
    s.apply(
        c, {"step": "summation", "column": col, "to": s.key(out), "unit": c.args[3]}, out, _name(c.args[2]), c.args[3]
    )


def do_r_col(s, c):
    if not c.args:
        raise Problem("r_col takes 1 argument (column)")
    col = _int(c.args[0], "column")
    if not s.defined(col):
        raise Problem(f"column {col} is empty; nothing to remove")
    s.apply(c, {"step": "relabel", "drop": [s.key(col)]}, col, None, None, drop=True)


def do_r_row(s, c):
    _need(c, 2, "first last")
    first, last = _int(c.args[0], "first row"), _int(c.args[1], "last row")
    if last >= s.n:
        s.warn(
            c,
            f"last row {last} is past the table's {s.n} rows; rows {first}..{s.n - 1} "
            f"removed (xlook clamps it the same way)",
            strict=False,
        )
        last = s.n - 1
    first, last = s.rows(first, last, 1)
    s.apply(c, {"step": "delete_rows", "start": first, "stop": last})


def do_offset_int(s, c):
    _need(c, 4, "col rec1 rec2 y|n")
    col, r1, r2 = _int(c.args[0], "column"), _int(c.args[1], "rec1"), _int(c.args[2], "rec2")
    key = s.col_in(col)
    for r in (r1, r2):
        if not 0 <= r < s.n:
            raise Problem(f"row {r} is outside the column's rows 0..{s.n - 1}")
    if r2 < r1:
        raise Problem(f"rec2 {r2} comes before rec1 {r1}")
    s.apply(c, {"step": "remove_offset", "column": key, "start": r1, "stop": r2, "hold": c.args[3] == "y"})


def do_zero(s, c):
    _need(c, 2, "col row")
    key, row = s.col_in(_int(c.args[0], "column")), _int(c.args[1], "row")
    if not 0 <= row < s.n:
        raise Problem(f"row {row} is outside the table's rows 0..{s.n - 1}")
    s.apply(c, {"step": "zero", "column": key, "row": row})


def do_ec(s, c):
    _need(c, 8, "disp_col load_col out first last k name unit")
    disp, load, out = (_int(c.args[i], w) for i, w in enumerate(("disp column", "load column", "out column")))
    s.col_in(disp), s.col_in(load), s.col_out(out)
    first, last = s.rows(_int(c.args[3], "first row"), _int(c.args[4], "last row"), disp)
    k = _num(c.args[5], "stiffness")
    if k == 0:
        raise Problem("stiffness 0 divides by zero")
    s.apply(
        c,
        {
            "step": "elastic_correction",
            "column": s.key(disp),
            "load": s.key(load),
            "stiffness": k,
            "to": s.key(out),
            "unit": c.args[7],
            "start": first,
            "stop": last,
        },
        out,
        _name(c.args[6]),
        c.args[7],
    )


def do_strain(s, c):
    _need(c, 7, "disp_col thickness_col out first last name unit")
    disp, thick, out = (_int(c.args[i], "column") for i in range(3))
    s.col_in(disp), s.col_in(thick), s.col_out(out)
    first, last = s.rows(_int(c.args[3], "first row"), _int(c.args[4], "last row"), disp)
    s.apply(
        c,
        {
            "step": "shear_strain",
            "column": s.key(disp),
            "thickness": s.key(thick),
            "to": s.key(out),
            "start": first,
            "stop": last,
            "unit": c.args[6],
        },
        out,
        _name(c.args[5]),
        c.args[6],
    )


def do_order(s, c):
    _need(c, 3, "col first last")
    col = _int(c.args[0], "column")
    key = s.col_in(abs(col))
    first, last = s.rows(_int(c.args[1], "first row"), _int(c.args[2], "last row"), abs(col))
    s.apply(c, {"step": "order", "column": key, "start": first, "stop": last, "descending": col < 0})


def _windowed(s, c, step, two_inputs):
    n_in = 2 if two_inputs else 1
    cols = [_int(c.args[i], "column") for i in range(n_in + 1)]
    for col in cols[:n_in]:
        s.col_in(col)
    out = cols[-1]
    s.col_out(out)
    first, last = s.rows(_int(c.args[n_in + 1], "first row"), _int(c.args[n_in + 2], "last row"), cols[0])
    window = _int(c.args[n_in + 3], "window")
    if window > last - first + 1:
        raise Problem(
            f"window {window} is longer than rows {first}..{last} (xlook: Window can't be bigger than interval)"
        )
    spec = {"step": step, "to": s.key(out), "start": first, "stop": last, "window": window, "unit": c.args[-1]}
    spec.update({"x": s.key(cols[0]), "y": s.key(cols[1])} if two_inputs else {"column": s.key(cols[0])})
    s.apply(c, spec, out, _name(c.args[-2]), c.args[-1])


def do_slope(s, c):
    _need(c, 8, "x_col y_col out first last window name unit")
    _windowed(s, c, "running_slope", True)


def do_smooth(s, c):
    _need(c, 7, "col out first last window name unit")
    _windowed(s, c, "smooth", False)


def do_name(s, c):
    _need(c, 3, "col name unit")
    col = _int(c.args[0], "column")
    s.col_in(col)
    s.label(col, _name(c.args[1]), c.args[2])


def do_read(s, c):
    s.skip(c, "the data file given on the command line is used instead")


def do_qi(s, c):
    if c.name.startswith("qi_mvs"):
        raise Problem("qi_mvs (several velocity steps, read from the next line) is not supported")
    if len(c.args) < 20:
        raise Problem(
            f"{c.name} takes 20 arguments (d_col mu_col mod_col first vs last "
            f"weight_row c tol lambda wc k v0 v1 mu0 a b1 Dc1 b2 Dc2), got {len(c.args)}"
        )
    law = "r"
    for flag in c.name.partition(".")[2].lower():
        if flag in "pmj":
            raise Problem(f"law '.{flag}' is not supported; stzlab runs '.r' (slip) and '.d' (aging)")
        if flag in "tkl":
            raise Problem(
                f"option '.{flag}' (time as independent variable / return velocity or state) is not supported"
            )
        law = flag if flag in LAWS else law
    ints = [
        _int(t, w)
        for t, w in zip(
            c.args[:7], ("disp column", "mu column", "model column", "first row", "vs row", "last row", "weight row")
        )
    ]
    nums = [_num(t, "parameter") for t in c.args[7:20]]
    d, m, out, first, vs, last, weight = ints
    s.col_in(d), s.col_in(m), s.col_out(out)
    if not (first <= vs <= last and first <= weight <= last and first >= 0 and last < s.n):
        raise Problem(
            f"rows: need 0 <= first ({first}) <= vs_row ({vs}), weight_row ({weight}) <= last ({last}) < {s.n} rows"
        )
    end_weight = 0
    if nums[3] < 0:  # wc < 0: xlook asks for end_weight_row; in a file that is the next line
        end_weight = _int((s.next_line(c) or "x").split()[0], "end_weight_row (next line)")
    s.fit(c, QiRequest(c.line, c.text, LAWS[law], s.key(d), s.key(m), out, first, vs, last, weight, end_weight, *nums))
