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
experiments = None  # experiment record path or list of paths (stzlab.data.read formats); None: stated band
recipe = None  # optional stzlab.data.reduce recipe (.toml) applied to every experiment

# %%
cfg = paper.settings("recurrence", quick, pressures=pressures, duration=duration)
preset = paper.resolve_preset(preset)
runs = paper.stick_slip(preset, cfg["pressures"], cfg["duration"], velocity, cfg["dt"], figure="fig8")
points = paper.recurrence_points(runs)
exps = {}
for path in paper.as_paths(experiments):
    table = paper.read_experiment(path, recipe)
    exps[f"experiment {pathlib.Path(path).name}"] = paper.experiment_recurrence(table, paper.experiment_catalogue(table)[0])
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {cfg['pressures']} MPa; {cfg['duration']:g} s at {velocity:g} µm/s")
print(paper.describe_ingredients(runs))
print("experiments:", list(exps) or "none given: stated range shown as a band, not data")

# %%
fig, axes = plot.subplots(1, 1, width=6.4, height=4.4)
plot.recurrence_pressure(points, ax=axes[0][0], experiments=exps,
                         band=None if exps else paper.STATED["recurrence"])
plot.save_to(fig, figures_dir, "fig8_recurrence_pressure")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Recurrence: interval between consecutive onsets, for events after the first.

# %%
claims = [*paper.recurrence_claim("8", preset, dict(zip(points.normal_stress, points["mean"]))),
          paper.recurrence_slope_claim("8", preset, points)]
for label, e in exps.items():
    for p, g in e.groupby("normal_stress"):
        m = points[points.normal_stress == p]
        if len(m):
            rel = abs(m["mean"].iloc[0] - g.recurrence.mean()) / g.recurrence.mean()
            claims.append(paper.Claim("8", f"{preset} vs {label}", f"model recurrence agrees at {p:g} MPa",
                                       "within 25 %", f"model {m['mean'].iloc[0]:.3g} s, experiment "
                                       f"{g.recurrence.mean():.3g} s", paper.verdict(rel <= 0.25)))
reproduce.show_claims(claims, "Fig. 8", {f"recurrence_{p:g}MPa": v for p, v in zip(points.normal_stress, points["mean"])})
