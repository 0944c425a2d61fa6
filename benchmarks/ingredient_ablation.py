"""What each ingredient does in the stick-slip scenes, per preset -> reports/ingredient_ablation.{md,json}

Usage: python benchmarks/ingredient_ablation.py [PRESET ...] [--repeats N] [--out DIR]
(default presets: table1-r0x10 pareto-7of9-1changed; pass the presets to study, e.g. a
rebuilt paper-calibrated).

Per preset, three measurements:

1. **How much G varies over a cycle**: the full model at 4, 6 and 8 MPa (200 s, 5 µm/s);
   G/p(chi(t)) of eq (7) over the cycles after the first event: (max - min)/mean, and the
   stick-phase loading slope with G(chi) against G constant.
2. **Each scene (Figs 4-8, full settings)** with each ingredient of stzlab.paper.ingredients
   switched to its simplest form, and with the scenes' reduced set (chi_hat and G constant):
   how many of the claims that hold with the full model still hold, and the largest relative
   difference of the numbers the scene reports (stzlab.paper.ingredients.reported) over its
   pressures and whole duration. Then the set the scene actually runs (the paired check of
   stzlab.paper.ingredients.choose) and the scene's wall time with the full model and with
   it (median of N).
3. **The paper's three statements about ingredients** at 4 and 8 MPa: softening before
   failure with G(chi) and G constant (Section 4: "G(chi) ... produces the softening of
   the granular layer immediately prior to failure"), the instability with mu0(chi) and mu0
   constant (Section 2, eq (3)), rate weakening with xi and xi = 0 (eqs (9)-(10)).
"""

import argparse
import json
import math
import pathlib
import statistics
import sys
import time

import numpy as np

from stzlab import paper
from stzlab.errors import StzlabError
from stzlab.model import mapping, stz
from stzlab.model.presets import load_params
from stzlab.paper import ingredients as I
from stzlab.paper.measures import prefailure_softening

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_PRESETS = ["table1-r0x10", "pareto-7of9-1changed"]
#: figure -> (scene settings, claims of its runs {p: Run})
SCENES = {
    "fig4": ("stick_slip", lambda pr, runs: paper.stick_slip_claims("4", runs)),
    "fig5": ("single", lambda pr, runs: _fig5_claims(pr, runs)),
    "fig6": ("compactivity", lambda pr, runs: paper.compactivity_claims("6", runs)),
    "fig7": ("single", lambda pr, runs: paper.plastic_rate_claims("7", runs[8.0])),
    "fig8": ("recurrence", lambda pr, runs: _fig8_claims(pr, runs)),
}
REDUCED = ("chihat", "G")


def _fig5_claims(preset, runs):
    st = paper.late_stats(runs[8.0])
    return [
        paper.recurrence_claim("5", preset, {8.0: st["recurrence"]}),
        paper.thickness_claim("5", preset, {8.0: st["thickness_drop"]}),
    ]


def _fig8_claims(preset, runs):
    points = paper.recurrence_points(runs)
    return [
        paper.recurrence_claim("8", preset, dict(zip(points.normal_stress, points["mean"]))),
        paper.recurrence_slope_claim("8", preset, points),
    ]


def _runs(preset, scene, off):
    cfg = paper.settings(scene, False)
    ov = I.overrides(load_params(preset), off) if off else None
    return paper.stick_slip(preset, cfg["pressures"], cfg["duration"], paper.VELOCITY, cfg["dt"], ov)


def g_variation(preset, pressures=(4.0, 6.0, 8.0), duration=200.0):
    """Per pressure: (max - min)/mean of G/p over the late cycles [-], G/p range, and the
    median stick loading slope [MPa/s] with G(chi) and with G constant."""
    params = load_params(preset)
    g_off = I.overrides(params, ["G"])
    out = {}
    for p in pressures:
        run = paper.stick_slip(preset, [p], duration, paper.VELOCITY, 0.01)[p]
        const = paper.stick_slip(preset, [p], duration, paper.VELOCITY, 0.01, g_off)[p]
        th = stz.pack(run.params, p * 1e6, paper.VELOCITY * 1e-6)
        t, chi = run.table.time.to_numpy(), run.table.chi.to_numpy()
        late = t > (run.catalogue.t_end.iloc[0] if len(run.catalogue) else t[-1] / 2)
        g = np.array([stz.shear_modulus_ratio(c, th)[0] for c in chi[late]])
        out[p] = {
            "n_late": int(max(len(run.catalogue) - 1, 0)),
            "g_min": float(g.min()),
            "g_max": float(g.max()),
            "g_variation": float((g.max() - g.min()) / g.mean()),
            "g_constant": g_off["G0"],
            "stick_slope": paper.loading_slopes(run)[1],
            "stick_slope_g_constant": paper.loading_slopes(const)[1],
        }
    return out


