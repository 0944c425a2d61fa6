# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags
#     notebook_metadata_filter: kernelspec
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Figure 8: recurrence interval vs normal stress, p = 4–8 MPa
#
# *Paper (Fig. 8)*: model recurrence intervals (red squares, filled = mean, shifted right by 0.2
# MPa) agree best with three glass-bead runs at p = 8 MPa and reasonably down to 4 MPa. Without
# experiment files the paper's **stated** range (10–20 s) is drawn as a band — a stated value, not
# data.

# %%
import pathlib

import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = None  # None: 'paper-calibrated' when stzlab has it, else 'table1-r0x10'
pressures = None  # MPa; None: 4, 5, 6, 7, 8 (quick: 4, 8)
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s]
velocities = None  # load-point velocities [µm/s] of the 1/v check at 8 MPa; None: 4, 5, 5.81 (the record's), 6.5
experiments = None  # experiment record path or list of paths (stzlab.data.read formats); None: stated band
recipe = None  # optional stzlab.data.reduce recipe (.toml) applied to every experiment

# %%
cfg = paper.settings("recurrence", quick, pressures=pressures, duration=duration)
preset = paper.resolve_preset(preset)
runs = paper.stick_slip(preset, cfg["pressures"], cfg["duration"], velocity, cfg["dt"], figure="fig8")
points = paper.recurrence_points(runs)
record = paper.record_bands()  # PSU glass-bead record at 8 MPa: catalogued values (data/paper_claims.toml)
rec_lo, rec_hi, v_record = record["recurrence"]
velocities = velocities or [4.0, 5.0, v_record, 6.5]
by_v = {
    float(v): paper.late_stats(paper.stick_slip(preset, [8.0], cfg["duration"], v, cfg["dt"])[8.0])["recurrence"]
    for v in velocities
}  # full model, as the calibration runs it
exps = {}
for path in paper.as_paths(experiments):
    table = paper.read_experiment(path, recipe)
    exps[f"experiment {pathlib.Path(path).name}"] = paper.experiment_recurrence(
        table, paper.experiment_catalogue(table)[0]
    )
print(
    f"stzlab {stzlab.__version__}; preset {preset}; p = {cfg['pressures']} MPa; {cfg['duration']:g} s at {velocity:g} µm/s"
)
print(paper.describe_ingredients(runs))
print("experiments:", list(exps) or "none given: stated range shown as a band, not data")

# %%
fig, axes = plot.subplots(1, 2, width=6.0, height=4.4)
ax = plot.recurrence_pressure(
    points, ax=axes[0][0], experiments=exps, band=None if exps else paper.STATED["recurrence"]
)
ax.errorbar(
    [8.0],
    [(rec_lo + rec_hi) / 2],
    yerr=[[(rec_hi - rec_lo) / 2]],
    fmt="D",
    color="k",
    capsize=3,
    label=f"PSU record, 8 MPa, {v_record:g} µm/s (catalogued)",
)
ax.legend(fontsize=8, loc="best")
ax2 = axes[0][1]
vs = sorted(by_v)
ax2.plot(vs, [by_v[v] for v in vs], "s-", color="tab:red", label=f"model ({preset}), 8 MPa")
ref = by_v.get(5.0, next(iter(by_v.values())))
ax2.plot(vs, [ref * 5.0 / v for v in vs], "--", color="0.4", label="1/v through the 5 µm/s run")
ax2.errorbar(
    [v_record],
    [(rec_lo + rec_hi) / 2],
    yerr=[[(rec_hi - rec_lo) / 2]],
    fmt="D",
    color="k",
    capsize=3,
    label="PSU record (catalogued)",
)
ax2.set_xlabel("load-point velocity v [µm/s]")
ax2.set_ylabel("recurrence interval [s]")
ax2.set_title("recurrence vs velocity at 8 MPa")
ax2.legend(fontsize=8)
plot.save_to(fig, figures_dir, "fig8_recurrence_pressure")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Recurrence: interval between consecutive onsets, for events after the first.

# %%
claims = [
    *paper.recurrence_claim("8", preset, dict(zip(points.normal_stress, points["mean"]))),
    paper.recurrence_slope_claim("8", preset, points),
    paper.velocity_dependence_claim("8", preset, by_v),
]
for label, e in exps.items():
    for p, g in e.groupby("normal_stress"):
        m = points[points.normal_stress == p]
        if len(m):
            rel = abs(m["mean"].iloc[0] - g.recurrence.mean()) / g.recurrence.mean()
            claims.append(
                paper.Claim(
                    "8",
                    f"{preset} vs {label}",
                    f"model recurrence agrees at {p:g} MPa",
                    "within 25 %",
                    f"model {m['mean'].iloc[0]:.3g} s, experiment {g.recurrence.mean():.3g} s",
                    paper.verdict(rel <= 0.25),
                )
            )
values = {f"recurrence_{p:g}MPa": v for p, v in zip(points.normal_stress, points["mean"])}
values.update({f"recurrence_8MPa_{v:g}um_s": r for v, r in by_v.items()})
reproduce.show_claims(claims, "Fig. 8", values)
