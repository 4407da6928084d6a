"""The study's sections: [study] and [study.bounds], [algorithm], [parallel], [outputs], [visualization]."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..design import Design
from ..errors import ConfigError
from ..evaluate.settings import VARIABLE_NAMES, EvaluationSettings, variable_names
from ..paper import TABLE4
from .design import design_from_table
from .settings import evaluation_settings, section
from .toml import check_keys, get_bool, get_float, get_int, get_str, get_vector, load_toml

__all__ = [
    "VARIABLE_LIMITS",
    "Bounds",
    "PRESETS",
    "AlgorithmSettings",
    "ParallelSettings",
    "OutputSettings",
    "VisualizationSettings",
    "StudyConfig",
]


_MIDPOINT = {"alpha1": 90.0, "alpha2": 90.0, "beta": 67.5, "a": 0.0175, "R": 0.21}


#: hard limits of the variables (beyond them a Design cannot be built)
VARIABLE_LIMITS = {
    "alpha1": (0.0, 180.0),
    "alpha2": (0.0, 180.0),
    "beta": (0.0, 90.0),
    "a": (0.0, math.inf),
    "R": (0.0, math.inf),
    "gamma": (0.0, 90.0),
}


@dataclass(frozen=True)
class Bounds:
    """Bounds of x = (alpha1, alpha2, beta [deg], a, R [m]) (Table 4), and of gamma [deg] as a sixth variable
    when a general SPM's gamma is searched.

    Attributes:
        lower, upper: (n_var,) bounds in the units of files.
        names: the variables, :data:`spm_pin.evaluate.VARIABLE_NAMES` (and ``"gamma"``).
    """

    lower: tuple[float, ...] = TABLE4["lower"]
    upper: tuple[float, ...] = TABLE4["upper"]
    names: tuple[str, ...] = VARIABLE_NAMES

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "study.bounds") -> Bounds:
        """Parse ``[study.bounds]``: per variable ``[lower, upper]``, lower < upper, inside the open interval
        of the variable's hard limits (angles in (0, 180) deg, beta and gamma in (0, 90] and (0, 90) deg)."""
        if not isinstance(table, Mapping):
            raise ConfigError(where, "must be a table of [lower, upper] pairs")
        names = variable_names(6 if "gamma" in table else 5)
        check_keys(table, (*VARIABLE_NAMES, "gamma"), where)
        lo, hi = [], []
        for i, name in enumerate(names):
            default = (TABLE4["lower"][i], TABLE4["upper"][i]) if i < 5 else (0.0, 0.0)
            lim_lo, lim_hi = VARIABLE_LIMITS[name]
            pair = get_vector(
                table,
                name,
                where,
                2,
                default,
                lo=lim_lo,
                hi=lim_hi if math.isfinite(lim_hi) else None,
                lo_open=True,
                hi_open=name in ("alpha1", "alpha2", "gamma"),
            )
            if not pair[0] < pair[1]:
                raise ConfigError(f"{where}.{name}", f"lower bound must be below the upper bound, got {list(pair)}")
            lo.append(pair[0])
            hi.append(pair[1])
        if hi[3] >= lo[4]:
            raise ConfigError(f"{where}.a", f"upper bound {hi[3]} m must be below the lower bound of R, {lo[4]} m")
        return cls(tuple(lo), tuple(hi), names)


#: [algorithm] preset: the defaults of the other keys (a key given in the file overrides its preset's).
#: "paper": the plain NSGA-II of Table 3, 40 x 200, one population, no restarts, no local solves, no polish
#: (docs/model.md, 'Search')
PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "paper": {
        "population": 40,
        "generations": 200,
        "split_families": False,
        "restart_generations": 0,
        "beta_face_fraction": 0.0,
        "difference_prob": 0.0,
        "mirror_prob": 0.0,
        "solve_levels": 0,
        "polish_sweeps": 0,
    },
}


