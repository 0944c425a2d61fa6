"""Rate-and-state fits of the p655 velocity steps (docs/rsf.md §5).

Reads data/p655/p655intact100l, applies data/p655/p655_recipe.toml, finds every load-point
velocity step 2.2 -> 22 µm/s and 23 -> 232 µm/s from lp_disp (stzlab.fit.locate_velocity_steps),
and fits each with the aging and slip laws, k fixed at 1.6e-3 /µm and fitted, with a
linear trend in lp_disp; with k fixed also with two state variables. Writes reports/p655_rsf_fits.md, .json (every fit, lmfit text
reports), _curves.parquet (data, model, residuals, decimated to <= 2000 points per fit) and
.png (data + model + residuals per step).
Usage: python benchmarks/p655_rsf_fits.py
"""

import math
import pathlib
import time

import pandas as pd

from stzlab import data
from stzlab.data import reduce
from stzlab.data.writers import write_json, write_text
from stzlab.fitting import rsf as fit

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "p655" / "p655intact100l"
RECIPE = ROOT / "data" / "p655" / "p655_recipe.toml"
PAIRS = ((2.2, 22.0), (23.0, 232.0))
K_LAB = 1.6e-3  # 1/µm


def load():
    raw = data.read(DATA)
    return reduce.apply(raw, reduce.load_recipe(RECIPE))


def _row(info, res):
    pj = res.to_json(extra=("trend",) + (("b2", "Dc2") if info["states"] == 2 else ()))["params"]
    rms = math.sqrt(res.chisqr / res.ndata)
    return dict(
        normal_stress=info.get("normal_stress"),
        rows=list(info["rows"]),
        t_step=info["t_step"],
        velocities=list(info["velocities"]),
        law=info["law"],
        states=info["states"],
        k_mode="fixed" if info["k"] != "fitted" else "fitted",
        params=pj,
        a_minus_b={"value": res.values["a_minus_b"], "stderr": res.stderr.get("a_minus_b")},
        chisqr=res.chisqr,
        redchi=res.redchi,
        ndata=res.ndata,
        nfev=res.nfev,
        success=res.success,
        rms=rms,
        noise=info["noise"],
        why_no_uncertainties=res.why_no_uncertainties,
        report=res.report(),
    )


def _fmt(p, digits=3):
    v, e = p["value"], p["stderr"]
    return f"{v:.{digits}g} ± {e:.2g}" if e is not None else f"{v:.{digits}g}"


