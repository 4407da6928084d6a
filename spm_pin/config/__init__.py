"""The configuration layer: TOML files parsed and validated into typed settings.

Physics modules take the typed objects and never see a TOML table; configuration reference:
docs/configuration.md.
"""

from __future__ import annotations

from .design import design_from_config, design_from_table, design_to_table
from .settings import (
    constraint_settings,
    evaluation_settings,
    section,
    simulation_settings,
    stiffness_settings,
    workspace_settings,
)
from .study import (
    AlgorithmSettings,
    Bounds,
    OutputSettings,
    ParallelSettings,
    StudyConfig,
    VisualizationSettings,
)
from .toml import TOP_LEVEL_SECTIONS, check_keys, get_bool, get_float, get_int, get_str, get_vector, load_toml

__all__ = [
    "TOP_LEVEL_SECTIONS",
    "load_toml",
    "check_keys",
    "get_float",
    "get_int",
    "get_str",
    "get_bool",
    "get_vector",
    "design_from_table",
    "design_from_config",
    "design_to_table",
    "section",
    "workspace_settings",
    "constraint_settings",
    "stiffness_settings",
    "evaluation_settings",
    "simulation_settings",
    "Bounds",
    "AlgorithmSettings",
    "ParallelSettings",
    "OutputSettings",
    "VisualizationSettings",
    "StudyConfig",
]
