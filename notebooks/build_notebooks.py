"""Write the figure notebooks (outputs stripped) from the cell texts below.

Run ``python3 notebooks/build_notebooks.py`` after editing; the notebooks stay thin and
consistent: a title, a parameters cell (tag ``parameters``, overridden by ``stzlab
reproduce``), calls into stzlab.paper / stzlab.plot, and the claim table
(stzlab.reproduce.show_claims) whose numbers are computed in the run.
"""

import pathlib

import nbformat

HERE = pathlib.Path(__file__).resolve().parent
IMPORTS = "from stzlab import paper as scenes, plot\nfrom stzlab.paper import reproduce\nimport stzlab"
COMMON_PARAMS = ("quick = False  # True: short runs, fewer pressures (CI; set by `stzlab reproduce --quick`)\n"
                 "figures_dir = None  # directory for the PNG figures (set by `stzlab reproduce`)\n")
PRESET_PARAM = ("preset = None  # None: 'paper-calibrated' when stzlab has it, else 'table1-r0x10'\n")

NOTEBOOKS = {}


def notebook(name, title, claim, params, cells, closing):
    NOTEBOOKS[name] = (title, claim, params, cells, closing)


STICK_SLIP_RUNS = """cfg = scenes.settings({scene!r}, quick, pressures=pressures, duration=duration)
preset = scenes.resolve_preset(preset)
runs = {{name: scenes.stick_slip(name, cfg["pressures"], cfg["duration"], velocity, cfg["dt"])
        for name in dict.fromkeys([reference, preset])}}
print(f"stzlab {{stzlab.__version__}}; presets: {{', '.join(runs)}} (calibrated preset that ran: {{preset}}); "
      f"p = {{cfg['pressures']}} MPa; {{cfg['duration']:g}} s at {{velocity:g}} µm/s; output every {{cfg['dt']:g}} s")
print("event catalogue:", next(iter(runs[preset].values())).catalogue.attrs["source"])"""

STICK_SLIP_PARAMS = PRESET_PARAM + """reference = "table1"  # Table 1 as printed, shown side by side
pressures = None  # normal stresses [MPa]; None: the scene's ({pressures})
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s] (Section 4: 5 µm/s, gdot = 1e-2 1/s)
"""

notebook(
    "fig4_stick_slip_stress",
    "Figure 4: shear stress / normal stress vs time, p = 2–8 MPa",
    "*Paper (Fig. 4 and Section 4)*: stick-slip at p = 4–8 MPa with recurrence time 10–20 s at "
    "γ̇ = 10⁻² s⁻¹; at p = 2 MPa and below the layer slides steadily; the stick-phase slope lies "
    "below the initial loading slope (aseismic slip). Table 1 as printed is run next to the calibrated "
    "preset (docs/model.md §9: as printed it slides stably).",
    STICK_SLIP_PARAMS.format(pressures="2, 4, 6, 8; quick: 2, 4, 8"),
    [STICK_SLIP_RUNS.format(scene="stick_slip"),
     """fig, axes = plot.subplots(1, len(runs), width=6.0, height=4.0)
for ax, (name, r) in zip(axes[0], runs.items()):
    plot.friction_time(r, ax=ax, title=f"Fig. 4: s/p vs time, {name}")
plot.save_to(fig, figures_dir, "fig4_stress_time")""",
     """claims = scenes.stick_slip_claims("4", runs[preset])
if reference != preset:
    claims += scenes.stick_slip_claims("4", runs[reference], counts=False)
values = {f"recurrence_{p:g}MPa": scenes.late_stats(r)["recurrence"] for p, r in runs[preset].items()}
values.update({f"events_{p:g}MPa": scenes.late_stats(r)["n_late"] for p, r in runs[preset].items()})
claims += scenes.calibration_claims("4", preset)  # information: the calibration's targets for this preset
reproduce.show_claims(claims, f"Fig. 4 ({preset}; {reference} rows are information)", values)"""],
    "The verdict counts the calibrated preset's rows; the Table 1 rows show the printed parameters' behaviour.",
)