@dataclass(frozen=True)
class AlgorithmSettings:
    """NSGA-II parameters (Table 3), the study's additions, the local solves and the polish: each key's
    meaning, unit and range in docs/configuration.md, '[algorithm]'; ``PRESETS`` for ``preset``."""

    population: int = 40
    generations: int = 130
    crossover_prob: float = 0.9
    crossover_eta: float = 20.0
    crossover_var_prob: float = 0.5
    mutation_eta: float = 20.0
    mutation_prob: float | None = None
    mirror_prob: float = 0.0
    difference_prob: float = 0.5
    difference_scale: tuple[float, float] = (0.2, 1.0)
    split_families: bool = True
    restart_generations: int = 20
    beta_face_fraction: float = 0.5
    solve_levels: int = 24
    solve_evaluations: int = 60
    polish_sweeps: int = 1
    polish_points: int = 20
    polish_step_deg: float = 1.0
    preset: str = "default"

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "algorithm") -> AlgorithmSettings:
        """Parse [algorithm]."""
        check_keys(
            table,
            (
                "name",
                "population",
                "generations",
                "crossover_prob",
                "crossover_eta",
                "crossover_var_prob",
                "mutation_eta",
                "mutation_prob",
                "mirror_prob",
                "difference_prob",
                "difference_scale",
                "split_families",
                "restart_generations",
                "beta_face_fraction",
                "solve_levels",
                "solve_evaluations",
                "polish_sweeps",
                "polish_points",
                "polish_step_deg",
                "preset",
            ),
            where,
        )
        preset = get_str(table, "preset", where, "default", choices=tuple(PRESETS))
        table = {**PRESETS[preset], **table}
        scale = get_vector(table, "difference_scale", where, 2, (0.2, 1.0), lo=0.0, hi=2.0, lo_open=True)
        if not scale[0] <= scale[1]:
            raise ConfigError(f"{where}.difference_scale", f"must be [low, high] with low <= high, got {list(scale)}")
        get_str(table, "name", where, "nsga2", choices=("nsga2",))
        split = get_bool(table, "split_families", where, True)
        mirror = get_float(table, "mirror_prob", where, 0.0, lo=0.0, hi=1.0)
        if split and mirror > 0.0:
            raise ConfigError(
                f"{where}.mirror_prob",
                f"must be 0 with split_families = true (each family has its own population), got {mirror}; "
                "set split_families = false to use the mirror",
            )
        population = get_int(table, "population", where, 40)
        lowest = 8 if split else 4  # 4 per family
        if not lowest <= population <= 100_000:
            hint = " with split_families = true (4 per family; false allows 4)" if split else ""
            raise ConfigError(f"{where}.population", f"must lie in [{lowest}, 100000]{hint}, got {population}")
        return cls(
            population=population,
            generations=get_int(table, "generations", where, 130, lo=1, hi=1_000_000),
            crossover_prob=get_float(table, "crossover_prob", where, 0.9, lo=0.0, hi=1.0),
            crossover_eta=get_float(table, "crossover_eta", where, 20.0, lo=0.0, hi=1000.0, lo_open=True),
            crossover_var_prob=get_float(table, "crossover_var_prob", where, 0.5, lo=0.0, hi=1.0),
            mutation_eta=get_float(table, "mutation_eta", where, 20.0, lo=0.0, hi=1000.0, lo_open=True),
            mutation_prob=(
                get_float(table, "mutation_prob", where, lo=0.0, hi=1.0) if "mutation_prob" in table else None
            ),
            mirror_prob=mirror,
            difference_prob=get_float(table, "difference_prob", where, 0.5, lo=0.0, hi=1.0),
            difference_scale=(scale[0], scale[1]),
            split_families=split,
            restart_generations=get_int(table, "restart_generations", where, 20, lo=0, hi=1_000_000),
            beta_face_fraction=get_float(table, "beta_face_fraction", where, 0.5, lo=0.0, hi=1.0),
            solve_levels=get_int(table, "solve_levels", where, 24, lo=0, hi=1000),
            solve_evaluations=get_int(table, "solve_evaluations", where, 60, lo=10, hi=100_000),
            polish_sweeps=get_int(table, "polish_sweeps", where, 1, lo=0, hi=100),
            polish_points=get_int(table, "polish_points", where, 20, lo=1, hi=10_000),
            polish_step_deg=get_float(table, "polish_step_deg", where, 1.0, lo=0.0, hi=45.0, lo_open=True),
            preset=preset,
        )


@dataclass(frozen=True)
class ParallelSettings:
    """Where the evaluations run: ``workers`` local processes (0 = all cores, 1 = in-process) or a Dask
    ``scheduler`` address (then ``workers`` is ignored)."""

    workers: int = 0
    scheduler: str = ""

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "parallel") -> ParallelSettings:
        """Parse [parallel]."""
        check_keys(table, ("workers", "scheduler"), where)
        return cls(get_int(table, "workers", where, 0, lo=0, hi=4096), get_str(table, "scheduler", where, ""))

    @property
    def n_workers(self) -> int:
        """The number of local processes (``workers``, or all cores for 0)."""
        return self.workers if self.workers > 0 else (os.cpu_count() or 1)


