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
# # Figure 7: plastic shear rate γ̇ᵖˡ vs time, p = 8 MPa
#
# *Paper (Fig. 7)*: during the stick phase γ̇ᵖˡ does not go to 0; it is roughly an order of
# magnitude smaller than the imposed γ̇ = 10⁻² s⁻¹ (text: 'almost always less than an order of
# magnitude smaller'); during slip it is exceedingly large.

# %%
import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = None  # None: 'paper-calibrated' when stzlab has it, else 'table1-r0x10'
reference = "table1"  # Table 1 as printed, shown side by side
pressure = 8.0  # normal stress [MPa] (Fig. 7: 8 MPa)
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s]

# %%
cfg = paper.settings("single", quick, duration=duration)
preset = paper.resolve_preset(preset)
runs = {
    name: paper.stick_slip(name, [pressure], cfg["duration"], velocity, cfg["dt"], figure="fig7")[float(pressure)]
    for name in dict.fromkeys([reference, preset])
}
print(
    f"stzlab {stzlab.__version__}; presets: {', '.join(runs)} (calibrated preset that ran: {preset}); "
    f"p = {pressure:g} MPa; {cfg['duration']:g} s at {velocity:g} µm/s; output every {cfg['dt']:g} s"
)
print(paper.describe_ingredients(runs))

# %%
fig, axes = plot.subplots(1, len(runs), width=6.0, height=4.0)
for ax, (name, r) in zip(axes[0], runs.items()):
    plot.plastic_rate_time(r, ax=ax, title=f"Fig. 7: plastic shear rate, {name}")
    ax.axhline(
        10 * r.imposed_rate,
        color="0.5",
        ls="-.",
        lw=1,
        label=f"{paper.STATED['slip_rate_ratio']:g} × imposed rate (slip claim)",
    )
    ax.legend(fontsize=8, loc="lower right")
plot.save_to(fig, figures_dir, "fig7_plastic_rate")

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict. Stick phase = from the end of an event to the next onset (model-native events,
# after the first event).

# %%
claims = paper.plastic_rate_claims("7", runs[preset])
if reference != preset:
    claims += paper.plastic_rate_claims("7", runs[reference], counts=False)
stats = paper.plastic_rate_stats(runs[preset])
reproduce.show_claims(claims, f"Fig. 7 ({preset}; {reference} rows are information)", stats)