notebook(
    "fig6_compactivity_thickness",
    "Figure 6: compactivity χ and layer thickness h vs time, p = 4, 6, 8 MPa",
    "*Paper (Fig. 6, eq. 18)*: χ increases during the stick phase and drops abruptly at slip; the extent "
    "of the increase is roughly independent of p; with h = h0 + h1 χ (h0 = 4.79 mm, h1 = 1 mm) the "
    "thickness drops by roughly 12 µm per event. The model has no grain loss, so h needs no detrending.",
    STICK_SLIP_PARAMS.format(pressures="4, 6, 8; quick: 4, 8"),
    [STICK_SLIP_RUNS.format(scene="compactivity"),
     """fig, axes = plot.subplots(2, len(runs), width=6.0, height=3.4)
for j, (name, r) in enumerate(runs.items()):
    plot.compactivity_time(r, ax=axes[0][j], title=f"Fig. 6: compactivity vs time, {name}")
    plot.thickness_time(r, ax=axes[1][j], title=f"Fig. 6: layer thickness (eq. 18), {name}")
plot.save_to(fig, figures_dir, "fig6_compactivity_thickness")""",
     """claims = scenes.compactivity_claims("6", runs[preset])
if reference != preset:
    claims += scenes.compactivity_claims("6", runs[reference], counts=False)
values = {f"thickness_drop_{p:g}MPa": scenes.late_stats(r)["thickness_drop"] for p, r in runs[preset].items()}
values.update({f"chi_drop_{p:g}MPa": scenes.late_stats(r)["chi_drop"] for p, r in runs[preset].items()})
reproduce.show_claims(claims, f"Fig. 6 ({preset}; {reference} rows are information)", values)"""],
    "Stated tolerances (docs/reproduce.md): ≈ 12 µm read as 9–15 µm; 'roughly independent' as a spread "
    "(max − min)/mean of Δχ below 0.2.",
)

notebook(
    "fig7_plastic_rate",
    "Figure 7: plastic shear rate γ̇ᵖˡ vs time, p = 8 MPa",
    "*Paper (Fig. 7)*: during the stick phase γ̇ᵖˡ does not go to 0; it is roughly an order of magnitude "
    "smaller than the imposed γ̇ = 10⁻² s⁻¹ (text: 'almost always less than an order of magnitude "
    "smaller'); during slip it is exceedingly large.",
    PRESET_PARAM + """reference = "table1"  # Table 1 as printed, shown side by side
pressure = 8.0  # normal stress [MPa] (Fig. 7: 8 MPa)
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s]
""",
    ["""cfg = scenes.settings("single", quick, duration=duration)
preset = scenes.resolve_preset(preset)
runs = {name: scenes.stick_slip(name, [pressure], cfg["duration"], velocity, cfg["dt"])[float(pressure)]
        for name in dict.fromkeys([reference, preset])}
print(f"stzlab {stzlab.__version__}; presets: {', '.join(runs)} (calibrated preset that ran: {preset}); "
      f"p = {pressure:g} MPa; {cfg['duration']:g} s at {velocity:g} µm/s; output every {cfg['dt']:g} s")""",
     """fig, axes = plot.subplots(1, len(runs), width=6.0, height=4.0)
for ax, (name, r) in zip(axes[0], runs.items()):
    plot.plastic_rate_time(r, ax=ax, title=f"Fig. 7: plastic shear rate, {name}")
plot.save_to(fig, figures_dir, "fig7_plastic_rate")""",
     """claims = scenes.plastic_rate_claims("7", runs[preset])
if reference != preset:
    claims += scenes.plastic_rate_claims("7", runs[reference], counts=False)
stats = scenes.plastic_rate_stats(runs[preset])
reproduce.show_claims(claims, f"Fig. 7 ({preset}; {reference} rows are information)", stats)"""],
    "Stick phase = from the end of an event to the next onset (model-native events, after the first event).",
)