@dataclass(frozen=True)
class OutputSettings:
    """Which optional outputs a study writes."""

    plots: bool = True
    urdf: bool = True
    history: bool = True

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "outputs") -> OutputSettings:
        """Parse [outputs]."""
        check_keys(table, ("plots", "urdf", "history"), where)
        return cls(
            get_bool(table, "plots", where, True),
            get_bool(table, "urdf", where, True),
            get_bool(table, "history", where, True),
        )


@dataclass(frozen=True)
class VisualizationSettings:
    """[visualization]: recordings of the selected designs (the front's extremes and knee).

    Attributes:
        record: write ``designs/<id>/anim.html`` (self-contained meshcat animation) for each selected design.
        trajectory: the Eq. 30 trajectory (1 or 2) they move along.
        fps: frames per second of the animation.
        poster: also render ``designs/<id>/poster.png`` with headless Chromium (``apt-get install chromium``).
    """

    record: bool = False
    trajectory: int = 1
    fps: float = 30.0
    poster: bool = True

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "visualization") -> VisualizationSettings:
        """Parse [visualization]."""
        check_keys(table, ("record", "trajectory", "fps", "poster"), where)
        return cls(
            get_bool(table, "record", where, False),
            get_int(table, "trajectory", where, 1, lo=1, hi=2),
            get_float(table, "fps", where, 30.0, lo=1.0, hi=120.0),
            get_bool(table, "poster", where, True),
        )


@dataclass(frozen=True)
class StudyConfig:
    """A whole study: search settings, evaluation settings and the template design.

    Attributes:
        name, seed, out_dir: from [study]; hv_reference: hypervolume reference point (mass [kg], MGCI).
        raw: the config tables as parsed (written back as ``config.toml``).
    """

    name: str
    seed: int
    out_dir: str
    hv_reference: tuple[float, float]
    bounds: Bounds
    algorithm: AlgorithmSettings
    parallel: ParallelSettings
    outputs: OutputSettings
    evaluation: EvaluationSettings
    template: Design
    raw: Mapping[str, Any] = field(default_factory=dict)
    visualization: VisualizationSettings = field(default_factory=VisualizationSettings)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], default_name: str = "study") -> StudyConfig:
        """Validate every section of ``cfg`` (raises :class:`ConfigError` naming the key)."""

        def table(name: str) -> Mapping[str, Any]:
            return section(cfg, name)

        st = table("study")
        check_keys(st, ("name", "seed", "out_dir", "hv_reference", "bounds", "description"), "study")
        get_str(st, "description", "study", "")
        name = get_str(st, "name", "study", default_name)
        if not name or any(c in name for c in "/\\\0") or name.startswith("."):
            raise ConfigError("study.name", f"must be a plain folder name, got {name!r}")
        seed = get_int(st, "seed", "study", 1, lo=0, hi=2**32 - 1)
        out_dir = get_str(st, "out_dir", "study", "results")
        hv = get_vector(st, "hv_reference", "study", 2, (12.0, 1.0), lo=0.0, lo_open=True)
        bounds = Bounds.from_table(st.get("bounds", {}))
        evaluation_settings(cfg)  # validates the sections before the design: their errors come first
        design_tab = dict(table("design"))
        check_keys(design_tab, ("working_mode", "density", "name", "architecture", "gamma"), "design")
        general = design_tab.get("architecture") == "general"
        if "gamma" in bounds.names:
            if not general:
                raise ConfigError(
                    "study.bounds.gamma", 'searches gamma of a general SPM: set [design] architecture = "general"'
                )
            if "gamma" in design_tab:
                raise ConfigError("design.gamma", "is searched within [study.bounds] gamma: remove the fixed value")
            design_tab["gamma"] = 0.5 * (bounds.lower[5] + bounds.upper[5])
        template = design_from_table({**_MIDPOINT, **design_tab}, cfg.get("mass"), cfg.get("stiffness"))
        evaluation = evaluation_settings(cfg, coaxial=template.is_coaxial)  # no g2 without a guide
        for unused in ("simulation", "trajectories", "paper", "mount"):
            if unused in cfg:
                raise ConfigError(unused, "is not used by a study; remove the section")
        return cls(
            name=name,
            seed=seed,
            out_dir=out_dir,
            hv_reference=(hv[0], hv[1]),
            bounds=bounds,
            algorithm=AlgorithmSettings.from_table(table("algorithm")),
            parallel=ParallelSettings.from_table(table("parallel")),
            outputs=OutputSettings.from_table(table("outputs")),
            evaluation=evaluation,
            template=template,
            raw=cfg,
            visualization=VisualizationSettings.from_table(table("visualization")),
        )

    @classmethod
    def from_file(cls, path: str | Path) -> StudyConfig:
        """Load and validate a study config file."""
        return cls.from_config(load_toml(path), default_name=Path(path).stem)