def write_markdown(rows, wall):
    lines = [
        "# Rate-and-state fits of the p655 velocity steps\n",
        f"Made by `benchmarks/p655_rsf_fits.py` ({wall:.0f} s): `data/p655/p655intact100l` reduced with "
        "`data/p655/p655_recipe.toml`; steps located from lp_disp (2 s bins, ±30 % of the nominal "
        "velocities); window from 20 s before the step to 1000 µm of load-point displacement after it "
        "(or the next velocity change). Model: RSF spring-slider from steady state at the first "
        "velocity (v0 = that velocity), with a linear trend in lp_disp; fitted with lmfit "
        "least_squares at the data times (docs/rsf.md §5). Dc in µm, k and trend in 1/µm. "
        "Standard errors assume independent residuals (see the note below).\n",
        "| σn MPa | step µm/s | t_step s | rows | law | k | a | b | a − b | Dc µm | b2, Dc2 µm | k 1/µm | rms | "
        "noise | rms/noise | ok | note |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["params"]
        v1, v2 = r["velocities"][:2]
        lines.append(
            f"| {r['normal_stress']:.1f} | {v1:.3g}→{v2:.3g} | {r['t_step']:.2f} | {r['rows'][0]}:{r['rows'][1]} | "
            f"{r['law']}{' (2 states)' if r['states'] == 2 else ''} | {r['k_mode']} | {_fmt(p['a'])} | {_fmt(p['b'])} | {_fmt(r['a_minus_b'])} | "
            f"{_fmt(p['Dc'])} | {(_fmt(p['b2']) + ', ' + _fmt(p['Dc2'])) if r['states'] == 2 else '–'} | "
            f"{_fmt(p['k'])} | {r['rms']:.2g} | {r['noise']:.2g} | {r['rms'] / r['noise']:.2f} | "
            f"{'yes' if r['success'] else 'NO'} | {r['why_no_uncertainties']} |"
        )
    ok = [r for r in rows if r["success"] and not r["why_no_uncertainties"]]
    one = [r for r in rows if r["states"] == 1]
    two = [r for r in rows if r["states"] == 2]
    ratio = lambda rs: f"{min(r['rms'] / r['noise'] for r in rs):.2f}–{max(r['rms'] / r['noise'] for r in rs):.2f}"
    in_range = [
        r
        for r in ok
        if 0.003 <= r["params"]["a"]["value"] <= 0.01
        and 0.003 <= r["params"]["b"]["value"] <= 0.01
        and 1 <= r["params"]["Dc"]["value"] <= 100
    ]
    lines += [
        "",
        f"{sum(r['success'] for r in rows)}/{len(rows)} fits converged, {len(ok)} with usable "
        f"uncertainties (the others end at a bound, see note); {len(in_range)}/{len(ok)} of those "
        "have a, b in 0.003–0.01 and Dc in 1–100 µm. rms/noise: one state variable "
        f"{ratio(one)}, two (k fixed, started from the one-state fit) {ratio(two) if two else '–'}.\n",
        "Noise is the rms scatter of mu about its 1 s means before the step (`events.signal.binned_scatter`); rms/noise "
        "near 1 means residuals at the noise level; the excess is systematic misfit, mostly around the "
        "peak (the data peak is sharper than the one-state model's) and the pre-step trend (figure). The residuals are correlated in time (sampling at 100 Hz–1 kHz "
        "oversamples the transducer's bandwidth), so the covariance-based standard errors are lower "
        "bounds; the spread between laws and between fixed and fitted k is the better measure of the "
        "parameter uncertainty. Curves: `reports/p655_rsf_fits_curves.parquet`, figure "
        "`reports/p655_rsf_fits.png`; every lmfit report: `reports/p655_rsf_fits.json`.\n",
    ]
    write_text("\n".join(lines) + "\n", ROOT / "reports" / "p655_rsf_fits.md")


def curves_table(pairs_results):
    parts = []
    for i, (info, res) in enumerate(pairs_results):
        c = res.curves()[0]
        step = max(1, len(c) // 2000)
        c = c.iloc[::step].copy()
        c.insert(0, "fit", i)
        c.insert(1, "law", info["law"])
        c.insert(2, "k_mode", "fixed" if info["k"] != "fitted" else "fitted")
        c.insert(3, "states", info["states"])
        parts.append(c)
    return pd.concat(parts, ignore_index=True)


def figure(curves, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = sorted({(r["rows"][0], r["rows"][1]) for r in rows})
    fig, axes = plt.subplots(
        2, len(steps), figsize=(4.2 * len(steps), 6), sharex="col", gridspec_kw={"height_ratios": [3, 1]}, squeeze=False
    )
    for j, rr in enumerate(steps):
        idx = [i for i, r in enumerate(rows) if tuple(r["rows"]) == rr and r["states"] == 1]
        first = curves[curves.fit == idx[0]]
        x = first.lp_disp - first.lp_disp.iloc[0]
        axes[0, j].plot(x, first.mu, ".", ms=1, color="0.6", label="data")
        for i in idx:
            c = curves[curves.fit == i]
            lab = f"{rows[i]['law']}, k {rows[i]['k_mode']}"
            axes[0, j].plot(c.lp_disp - c.lp_disp.iloc[0], c.mu_model, lw=1, label=lab)
            axes[1, j].plot(c.lp_disp - c.lp_disp.iloc[0], c.residual, ".", ms=0.8)
        r0 = rows[idx[0]]
        axes[0, j].set_title(
            f"{r0['normal_stress']:.0f} MPa, {r0['velocities'][0]:.3g}→{r0['velocities'][1]:.3g} µm/s", fontsize=9
        )
        axes[1, j].set_xlabel("load-point displacement in window [µm]")
    axes[0, 0].set_ylabel("mu")
    axes[1, 0].set_ylabel("residual")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    out = ROOT / "reports" / "p655_rsf_fits.png"
    tmp = out.with_name(".p655_rsf_fits.tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(out)
    plt.close(fig)


def main():
    t0 = time.perf_counter()
    table = load()
    results = fit.fit_step_catalogue(
        table, PAIRS, laws=("aging", "slip"), stiffnesses=(K_LAB, None), two_states=True, source="p655"
    )
    rows = [_row(info, res) for info, res in results]
    for r in rows:
        print(
            {k: r[k] for k in ("normal_stress", "t_step", "law", "k_mode", "states", "success", "rms", "noise")},
            {k: (round(v["value"], 6), v["stderr"]) for k, v in r["params"].items()},
            flush=True,
        )
    (ROOT / "reports").mkdir(exist_ok=True)
    write_json(
        {"source": str(DATA.relative_to(ROOT)), "recipe": str(RECIPE.relative_to(ROOT)), "fits": rows},
        ROOT / "reports" / "p655_rsf_fits.json",
    )
    curves = curves_table(results)
    data.write(curves, ROOT / "reports" / "p655_rsf_fits_curves.parquet")
    figure(curves, rows)
    write_markdown(rows, time.perf_counter() - t0)


if __name__ == "__main__":
    main()