notebook(
    "fig5_model_vs_experiment",
    "Figure 5: shear stress vs time at p = 8 MPa, model vs experiment",
    "*Paper (Fig. 5)*: reasonable, imperfect agreement between the glass-bead experiment (crosses, shifted "
    "in time) and the model at p = 8 MPa. No glass-bead record could be bundled under a licence that allows "
    "it: set `experiment` to a file `stzlab.data.read` accepts to overlay it. Without one, the paper's "
    "**stated** experimental values (recurrence 10–20 s, thickness drop ≈ 12 µm) are drawn as labelled "
    "bands — they are stated values, not data.",
    PRESET_PARAM + """pressure = 8.0  # normal stress [MPa]
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s]
experiment = None  # path of an experiment record (any format stzlab.data.read accepts); None: stated bands
recipe = None  # optional stzlab.data.reduce recipe (.toml) for the experiment
""",
    ["""import pathlib

cfg = scenes.settings("single", quick, duration=duration)
preset = scenes.resolve_preset(preset)
run = scenes.stick_slip(preset, [pressure], cfg["duration"], velocity, cfg["dt"])[float(pressure)]
exp = exp_cat = None
shift = 0.0
if experiment is not None:
    exp = scenes.read_experiment(experiment, recipe)
    exp_cat, _ = scenes.experiment_catalogue(exp)
    shift = scenes.align_time(run.catalogue, exp_cat)
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {pressure:g} MPa; {cfg['duration']:g} s at {velocity:g} µm/s")
print("experiment:", experiment or "none given: stated values shown as bands, not data")""",
     """lc = scenes.late(run.catalogue)
fig, axes = plot.subplots(1, 3, width=4.6, height=3.8)
plot.shear_stress_time(run, ax=axes[0][0], experiment=exp, shift=shift,
                       exp_label=f"experiment {pathlib.Path(experiment).name}" if experiment else "")
plot.event_values(lc.recurrence.to_numpy(), ax=axes[0][1], ylabel="recurrence interval [s]",
                  title="Fig. 5: recurrence per event", band=scenes.STATED["recurrence"],
                  band_label="paper's stated experiments: 10–20 s (not data)", label=f"model ({preset})")
plot.event_values(lc.thickness_drop.to_numpy(), ax=axes[0][2], ylabel="thickness drop [µm]",
                  title="Fig. 5: thickness drop per event", band=scenes.STATED["thickness_drop"],
                  band_label="paper's stated ≈ 12 µm (±25 %, not data)", label=f"model ({preset})")
if exp_cat is not None:
    le = scenes.late(exp_cat)
    name = pathlib.Path(experiment).name
    plot.event_values(le.recurrence.to_numpy(), ax=axes[0][1], label=f"experiment {name}", marker="x", color="k")
    plot.event_values(le.thickness_drop.to_numpy(), ax=axes[0][2], label=f"experiment {name}", marker="x", color="k")
plot.save_to(fig, figures_dir, "fig5_model_vs_experiment")""",
     """st = scenes.late_stats(run)
claims = [scenes.recurrence_claim("5", preset, {pressure: st["recurrence"]}),
          scenes.thickness_claim("5", preset, {pressure: st["thickness_drop"]})]
if exp_cat is not None:
    claims += scenes.experiment_claims("5", run, exp_cat, str(experiment))
reproduce.show_claims(claims, "Fig. 5", {"recurrence": st["recurrence"], "stress_drop": st["stress_drop"],
                                          "thickness_drop": st["thickness_drop"]})"""],
    "Alignment: the experiment is shifted so that its second detected event starts with the model's second.",
)

