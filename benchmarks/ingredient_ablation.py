"""Which model ingredients does each figure scene need? -> reports/ingredient_ablation.{md,json}

Each figure scene (Figs 2-8, full settings, the preset its notebook runs) is re-run with each
ingredient of stzlab.paper.ingredients switched to its simplest form at the operating point,
and its claims (the notebook's claim functions) are re-evaluated. The minimal set is found
greedily (switch an ingredient off when every claim that holds with the full model still
holds; ingredients tried in INGREDIENTS order), then the scene is timed with the full and the
minimal set (median of 3). The paper's three statements about ingredients are measured:
G(chi) and softening before failure (Fig 5 text), mu0(chi) and the instability, xi and rate
weakening. Usage: python benchmarks/ingredient_ablation.py [--repeats N]
"""

import argparse
import json
import math
import pathlib
import statistics
import time

from stzlab import paper
from stzlab.model import mapping
from stzlab.model.params import load_params
from stzlab.paper import ingredients as I
from stzlab.paper.measures import prefailure_softening

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "reports"


def _stick(fig, preset, scene, ov):
    cfg = paper.settings(scene, False)
    runs = paper.stick_slip(preset, cfg["pressures"], cfg["duration"], paper.VELOCITY, cfg["dt"], ov)
    if fig == "fig4":
        return paper.stick_slip_claims("4", runs), runs
    if fig == "fig6":
        return paper.compactivity_claims("6", runs), runs
    points = paper.recurrence_points(runs)
    return [paper.recurrence_claim("8", preset, dict(zip(points.normal_stress, points["mean"]))),
            paper.recurrence_slope_claim("8", preset, points)], runs


def _single(fig, preset, ov):
    cfg = paper.settings("single", False)
    run = paper.stick_slip(preset, [8.0], cfg["duration"], paper.VELOCITY, cfg["dt"], ov)[8.0]
    if fig == "fig7":
        return paper.plastic_rate_claims("7", run), {8.0: run}
    st = paper.late_stats(run)
    return [paper.recurrence_claim("5", preset, {8.0: st["recurrence"]}),
            paper.thickness_claim("5", preset, {8.0: st["thickness_drop"]})], {8.0: run}


def _step(preset, ov):
    cfg = paper.settings("velocity_step", False)
    run = paper.velocity_step(preset, 8.0, cfg["velocities"], cfg["durations"], cfg["dt"], ov)
    steps = paper.velocity_step_measures(run, cfg["velocities"], cfg["durations"])
    return paper.velocity_step_claims("2", run, steps, paper.rsf_mapping(run, cfg["velocities"][0])), {8.0: run}


def _hold(preset, ov):
    cfg = paper.settings("slide_hold_slide", False)
    run = paper.slide_hold(preset, 8.0, cfg["holds"], cfg["slide"], paper.VELOCITY, cfg["dt"], ov)
    return paper.slide_hold_claims("3", run, paper.healing(run, cfg["holds"], cfg["slide"])), {8.0: run}


#: figure -> (preset its notebook runs, runner(preset, overrides) -> (claims, runs))
SCENES = {
    "fig2": ("table1", _step),
    "fig3": ("table1", _hold),
    "fig4": (None, lambda pr, ov: _stick("fig4", pr, "stick_slip", ov)),
    "fig5": (None, lambda pr, ov: _single("fig5", pr, ov)),
    "fig6": (None, lambda pr, ov: _stick("fig6", pr, "compactivity", ov)),
    "fig7": (None, lambda pr, ov: _single("fig7", pr, ov)),
    "fig8": (None, lambda pr, ov: _stick("fig8", pr, "recurrence", ov)),
}


def held(claims):
    """{claim name: holds?} of the counted claims."""
    return {c.claim: c.verdict == paper.PASS for c in claims if c.counts}


def run_scene(fig, off):
    preset, runner = SCENES[fig]
    preset = paper.resolve_preset(preset)
    ov = I.overrides(load_params(preset), off)
    try:
        claims, runs = runner(preset, ov)
    except Exception as exc:  # a failed integration: no claim holds
        return {"error": f"{type(exc).__name__}: {exc}"}, {}
    return held(claims), runs


def minimal_set(fig, full):
    """Greedy: switch each ingredient off in turn, keep it off when no full-model claim is lost."""
    need = {k for k, v in full.items() if v}
    if not need:  # no claim holds with the full model: nothing to keep, the scene runs the full model
        return []
    off = []
    for ing in I.INGREDIENTS:
        res, _ = run_scene(fig, off + [ing])
        if "error" not in res and all(res.get(k) for k in need):
            off.append(ing)
    return off