def held(claims):
    """{claim: holds?} of the judged claims (predictions that count and targets; not the rows
    shown for information only). ``claims`` may nest lists of rows."""
    flat = [c for item in claims for c in (item if isinstance(item, list) else [item])]
    return {c.claim: c.verdict == paper.PASS for c in flat if c.counts or c.role == "target"}


def scene_ablation(preset, fig):
    """Claims kept and largest relative difference of the reported numbers, per ingredient set."""
    scene, claims_of = SCENES[fig]
    full_runs = _runs(preset, scene, ())
    full = held(claims_of(preset, full_runs))
    ref = {p: I.reported(fig, r) for p, r in full_runs.items()}
    rows = {}
    for off in [[k] for k in I.INGREDIENTS] + [list(REDUCED)]:
        try:
            runs = _runs(preset, scene, off)
        except Exception as exc:  # a failed integration: report it, keep going
            rows["+".join(off)] = {"error": f"{type(exc).__name__}: {exc}"}
            continue
        res = held(claims_of(preset, runs))
        need = [k for k, v in full.items() if v]
        diffs = [
            d
            for p, r in runs.items()
            for q, d in I.relative_differences(ref[p], I.reported(fig, r)).items()
            if q != "events" or not math.isfinite(d)
        ]
        worst = max(diffs, default=0.0)
        rows["+".join(off)] = {
            "kept": sum(bool(res.get(k)) for k in need),
            "of": len(need),
            "lost": [k for k in need if not res.get(k)],
            "max_rel_diff": worst,
        }
    return full, rows