notebook(
    "fig8_recurrence_vs_pressure",
    "Figure 8: recurrence interval vs normal stress, p = 4–8 MPa",
    "*Paper (Fig. 8)*: model recurrence intervals (red squares, filled = mean, shifted right by 0.2 MPa) "
    "agree best with three glass-bead runs at p = 8 MPa and reasonably down to 4 MPa. Without experiment "
    "files the paper's **stated** range (10–20 s) is drawn as a band — a stated value, not data.",
    PRESET_PARAM + """pressures = None  # MPa; None: 4, 5, 6, 7, 8 (quick: 4, 8)
duration = None  # s; None: 200 s (quick: 100 s)
velocity = 5.0  # load-point velocity [µm/s]
experiments = None  # experiment record path or list of paths (stzlab.data.read formats); None: stated band
recipe = None  # optional stzlab.data.reduce recipe (.toml) applied to every experiment
""",
    ["""import pathlib

cfg = scenes.settings("recurrence", quick, pressures=pressures, duration=duration)
preset = scenes.resolve_preset(preset)
runs = scenes.stick_slip(preset, cfg["pressures"], cfg["duration"], velocity, cfg["dt"])
points = scenes.recurrence_points(runs)
exps = {}
for path in scenes.as_paths(experiments):
    table = scenes.read_experiment(path, recipe)
    exps[f"experiment {pathlib.Path(path).name}"] = scenes.experiment_recurrence(table, scenes.experiment_catalogue(table)[0])
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {cfg['pressures']} MPa; {cfg['duration']:g} s at {velocity:g} µm/s")
print("experiments:", list(exps) or "none given: stated range shown as a band, not data")""",
     """fig, axes = plot.subplots(1, 1, width=6.4, height=4.4)
plot.recurrence_pressure(points, ax=axes[0][0], experiments=exps,
                         band=None if exps else scenes.STATED["recurrence"])
plot.save_to(fig, figures_dir, "fig8_recurrence_pressure")""",
     """claims = [scenes.recurrence_claim("8", preset, dict(zip(points.normal_stress, points["mean"]))),
          scenes.recurrence_slope_claim("8", preset, points)]
for label, e in exps.items():
    for p, g in e.groupby("normal_stress"):
        m = points[points.normal_stress == p]
        if len(m):
            rel = abs(m["mean"].iloc[0] - g.recurrence.mean()) / g.recurrence.mean()
            claims.append(scenes.Claim("8", f"{preset} vs {label}", f"model recurrence agrees at {p:g} MPa",
                                       "within 25 %", f"model {m['mean'].iloc[0]:.3g} s, experiment "
                                       f"{g.recurrence.mean():.3g} s", scenes.verdict(rel <= 0.25)))
reproduce.show_claims(claims, "Fig. 8", {f"recurrence_{p:g}MPa": v for p, v in zip(points.normal_stress, points["mean"])})"""],
    "Recurrence: interval between consecutive onsets, for events after the first.",
)

