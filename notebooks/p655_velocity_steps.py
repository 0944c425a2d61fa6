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
# # Real data: p655 velocity steps, RSF fits and the STZ model under the same loading
#
# A report on real data (not in the paper): the Penn State run p655 (data/p655/) reduced with its
# recipe, its velocity steps fitted with rate-and-state friction (stzlab.fitting), and the STZ model
# driven through the same load-point history.

# %%
from IPython.display import display

import stzlab
from stzlab import paper, plot
from stzlab.paper import reproduce

# %% tags=["parameters"]
quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)
figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)
preset = None  # None: 'paper-calibrated' when stzlab has it, else 'table1-r0x10'
data = None  # p655 record; None: data/p655/ in the repository
recipe = None  # reduction recipe; None: data/p655/p655_recipe.toml
max_windows = None  # velocity-step windows fitted; None: all (quick: 1)

# %%
status = paper.p655_report(preset=preset, data=data, recipe=recipe, quick=quick, max_windows=max_windows)
print(f"stzlab {stzlab.__version__}; STZ preset {paper.resolve_preset(preset)}")
for line in status["log"]:
    print(line)
display(status["fits"])

# %%
if status["windows"]:
    n = len(status["windows"])
    fig, axes = plot.subplots((n + 1) // 2, min(n, 2), width=6.0, height=4.0)
    for ax, w in zip(axes.flat, status["windows"]):
        plot.velocity_step_fit(w, ax=ax)
    plot.save_to(fig, figures_dir, "p655_velocity_steps")
    fig, axes = plot.subplots((n + 1) // 2, min(n, 2), width=6.0, height=2.8)
    for ax, w in zip(axes.flat, status["windows"]):
        plot.velocity_step_residuals(w, ax=ax)
    plot.save_to(fig, figures_dir, "p655_residuals")

# %%
all_fits = paper.p655_fit_table(data=data, recipe=recipe, quick=quick)
print(
    "every step, aging and slip laws, k fixed (1.6e-3 /µm) and fitted:"
    if all_fits is not None
    else "quick mode: the table of every law and stiffness is built in full mode only"
)
display(all_fits)

# %% [markdown]
# ## Claims
#
# Each row: the paper's claim, the stated value and our tolerance, the value measured in this run,
# and the verdict.

# %%
reproduce.show_claims(status["claims"], "p655 (real data)", status.get("values", {}))
