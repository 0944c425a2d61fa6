"""The paper's scenes (Lieou et al. 2017, Figures 2-8) and the p655 real-data report.

``protocols`` (loading and runs), ``measures`` (numbers measured on runs and
experiments), ``claims`` (the paper's statements and verdicts), ``p655`` (the real-data
report) and ``reproduce`` (executes the figure notebooks). The notebooks call the names
re-exported here, one call per result: ``from stzlab import paper``.
"""

from .claims import (FAIL, PASS, PREDICTION, RECORD_GROUP, STATED, TARGET, UNTESTED, Claim,  # noqa: F401
                     calibration_claims, claims_frame, compactivity_claims, experiment_claims, figure_verdict,
                     plastic_rate_claims, rate_note, recurrence_claim, record_bands, record_claims,
                     recurrence_slope_claim, stick_slip_claims, thickness_claim, velocity_dependence_claim, verdict)
from .transient_claims import HEALING_RESOLUTION, slide_hold_claims, velocity_step_claims  # noqa: F401
from .measures import (align_time, catalogue, experiment_catalogue, experiment_recurrence, healing,  # noqa: F401
                       healing_rate, late_stats, loading_slopes, plastic_rate_stats, recurrence_points, rsf_mapping,
                       shear_strain, steady_friction, step_transient, velocity_step_measures)
from ..events.stats import late, stick_mask  # noqa: F401  (the notebooks' names)
from .ingredients import (INGREDIENTS, MINIMAL, TOLERANCE, IngredientChoice,  # noqa: F401
                          describe as describe_ingredients, scene_overrides)
from .p655 import P655_PAIRS, P655_STIFFNESS, p655_fit_table, p655_report  # noqa: F401
from .protocols import (AS_PRINTED, CALIBRATED, FALLBACK, SETTINGS, VELOCITY, Run, as_paths, choose_ingredients,  # noqa: F401
                        default_preset, read_experiment, repository_path, resolve_preset, settings, simulate_run,
                        slide_hold, steady_start, stick_slip, velocity_step, with_ingredients)
