"""The reproduce run's index: claim tables, per-figure reasons, ``index.html`` and ``index.json``.

:func:`write_index` writes, per figure, its verdict, the preset it ran, the claim table, the
parameters, wall time, figure thumbnails and, for a failing figure, a ``reason``: its failing
counted predictions in one or two sentences and a link to the docs section that explains them
(:data:`DOCS`). :func:`summary_line` is the last line ``stzlab reproduce`` prints. The HTML is
rendered from the jinja2 templates in ``templates/`` (autoescaped).
"""

import datetime
import functools
import json
import platform

from ..data.writers import write_text
from .base_rates import IMPLIED

#: the docs section that explains each report's claims and failures (relative to the repository)
DOCS = {
    key: f"docs/reproduction.md#{key.replace('fig', 'fig-')}"
    for key in ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "p655")
}
#: failing predictions a reason names (the rest are in the claim table)
REASON_CLAIMS = 2

INDEX_CSS = """body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #bbb;padding:3px 6px;
font-size:90%;vertical-align:top}th{background:#eee}.pass{color:#070;font-weight:bold}
.fail{color:#b00;font-weight:bold}.error{color:#fff;background:#b00;font-weight:bold}
.not-tested{color:#666}.target{color:#555;font-style:italic}img{max-width:360px;border:1px solid #ddd;margin:2px}code{font-size:90%}"""


@functools.cache
def template(name):
    """The jinja2 template ``templates/<name>`` (package data), HTML-escaping every value."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("stzlab.paper", "templates"), autoescape=True, keep_trailing_newline=True
    )
    env.filters["css"] = lambda v: str(v).replace(" ", "-")  # a verdict as a CSS class
    return env.get_template(name)


def _implied(r):
    return r.get("base_rate") is not None and r["base_rate"] >= IMPLIED


def role_summary(claims):
    """'predictions: 3 of 4 pass; implied by the targets (not counted): 2; targets (not
    counted): 2 of 2 pass' over the tested rows: counted predictions, predictions implied by
    the targets (base rate >= IMPLIED) and targets (every target row, counted or not; left out
    when the table has none)."""
    tested = [r for r in claims if r["verdict"] != "not tested"]
    preds = [r for r in tested if r.get("role", "prediction") == "prediction" and r.get("counts", True)]
    targets = [r for r in tested if r.get("role") == "target"]
    implied = [r for r in tested if r.get("role", "prediction") == "prediction" and _implied(r)]
    parts = [f"predictions: {sum(r['verdict'] == 'pass' for r in preds)} of {len(preds)} pass"]
    if implied:
        parts.append(f"implied by the targets (not counted): {len(implied)}")
    if targets:
        parts.append(f"targets (not counted): {sum(r['verdict'] == 'pass' for r in targets)} of {len(targets)} pass")
    return "; ".join(parts)


def claims_html(data):
    """An HTML table of claim rows with the figure verdict: each row's role (target: the preset
    was calibrated on it, shown but not counted; prediction: counted unless implied by the
    targets), its base rate, and the count of both."""
    return template("claims.html.j2").render(
        verdict=data["verdict"],
        figure=data["figure"],
        claims=data["claims"],
        summary=role_summary(data["claims"]),
        implied=IMPLIED,
    )


def reason(outcome):
    """Why a report failed, in one or two sentences with its docs link ("" when it did not)."""
    if outcome.status != "ok":
        return f"The notebook stopped with an error: {outcome.error[:200]}. See logs/{outcome.name}.kernel.log."
    if outcome.verdict != "fail":
        return ""
    failed = [
        r
        for r in outcome.claims
        if r.get("counts", True) and r.get("role", "prediction") == "prediction" and r["verdict"] == "fail"
    ]
    named = "; ".join(
        f"{r['claim']} (stated {r['stated']}; measured {r['measured']}{_base_rate_words(r)})"
        for r in failed[:REASON_CLAIMS]
    )
    more = f" and {len(failed) - REASON_CLAIMS} more" if len(failed) > REASON_CLAIMS else ""
    return f"{len(failed)} counted prediction(s) fail: {named}{more}. Why: {DOCS.get(outcome.key, 'docs/reproduction.md')}."


def _base_rate_words(row):
    """What a failed prediction's base rate says: at 0, no target-meeting set of the pool passes
    it, so the failure is the model's near its calibration, not the preset's choice."""
    rate, pool = row.get("base_rate"), row.get("base_pool")
    if rate is None or pool is None or rate != rate:
        return ""
    if rate == 0:
        return f"; no set of the {int(pool)} that meet the preset's targets passes it: the model fails it near its calibration"
    return f"; {rate * pool:.0f} of the {int(pool)} sets that meet the preset's targets pass it"


def presets_of(outcome):
    """The preset(s) a report ran (its ``preset`` and ``reference`` parameters, when set)."""
    from .protocols import resolve_preset

    p = outcome.parameters
    if "preset" not in p:
        return []
    names = [str(resolve_preset(p.get("preset")))]
    if p.get("reference") and str(p["reference"]) not in names:
        names.append(str(p["reference"]))
    return names


def summary_line(outcomes, where):
    """'3 of 8 figures pass; 5 fail: see reports/index.html' (errors and untested counted too)."""
    n = len(outcomes)
    passed = sum(o.verdict == "pass" for o in outcomes)
    failed = sum(o.verdict == "fail" for o in outcomes)
    errors = sum(o.status != "ok" for o in outcomes)
    other = n - passed - failed - errors
    extra = (f"; {errors} error(s)" if errors else "") + (f"; {other} not tested" if other else "")
    return f"{passed} of {n} figures pass; {failed} fail{extra}: see {where}/index.html"


def write_index(out, outcomes, quick, overrides, total):
    """``index.html`` and ``index.json``: per figure the verdict, the presets it ran, the
    reason of a failure, claim table, parameters, wall time, report link and thumbnails."""
    from .. import __version__

    meta = {
        "stzlab_version": __version__,
        "python": platform.python_version(),
        "built": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "quick": bool(quick),
        "overrides": overrides,
        "wall_time": round(total, 2),
        "implied_base_rate": IMPLIED,
    }
    rows = [
        {**o.__dict__, "presets": presets_of(o), "reason": reason(o), "docs": DOCS.get(o.key, "")} for o in outcomes
    ]
    write_text(
        json.dumps({"meta": meta, "reports": rows}, indent=1, default=str, ensure_ascii=False), out / "index.json"
    )
    figs = out / "figures"
    shown = [
        {
            **r,
            "summary": role_summary(r["claims"]) if r["claims"] else "",
            "figures": [png.name for png in sorted(figs.glob(f"{r['key']}_*.png"))],
            "parameters": ", ".join(f"{k} = {v!r}" for k, v in r["parameters"].items() if k != "figures_dir"),
        }
        for r in rows
    ]
    write_text(template("index.html.j2").render(css=INDEX_CSS, meta=meta, reports=shown), out / "index.html")
