"""The paper's scenes (Lieou et al. 2017, Figures 2-8) and the p655 real-data report.

``protocols`` (loading and runs), ``measures`` (numbers measured on runs and
experiments), ``claims`` (the paper's statements and verdicts), ``scene_claims`` and
``lab_claims`` (the claim tables), ``p655`` (the real-data report) and ``reproduce``
(executes the figure notebooks). The notebooks call the names re-exported here, one call
per result: ``from stzlab import paper``.
"""

from ..events.stats import late, stick_mask  # noqa: F401  (the notebooks' names)
from .claims import (  # noqa: F401
    FAIL,
    PASS,
    PREDICTION,
    STATED,
    TARGET,
    UNTESTED,
    Claim,
    claims_frame,
    figure_verdict,
    rate_note,
    verdict,
)
from .ingredients import INGREDIENTS, MINIMAL, TOLERANCE, IngredientChoice, scene_overrides  # noqa: F401
from .ingredients import describe as describe_ingredients  # noqa: F401
from .lab_claims import RECORD_GROUP, calibration_claims, experiment_claims, record_bands, record_claims  # noqa: F401
from .measures import (  # noqa: F401
    align_time,
    catalogue,
    experiment_catalogue,
    experiment_recurrence,
    healing,
    healing_rate,
    late_stats,
    loading_slopes,
    plastic_rate_stats,
    recurrence_points,
    rsf_mapping,
    shear_strain,
    steady_friction,
    step_transient,
    velocity_step_measures,
)
from .p655 import P655_PAIRS, P655_STIFFNESS, p655_fit_table, p655_report  # noqa: F401
from .protocols import (  # noqa: F401
    AS_PRINTED,
    CALIBRATED,
    FALLBACK,
    SETTINGS,
    VELOCITY,
    Run,
    as_paths,
    choose_ingredients,
    default_preset,
    read_experiment,
    repository_path,
    resolve_preset,
    settings,
    simulate_run,
    slide_hold,
    steady_start,
    stick_slip,
    velocity_step,
    with_ingredients,
)
from .scene_claims import (  # noqa: F401
    compactivity_claims,
    plastic_rate_claims,
    recurrence_claim,
    recurrence_slope_claim,
    stick_slip_claims,
    thickness_claim,
    velocity_dependence_claim,
)
from .transient_claims import HEALING_RESOLUTION, slide_hold_claims, velocity_step_claims  # noqa: F401