notebook(
    "fig2_velocity_step",
    "Figure 2: velocity step, s/p vs accumulated shear strain",
    "*Paper (Fig. 2)*: outside the stick-slip regime, a velocity step produces an abrupt change of s/p "
    "followed by a gradual approach to the new steady state, as in rate-and-state friction; A, B and L "
    "(eqs 11–13) are annotated. The paper does not list the parameters; we use **Table 1 as printed** at "
    "8 MPa, because it slides stably at 2–8 MPa (docs/model.md §9), i.e. it is outside the stick-slip regime.",
    """preset = "table1"  # stable sliding (docs/model.md §9): outside the stick-slip regime
pressure = None  # normal stress [MPa]; None: 8 MPa
velocities = None  # load-point velocities [µm/s]; None: 5, 50, 5
durations = None  # s per velocity; None: 200, 60, 200 (quick: 100, 30, 100)
""",
    ["""cfg = scenes.settings("velocity_step", quick, velocities=velocities, durations=durations)
p = pressure or cfg["pressures"][0]
run = scenes.velocity_step(preset, p, cfg["velocities"], cfg["durations"], cfg["dt"])
steps = scenes.velocity_step_measures(run, cfg["velocities"], cfg["durations"])
mapping = scenes.rsf_mapping(run, cfg["velocities"][0])
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {p:g} MPa; velocities {cfg['velocities']} µm/s for {cfg['durations']} s")
print("STZ->RSF mapping:", mapping if mapping else "stzlab.model.mapping not installed in this version")
steps""",
     """strain = scenes.shear_strain(run)
note = None
if mapping:
    note = (f"STZ→RSF at {cfg['velocities'][0]:g} µm/s (eqs 11-13):\\nA/p = {mapping['A']:.3g}\\n"
            f"B/p = {mapping['B']:.3g}\\nL/h = {mapping['L']:.3g} (strain)")
changes = {f"v → {v:g} µm/s": scenes.shear_strain(run)[run.table.time.searchsorted(t)]
           for v, t in zip(cfg["velocities"][1:], steps.t_step)}
levels = {f"steady state at {v:g} µm/s": m for v, m in
          dict(zip(list(steps.v_before) + list(steps.v_after), list(steps.mu_ss_before) + list(steps.mu_ss_after))).items()}
fig, axes = plot.subplots(1, 1, width=7.5, height=4.4)
ax = plot.friction_strain(strain, run.table.mu, ax=axes[0][0], label=f"STZ model ({preset}, {p:g} MPa)",
                          title="Fig. 2: velocity step", note=note, marks=changes, levels=levels)
ax.set_ylim(run.table.mu[strain > 0.5].min() - 0.005, run.table.mu[strain > 0.5].max() + 0.005)
plot.save_to(fig, figures_dir, "fig2_velocity_step")""",
     """claims = scenes.velocity_step_claims("2", run, steps, mapping)
reproduce.show_claims(claims, "Fig. 2", {"direct_effect": steps.mu_direct.iloc[0] - steps.mu_before.iloc[0],
                                          "mu_end": steps.mu_end.iloc[0]})"""],
    "mu_ss: algebraic steady state (stzlab.model.steady) at the new velocity.",
)

notebook(
    "fig3_slide_hold_slide",
    "Figure 3: slide-hold-slide, s/p vs accumulated shear strain",
    "*Paper (Fig. 3)*: outside the stick-slip regime, a slide-hold-slide test shows a peak in s/p on "
    "re-sliding after each hold, in qualitative agreement with sheared granular layers and rate-and-state "
    "friction. We use **Table 1 as printed** at 8 MPa (stable sliding, docs/model.md §9).",
    """preset = "table1"  # stable sliding (docs/model.md §9)
pressure = None  # normal stress [MPa]; None: 8 MPa
holds = None  # hold times [s]; None: 3, 10, 30, 100 (quick: 3, 30)
slide = None  # slide duration before and after each hold [s]; None: 150 (quick: 120)
velocity = 5.0  # load-point velocity while sliding [µm/s]
""",
    ["""cfg = scenes.settings("slide_hold_slide", quick, holds=holds, slide=slide)
p = pressure or cfg["pressures"][0]
run = scenes.slide_hold(preset, p, cfg["holds"], cfg["slide"], velocity, cfg["dt"])
heal = scenes.healing(run, cfg["holds"], cfg["slide"])
print(f"stzlab {stzlab.__version__}; preset {preset}; p = {p:g} MPa; holds {cfg['holds']} s, slides {cfg['slide']:g} s at {velocity:g} µm/s")
heal""",
     """strain = scenes.shear_strain(run)
fig, axes = plot.subplots(1, 1, width=7.0, height=4.2)
ax = plot.friction_strain(strain, run.table.mu, ax=axes[0][0], label=f"STZ model ({preset}, {p:g} MPa)",
                          title="Fig. 3: slide-hold-slide",
                          marks={f"hold {h:g} s": x for h, x in zip(heal.hold, heal.strain_at_hold)})
ax.set_ylim(run.table.mu[strain > 0.5].min() - 0.01, run.table.mu[strain > 0.5].max() + 0.01)
plot.save_to(fig, figures_dir, "fig3_slide_hold_slide")""",
     """claims = scenes.slide_hold_claims("3", run, heal)
reproduce.show_claims(claims, "Fig. 3", {f"healing_{h:g}s": v for h, v in zip(heal.hold, heal.healing)})"""],
    "Healing Δμ: peak friction on re-sliding minus the friction before the hold.",
)

