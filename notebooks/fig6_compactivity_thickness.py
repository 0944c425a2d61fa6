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
# # Figure 6: compactivity χ and layer thickness h vs time, p = 4, 6, 8 MPa
#
# *Paper (Fig. 6, eq. 18)*: χ increases during the stick phase and drops abruptly at slip; the
# extent of the increase is roughly independent of p; with h = h0 + h1 χ (h0 = 4.79 mm, h1 = 1 mm)
# the thickness drops by roughly 12 µm per event. The model has no grain loss, so h needs no
# detrending.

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
pressures = None  # normal stresses [MPa]; None: the scene's (4, 6, 8; quick: 4, 8)
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s] (Section 4: 5 µm/s, shear rate 1e-2 1/s)

# %%
cfg = paper.settings("compactivity", quick, pressures=pressures, duration=duration)
preset = paper.resolve_preset(preset)
runs = {
    name: paper.stick_slip(name, cfg["pressures"], cfg["duration"], velocity, cfg["dt"], figure="fig6")
    for name in dict.fromkeys([reference, preset])
}
print(
    f"stzlab {stzlab.__version__}; presets: {', '.join(runs)} (calibrated preset that ran: {preset}); "
    f"p = {cfg['pressures']} MPa; {cfg['duration']:g} s at {velocity:g} µm/s; output every {cfg['dt']:g} s"
)
print(paper.describe_ingredients(runs))
print("event catalogue:", catalogue_meta(next(iter(runs[preset].values())).catalogue).source)

# %%
fig, axes = plot.subplots(2, len(runs), width=6.0, height=3.4)
for j, (name, r) in enumerate(runs.items()):
    plot.compactivity_time(r, ax=axes[0][j], title=f"Fig. 6: compactivity vs time, {name}")
    plot.thickness_time(r, ax=axes[1][j], title=f"Fig. 6: layer thickness (eq. 18), {name}")
plot.save_to(fig, figures_dir, "fig6_compactivity_thickness")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Stated tolerances (docs/reproduce.md): ≈ 12 µm read as 9–15 µm; 'roughly
# independent' as a spread (max − min)/mean of Δχ below 0.2.

# %%
claims = paper.compactivity_claims("6", runs[preset])
if reference != preset:
    claims += paper.compactivity_claims("6", runs[reference], counts=False)
values = {f"thickness_drop_{p:g}MPa": paper.late_stats(r)["thickness_drop"] for p, r in runs[preset].items()}
values.update({f"chi_drop_{p:g}MPa": paper.late_stats(r)["chi_drop"] for p, r in runs[preset].items()})
reproduce.show_claims(claims, f"Fig. 6 ({preset}; {reference} rows are information)", values)