def timed(fig, off, repeats):
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_scene(fig, off)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def statements(preset):
    """The paper's statements about ingredients, measured at 8 MPa and 5 µm/s."""
    params = load_params(preset)
    out = {}
    cfg = paper.settings("single", False)
    for name, off in (("full", []), ("G constant", ["G"]), ("mu0 constant", ["mu0"]), ("xi = 0", ["xi"])):
        run = paper.stick_slip(preset, [8.0], cfg["duration"], paper.VELOCITY, cfg["dt"],
                               I.overrides(params, off))[8.0]
        st = paper.late_stats(run)
        row = {"n_late": st["n_late"], "softening": prefailure_softening(run) if st["n_late"] >= 1 else math.nan}
        try:
            m = mapping.stz_to_rsf(run.params, 8e6, 5e-6)
            row["a_minus_b"] = m.A_minus_B / 8e6
        except ValueError:
            row["a_minus_b"] = math.nan
        out[name] = row
    return out


def _claims_cell(full, res):
    if "error" in res:
        return "run failed"
    kept = [k for k, v in full.items() if v]
    lost = [k for k in kept if not res.get(k)]
    return f"{len(kept) - len(lost)} of {len(kept)}" + (f" (lost: {'; '.join(lost)})" if lost else "")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rows, md = {}, []
    for fig in SCENES:
        full, _ = run_scene(fig, [])
        single = {ing: run_scene(fig, [ing])[0] for ing in I.INGREDIENTS}
        off = minimal_set(fig, full)
        t_full, t_min = timed(fig, [], args.repeats), timed(fig, off, args.repeats)
        rows[fig] = {"preset": paper.resolve_preset(SCENES[fig][0]), "full": full, "single_off": single,
                     "minimal_off": off, "wall_full": t_full, "wall_minimal": t_min,
                     "recorded": list(I.MINIMAL.get(fig, ())) == off}
        print(fig, off, f"{t_full:.2f} s -> {t_min:.2f} s", flush=True)
    st = statements(paper.resolve_preset(None))
    (OUT / "ingredient_ablation.json").write_text(json.dumps({"scenes": rows, "statements": st}, indent=1,
                                                             default=float))
    (OUT / "ingredient_ablation.md").write_text(report(rows, st))


def report(rows, st):
    ings = list(I.INGREDIENTS)
    lines = ["# Ingredient ablation: which ingredients each figure scene needs", "",
             "Made by `benchmarks/ingredient_ablation.py`. Each figure scene (full settings, the preset its notebook "
             "runs) is re-run with one ingredient switched to its simplest form at the operating point "
             f"({I.OPERATING_POINT[0]:g} MPa, {I.OPERATING_POINT[1]:g} µm/s; `stzlab.paper.ingredients`):", ""]
    lines += [f"- **{k}**: {v}" for k, v in I.INGREDIENTS.items()]
    lines += ["", "Cells: how many of the claims that hold with the full model still hold.", "",
              "| figure | preset | claims held (full) | " + " | ".join(f"{k} off" for k in ings) +
              " | minimal set: switched off | wall full [s] | wall minimal [s] |",
              "|---|---|---|" + "---|" * len(ings) + "---|---|---|"]
    for fig, r in rows.items():
        n_full = sum(r["full"].values()) if "error" not in r["full"] else 0
        cells = [_claims_cell(r["full"], r["single_off"][k]) for k in ings]
        lines.append(f"| {fig} | {r['preset']} | {n_full} of {len(r['full'])} | " + " | ".join(cells) +
                     f" | {', '.join(r['minimal_off']) or '(none: full model)'} | {r['wall_full']:.2f} | "
                     f"{r['wall_minimal']:.2f} |")
    stale = [f for f, r in rows.items() if not r["recorded"]]
    lines += ["", "The minimal sets are recorded in `stzlab.paper.ingredients.MINIMAL` (the scenes run them with "
              "`figure=...`)" + (f"; **not yet recorded for {', '.join(stale)}**." if stale else "; all agree with "
                                  "this run."), "",
              "## The paper's statements about ingredients (8 MPa, 5 µm/s, "
              f"`{paper.resolve_preset(None)}`)", "",
              "| model | late events | pre-failure slope / mid-stick slope | (A − B)/p at steady state |",
              "|---|---|---|---|"]
    for name, r in st.items():
        lines.append(f"| {name} | {r['n_late']} | {r['softening']:.3g} | {r['a_minus_b']:.3g} |")
    lines += ["", "Softening before failure: a ratio below 1 means the stress-time curve bends over before the "
              "event. Rate weakening: (A − B)/p < 0 (eq (12), `stzlab.model.mapping`).", ""]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