def timed_scene(preset, fig, repeats):
    """The scene as its notebook runs it (with the paired check) and with the full model:
    median wall times [s] and the IngredientChoice."""
    scene = SCENES[fig][0]
    cfg = paper.settings(scene, False)
    walls_full, walls_chosen, choice = [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        paper.stick_slip(preset, cfg["pressures"], cfg["duration"], paper.VELOCITY, cfg["dt"])
        walls_full.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        runs = paper.stick_slip(preset, cfg["pressures"], cfg["duration"], paper.VELOCITY, cfg["dt"], figure=fig)
        walls_chosen.append(time.perf_counter() - t0)
        choice = next(iter(runs.values())).ingredients
    return statistics.median(walls_full), statistics.median(walls_chosen), choice


def statements(preset, pressures=(4.0, 8.0)):
    """The paper's statements about ingredients, measured at each pressure and 5 µm/s."""
    params = load_params(preset)
    out = {}
    for p in pressures:
        for name, off in (("full", []), ("G constant", ["G"]), ("mu0 constant", ["mu0"]), ("xi = 0", ["xi"])):
            run = paper.stick_slip(preset, [p], 200.0, paper.VELOCITY, 0.005, I.overrides(params, off))[p]
            st = paper.late_stats(run)
            row = {
                "n_late": st["n_late"],
                "recurrence": st["recurrence"],
                "softening": prefailure_softening(run) if st["n_late"] >= 1 else math.nan,
            }
            try:
                row["a_minus_b"] = mapping.stz_to_rsf(run.params, p * 1e6, 5e-6).A_minus_B / (p * 1e6)
            except ValueError:
                row["a_minus_b"] = math.nan
            out[f"{p:g} MPa, {name}"] = row
    return out


def study(preset, repeats):
    t0 = time.perf_counter()
    res = {"g_variation": g_variation(preset), "scenes": {}, "statements": statements(preset)}
    for fig in SCENES:
        full, rows = scene_ablation(preset, fig)
        wall_full, wall_chosen, choice = timed_scene(preset, fig, repeats)
        res["scenes"][fig] = {
            "claims_full": full,
            "ablation": rows,
            "chosen_off": list(choice.off),
            "check": [
                {
                    "off": list(c.off),
                    "differences": c.differences,
                    "unmatched": list(c.unmatched),
                    "speedup": c.speedup,
                    "passed": c.passed,
                }
                for c in choice.checks
            ],
            "wall_full": wall_full,
            "wall_chosen": wall_chosen,
        }
        print(
            f"{preset} {fig}: runs {list(choice.off) or 'full model'}; {wall_full:.2f} s full, "
            f"{wall_chosen:.2f} s as run",
            file=sys.stderr,
            flush=True,
        )
    res["wall_time"] = time.perf_counter() - t0
    return res


def _pct(x):
    return "run failed" if x is None else ("∞" if not math.isfinite(x) else f"{100 * x:.2g} %")


def _cell(r):
    if "error" in r:
        return "run failed"
    return f"{r['kept']}/{r['of']}, {_pct(r['max_rel_diff'])}"


def report(results):
    """The markdown report of :func:`study` results {preset: result}."""
    lines = [
        "# Ingredient ablation: what each ingredient does in the stick-slip scenes",
        "",
        f"Made by `benchmarks/ingredient_ablation.py {' '.join(results)}`. Simplest forms at the full model's "
        f"steady state at {I.OPERATING_POINT[0]:g} MPa and {I.OPERATING_POINT[1]:g} µm/s "
        "(`stzlab.paper.ingredients`):",
        "",
    ]
    lines += [f"- **{k}**: {v}" for k, v in I.INGREDIENTS.items()]
    lines += [
        "",
        "Figs 2–3 run the full model (their reported numbers, the steady state's rate dependence, move by "
        "more than 1 % with χ̂ constant) and are not ablated here. The notebooks of Figs 4–8 run a reduced "
        f"set only where a short paired run finds it within {100 * I.TOLERANCE:g} % of the full model "
        "(`stzlab.paper.ingredients.choose`).",
        "",
        "## Summary",
        "",
    ]
    lines += [_summary(name, res) for name, res in results.items()]
    lines += ["", "The paper's three statements about ingredients, restated with these numbers:", ""]
    lines += _statements_summary(results) + [""]
    for preset, res in results.items():
        lines += _preset_section(preset, res)
    lines += [
        "Softening before failure: the shear-stress slope over the last 10 % of a stick phase divided by the "
        "slope over its central half (below 1: the curve bends over before the event). Rate weakening: "
        "(A − B)/p < 0 at the steady state (eq (12), `stzlab.model.mapping`).",
        "",
    ]
    return "\n".join(lines) + "\n"


def _preset_section(preset, res):
    names = ["+".join(o) for o in [[k] for k in I.INGREDIENTS] + [list(REDUCED)]]
    lines = [
        f"## `{preset}`",
        "",
        "### How much G varies over a cycle (full model, 200 s, cycles after the first)",
        "",
        "| p [MPa] | late events | G/p min | G/p max | (max − min)/mean | G/p constant | "
        "stick slope G(χ) [MPa/s] | stick slope G const [MPa/s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p, g in res["g_variation"].items():
        lines.append(
            f"| {p:g} | {g['n_late']} | {g['g_min']:.3g} | {g['g_max']:.3g} | "
            f"{100 * g['g_variation']:.2g} % | {g['g_constant']:.3g} | {g['stick_slope']:.3g} | "
            f"{g['stick_slope_g_constant']:.3g} |"
        )
    lines += [
        "",
        "### Each scene with one ingredient (or the scenes' reduced set) in its simplest form",
        "",
        "Cells: claims that hold with the full model and still hold / their number, and the largest relative "
        "difference of the numbers the scene reports (over its pressures, whole 200 s runs; ∞ = events in "
        "one model only). Last columns: the set the notebook runs (paired check, "
        "`stzlab.paper.ingredients.choose`) and the scene's wall time (median), full model and as run "
        "(check included).",
        "",
        "| figure | claims (full) | "
        + " | ".join(f"{n} off" for n in names)
        + " | notebook runs | wall full [s] | wall as run [s] |",
        "|---|---|" + "---|" * len(names) + "---|---|---|",
    ]
    for fig, s in res["scenes"].items():
        chosen = ", ".join(s["chosen_off"]) + " constant" if s["chosen_off"] else "full model"
        lines.append(
            f"| {fig} | {sum(s['claims_full'].values())}/{len(s['claims_full'])} | "
            + " | ".join(_cell(s["ablation"][n]) for n in names)
            + f" | {chosen} | {s['wall_full']:.2f} | {s['wall_chosen']:.2f} |"
        )
    lines += [
        "",
        "### The paper's statements about ingredients",
        "",
        "| p, model | late events | recurrence [s] | pre-failure slope / mid-stick slope | (A − B)/p |",
        "|---|---|---|---|---|",
    ]
    for name, r in res["statements"].items():
        lines.append(
            f"| {name} | {r['n_late']} | {r['recurrence']:.3g} | {r['softening']:.3g} | {r['a_minus_b']:.3g} |"
        )
    return lines + [""]


def _span(values, fmt="{:.2g}", scale=1.0):
    vals = [scale * v for v in values if math.isfinite(v)]
    if not vals:
        return "n/a"
    lo, hi = fmt.format(min(vals)), fmt.format(max(vals))
    return lo if lo == hi else f"{lo}–{hi}"


def _summary(name, res):
    """One bullet per preset: G's variation, the reduced sets' errors, what the notebooks run."""
    gv = _span([g["g_variation"] for g in res["g_variation"].values()], scale=100)
    scenes = res["scenes"]
    both = _span([s["ablation"]["+".join(REDUCED)].get("max_rel_diff", math.nan) for s in scenes.values()], scale=100)
    chi = {f: s["ablation"]["chihat"].get("max_rel_diff", math.nan) for f, s in scenes.items()}
    runs = "; ".join(
        f"{f} {', '.join(s['chosen_off']) + ' constant' if s['chosen_off'] else 'full model'}"
        for f, s in scenes.items()
    )
    regime = [
        f for f, s in scenes.items() if not math.isfinite(s["ablation"]["+".join(REDUCED)].get("max_rel_diff", 0.0))
    ]
    regime = f" and {', '.join(regime)} change regime at a pressure (events in one model only)" if regime else ""
    return (
        f"- `{name}`: G/p varies by {gv} % over a cycle at 4–8 MPa. With χ̂ and G constant the numbers the "
        f"scenes report move by {both} %{regime}; with χ̂ constant alone by "
        + ", ".join(f"{_pct(d)} ({f})" for f, d in chi.items())
        + f". The notebooks run: {runs}."
    )


def _softening_reading(ratios):
    """What the pre-failure slope ratios (with G(chi), with G constant) say about the claim."""
    ok = [(a, b) for a, b in ratios if math.isfinite(a) and math.isfinite(b)]
    if not ok:
        return "No stick-slip run to measure it on."
    const_softens = sum(b < 1 for _, b in ok)
    more = sum(a < b for a, b in ok)
    head = (
        "The layer softens before failure with G constant as well, so the softening does not need G(χ). "
        if const_softens == len(ok)
        else f"With G constant the layer softens in {const_softens} of {len(ok)} cases. "
    )
    return (
        head + f"G(χ) makes it soften more in {more} and less in {len(ok) - more} of the {len(ok)} cases; where G "
        "varies over a cycle, G(χ) changes the recurrence and the thickness drop (the tables; the constant is "
        "G/p at the 8 MPa steady state)."
    )


def _statements_summary(results):
    """The three statements across presets, each with its measured numbers."""
    soft, mu0, xi, ratios = [], [], [], []
    for name, res in results.items():
        st, g = res["statements"], res["g_variation"]
        for key in sorted({k.split(" MPa")[0] for k in st}, key=float):
            f, gc, mc, xc = (st[f"{key} MPa, {m}"] for m in ("full", "G constant", "mu0 constant", "xi = 0"))
            gv = g.get(float(key), {}).get("g_variation", math.nan)
            ratios.append((f["softening"], gc["softening"]))
            soft.append(
                f"`{name}` {key} MPa (G varies {100 * gv:.2g} %): {f['softening']:.2f} with G(χ), "
                f"{gc['softening']:.2f} with G constant"
            )
            mu0.append(f"`{name}` {key} MPa: {f['n_late']} → {mc['n_late']}")
            xi.append(f"`{name}` {key} MPa: {f['a_minus_b']:.2g} → {xc['a_minus_b']:.2g}")
    return [
        '- **"G(χ) produces the softening of the granular layer immediately prior to failure; this would not '
        'have been possible had we assumed G to be independent of χ"** (Section 4). Pre-failure slope / '
        "mid-stick slope (below 1 = softening): " + "; ".join(soft) + ". " + _softening_reading(ratios),
        '- **"[The nonmonotonic rheology that the frictional noise ξ gives: χ_ss and the thickness vary nonmonotonically with v], together with a χ-dependent μ0, accounts for rate weakening as well '
        'as stick-slip instabilities"** (Section 2, after eq (9)). Late events in 200 s with μ0(χ) → μ0 '
        "constant: " + "; ".join(mu0) + "; (A − B)/p goes to ≈ 0 (the tables).",
        '- **"If ξ ≠ 0, the compactivity χ can fall below χ̂0 for a range of slip rates"**, the rate '
        "weakening (Section 2, eqs (9)–(10)). (A − B)/p at the steady state with ξ → ξ = 0: "
        + "; ".join(xi)
        + "; with ξ = 0 there are no events.",
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("presets", nargs="*", default=DEFAULT_PRESETS, help="presets to study")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats per scene (median)")
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "reports", help="directory of the report")
    args = ap.parse_args(argv)
    try:
        for name in args.presets:
            load_params(name)  # an unknown preset fails here, before any run
    except StzlabError as exc:
        print(f"ingredient_ablation: {exc}", file=sys.stderr)
        return 2
    results = {name: study(name, args.repeats) for name in args.presets}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "ingredient_ablation.json").write_text(json.dumps(results, indent=1, default=float))
    (args.out / "ingredient_ablation.md").write_text(report(results))


if __name__ == "__main__":
    sys.exit(main())
