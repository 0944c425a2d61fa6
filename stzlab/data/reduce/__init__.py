"""Reduction: raw counts to engineering units in small, named, replayable steps.

``steps`` (the steps and recipes: ``apply``, ``load_recipe``, ``dump_recipe``,
``check_step``, ``STEPS``), ``xlook_steps`` (steps with the semantics of xlook's
commands, docs/xlook.md) and ``helpers`` (argument checks the steps share).
"""

from . import steps  # noqa: F401
from .steps import *  # noqa: F403  (the steps and recipe functions: steps.__all__)
from .steps import __all__  # noqa: F401
