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
# # Figure 4: shear stress / normal stress vs time, p = 2–8 MPa
#
# *Paper (Fig. 4 and Section 4)*: stick-slip at p = 4–8 MPa with recurrence time 10–20 s at γ̇ =
# 10⁻² s⁻¹; at p = 2 MPa and below the layer slides steadily; the stick-phase slope lies below the
# initial loading slope (aseismic slip). Table 1 as printed is run next to the calibrated preset
# (docs/model.md §9: as printed it slides stably).

# %%
import stzlab
from stzlab import paper, plot
from stzlab.events.catalogue import catalogue_meta
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = None  # None: 'paper-calibrated' when stzlab has it, else 'table1-r0x10'
reference = "table1"  # Table 1 as printed, shown side by side
pressures = None  # normal stresses [MPa]; None: the scene's (2, 4, 6, 8; quick: 2, 4, 8)
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s] (Section 4: 5 µm/s, shear rate 1e-2 1/s)

# %%
cfg = paper.settings("stick_slip", quick, pressures=pressures, duration=duration)
preset = paper.resolve_preset(preset)
runs = {
    name: paper.stick_slip(name, cfg["pressures"], cfg["duration"], velocity, cfg["dt"], figure="fig4")
    for name in dict.fromkeys([reference, preset])
}
print(
    f"stzlab {stzlab.__version__}; presets: {', '.join(runs)} (calibrated preset that ran: {preset}); "
    f"p = {cfg['pressures']} MPa; {cfg['duration']:g} s at {velocity:g} µm/s; output every {cfg['dt']:g} s"
)
print(paper.describe_ingredients(runs))
print("event catalogue:", catalogue_meta(next(iter(runs[preset].values())).catalogue).source)

# %%
fig, axes = plot.subplots(1, len(runs), width=6.0, height=4.0)
for ax, (name, r) in zip(axes[0], runs.items()):
    plot.friction_time(r, ax=ax, title=f"Fig. 4: s/p vs time, {name}")
plot.save_to(fig, figures_dir, "fig4_stress_time")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# its role and the verdict. A row is a *target* when the preset was calibrated on it (shown, not
# counted) and a *prediction* otherwise; the verdict counts the calibrated preset's predictions.
# The Table 1 rows show the printed parameters' behaviour.

# %%
claims = paper.stick_slip_claims("4", runs[preset])
if reference != preset:
    claims += paper.stick_slip_claims("4", runs[reference], counts=False)
values = {f"recurrence_{p:g}MPa": paper.late_stats(r)["recurrence"] for p, r in runs[preset].items()}
values.update({f"events_{p:g}MPa": paper.late_stats(r)["n_late"] for p, r in runs[preset].items()})
claims += paper.calibration_claims("4", preset)  # information: the calibration's claims, roles and distances
reproduce.show_claims(claims, f"Fig. 4 ({preset}; {reference} rows are information)", values)