notebook(
    "p655_velocity_steps",
    "Real data: p655 velocity steps, RSF fits and the STZ model under the same loading",
    "A report on real data (not in the paper): the Penn State run p655 (data/p655/) reduced with its recipe, "
    "its velocity steps fitted with rate-and-state friction (stzlab.fit), and the STZ model driven through "
    "the same load-point history. Parts of this need stzlab.data, stzlab.data.reduce and stzlab.fit; when a part "
    "is not installed in this version the notebook says so and reports it as not tested.",
    PRESET_PARAM + """data = None  # p655 record; None: data/p655/ in the repository
recipe = None  # reduction recipe; None: data/p655/p655_recipe.toml
max_windows = None  # velocity-step windows fitted; None: all (quick: 1)
""",
    ["""status = scenes.p655_report(preset=preset, data=data, recipe=recipe, quick=quick, max_windows=max_windows)
print(f"stzlab {stzlab.__version__}; STZ preset {scenes.resolve_preset(preset)}")
for line in status["log"]:
    print(line)
status["fits"]""",
     """if status["windows"]:
    n = len(status["windows"])
    fig, axes = plot.subplots((n + 1) // 2, min(n, 2), width=6.0, height=4.0)
    for ax, w in zip(axes.flat, status["windows"]):
        plot.velocity_step_fit(w, ax=ax)
    plot.save_to(fig, figures_dir, "p655_velocity_steps")
    fig, axes = plot.subplots((n + 1) // 2, min(n, 2), width=6.0, height=2.8)
    for ax, w in zip(axes.flat, status["windows"]):
        plot.velocity_step_residuals(w, ax=ax)
    plot.save_to(fig, figures_dir, "p655_residuals")""",
     """all_fits = scenes.p655_fit_table(data=data, recipe=recipe, quick=quick)
print("every step, aging and slip laws, k fixed (1.6e-3 /µm) and fitted:" if all_fits is not None
      else "quick mode: the table of every law and stiffness is built in full mode only")
all_fits""",
     """reproduce.show_claims(status["claims"], "p655 (real data)", status.get("values", {}))"""],
    "",
)


def build(name, title, claim, params, cells, closing):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    md = [nbformat.v4.new_markdown_cell(f"# {title}\n\n{claim}")]
    par = nbformat.v4.new_code_cell(COMMON_PARAMS + params, metadata={"tags": ["parameters"]})
    code = [nbformat.v4.new_code_cell(IMPORTS)] + [nbformat.v4.new_code_cell(c) for c in cells]
    tail = ["## Claims\n\nEach row: the paper's claim, the stated value and our tolerance, the value measured in "
            "this run, and the verdict. " + closing]
    nb.cells = md + [par] + code[:-1] + [nbformat.v4.new_markdown_cell(t) for t in tail] + code[-1:]
    for i, cell in enumerate(nb.cells):  # stable ids: regenerating gives the same file
        cell.id = f"{name.split('_')[0]}-{i}"
    return nb


def main():
    for name, spec in NOTEBOOKS.items():
        nbformat.write(build(name, *spec), str(HERE / f"{name}.ipynb"))
        print(f"wrote notebooks/{name}.ipynb")


if __name__ == "__main__":
    main()
