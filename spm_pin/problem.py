"""The design optimization problem (Eq. 31) for pymoo, and the study's configuration.

Configuration of a study (TOML; degrees and metres in files):

- ``[study]``: ``name`` (text, default the file's stem), ``seed`` (int >= 0, default 1), ``out_dir`` (default
  ``"results"``), ``hv_reference`` ([mass kg, MGCI], default [12.0, 1.0]), and the sub-table
  ``[study.bounds]`` with ``alpha1``, ``alpha2``, ``beta`` [deg], ``a``, ``R`` [m] as ``[lower, upper]``
  (default Table 4). (``config.load_toml`` admits a fixed set of top-level sections, hence the sub-table.)
- ``[algorithm]``: NSGA-II of Table 3: ``population`` (40; >= 8, or >= 4 with ``split_families = false``),
  ``generations`` (>= 1, 200),
  ``crossover_prob`` (0.9: probability that a pair of parents is crossed, SBX), ``crossover_eta`` (20),
  ``crossover_var_prob`` (0.5, the paper's "directional crossover probability", read as the per-variable
  probability of SBX), ``mutation_eta`` (20, polynomial mutation), ``mutation_prob`` (per-variable
  probability, default 1 / n_var = 0.2; every offspring undergoes mutation), ``difference_prob`` (0.5: per
  offspring, a difference-vector step x + F (x_r1 - x_r2) instead of polynomial mutation), ``difference_scale``
  ([0.2, 1.0]: the range of F), ``split_families`` (true: the alpha1 < 90 and > 90 deg families searched by
  two NSGA-IIs of population / 2, :class:`FamilySplitSearch`), ``beta_face_fraction`` (0.5: the share of each
  initial population sampled with beta at its upper bound, :class:`FaceSampling`), ``mirror_prob`` (0: per
  offspring, alpha1 -> lower + upper - alpha1 afterwards; only with ``split_families = false``). The last five
  are not in Table 3: see :class:`SpmMutation` and :class:`FamilySplitSearch`.
- ``[parallel]``: ``workers`` (0 = all cores), ``scheduler`` (Dask address, "" = local).
- ``[outputs]``: ``plots``, ``urdf``, ``history`` (booleans, default true).
- ``[design]`` (optional; only the non-variable parts are used: working_mode, density), ``[mass]``,
  ``[stiffness]``, ``[workspace]``, ``[constraints]``: as for ``spm-pin evaluate``.

The pymoo problem holds data only (bounds and sizes), so that the algorithm pickles cleanly for the
checkpoints; the evaluations are done by :mod:`spm_pin.study` through an evaluation backend.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.util.optimum import filter_optimum

from .config import check_keys, design_from_table, get_bool, get_float, get_int, get_str, get_vector
from .design import Design
from .errors import ConfigError
from .evaluate import VARIABLE_NAMES, EvaluationSettings
from .paper import TABLE4

__all__ = [
    "Bounds",
    "AlgorithmSettings",
    "ParallelSettings",
    "OutputSettings",
    "StudyConfig",
    "SpmProblem",
    "make_algorithm",
    "make_search",
    "FamilySplitSearch",
    "FAMILY_SPLIT_DEG",
    "SpmMutation",
    "FaceSampling",
    "MirrorPM",
]

_MIDPOINT = {"alpha1": 90.0, "alpha2": 90.0, "beta": 67.5, "a": 0.0175, "R": 0.21}
#: hard limits of the variables (beyond them a Design cannot be built)
_LIMITS = {
    "alpha1": (0.0, 180.0),
    "alpha2": (0.0, 180.0),
    "beta": (0.0, 90.0),
    "a": (0.0, math.inf),
    "R": (0.0, math.inf),
}


@dataclass(frozen=True)
class Bounds:
    """Bounds of x = (alpha1, alpha2, beta [deg], a, R [m]) (Table 4)."""

    lower: tuple[float, ...] = TABLE4["lower"]
    upper: tuple[float, ...] = TABLE4["upper"]

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "study.bounds") -> Bounds:
        """Parse ``[study.bounds]``: each variable ``[lower, upper]`` with lower < upper, within hard limits."""
        if not isinstance(table, Mapping):
            raise ConfigError(where, "must be a table of [lower, upper] pairs")
        check_keys(table, VARIABLE_NAMES, where)
        lo, hi = [], []
        for i, name in enumerate(VARIABLE_NAMES):
            default = (TABLE4["lower"][i], TABLE4["upper"][i])
            lim_lo, lim_hi = _LIMITS[name]
            pair = get_vector(
                table, name, where, 2, default, lo=lim_lo, hi=lim_hi if math.isfinite(lim_hi) else None, lo_open=True
            )
            if not pair[0] < pair[1]:
                raise ConfigError(f"{where}.{name}", f"lower bound must be below the upper bound, got {list(pair)}")
            lo.append(pair[0])
            hi.append(pair[1])
        if hi[3] >= lo[4]:
            raise ConfigError(f"{where}.a", f"upper bound {hi[3]} m must be below the lower bound of R, {lo[4]} m")
        return cls(tuple(lo), tuple(hi))

    def to_table(self) -> dict[str, list[float]]:
        """The [study.bounds] table."""
        return {n: [lo, hi] for n, lo, hi in zip(VARIABLE_NAMES, self.lower, self.upper, strict=True)}


@dataclass(frozen=True)
class AlgorithmSettings:
    """NSGA-II parameters (Table 3); see the module docstring for their meaning."""

    population: int = 40
    generations: int = 200
    crossover_prob: float = 0.9
    crossover_eta: float = 20.0
    crossover_var_prob: float = 0.5
    mutation_eta: float = 20.0
    mutation_prob: float | None = None
    mirror_prob: float = 0.0
    difference_prob: float = 0.5
    difference_scale: tuple[float, float] = (0.2, 1.0)
    split_families: bool = True
    beta_face_fraction: float = 0.5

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
                "beta_face_fraction",
            ),
            where,
        )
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
            generations=get_int(table, "generations", where, 200, lo=1, hi=1_000_000),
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
            beta_face_fraction=get_float(table, "beta_face_fraction", where, 0.5, lo=0.0, hi=1.0),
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
            tab = cfg.get(name, {})
            if not isinstance(tab, Mapping):
                raise ConfigError(name, "must be a table")
            return tab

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
        evaluation = EvaluationSettings.from_config(cfg)
        design_tab = dict(table("design"))
        check_keys(design_tab, ("working_mode", "density", "name"), "design")
        template = design_from_table({**_MIDPOINT, **design_tab}, cfg.get("mass"), cfg.get("stiffness"))
        for section in ("simulation", "trajectories", "paper"):
            if section in cfg:
                raise ConfigError(section, "is not used by a study; remove the section")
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
        from .config import load_toml

        return cls.from_config(load_toml(path), default_name=Path(path).stem)


class SpmProblem(Problem):
    """Eq. 31 for pymoo: 5 variables (deg, m), 2 objectives (mass [kg], MGCI), one inequality per active
    constraint. Data only: evaluations are supplied by the study through ask/tell, so ``_evaluate`` is not
    meant to be called (it raises)."""

    def __init__(self, bounds: Bounds, n_constraints: int) -> None:
        super().__init__(
            n_var=len(VARIABLE_NAMES),
            n_obj=2,
            n_ieq_constr=n_constraints,
            xl=np.array(bounds.lower, dtype=float),
            xu=np.array(bounds.upper, dtype=float),
        )

    def _evaluate(self, x: Any, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        raise RuntimeError("SpmProblem is evaluated by spm_pin.study through ask/tell")


class FaceSampling(FloatRandomSampling):
    """Uniform random designs in the bounds, the first ``round(fraction * n)`` of them with beta at its upper
    bound (90 deg for Table 4).

    Why: the Pareto designs of the alpha1 < 90 deg family (the paper's) sit at beta = 90 deg (Fig. 11; here
    89.3-90 deg), the bound, mostly with alpha2 < 90 deg. Uniform sampling almost never puts a design there, and the
    designs it finds feasible first in that family have alpha2 > 90 deg, the twins of lighter alpha1 > 90 deg
    designs. On the face beta = 90 deg a random design is three times as often feasible (2.4 % against 0.7 %
    of 3000-4000 samples), and most often in the alpha1 < 90, alpha2 < 90 deg quadrant. The rest of the
    population is uniform, so designs away from the bound are sampled as before. (``round`` rounds halves to
    even: 0.5 of 5 designs puts 2 on the face.)
    """

    def __init__(self, fraction: float = 0.0) -> None:
        super().__init__()
        self.fraction = float(fraction)

    def _do(self, problem: Any, n_samples: int, *args: Any, random_state: Any = None, **kwargs: Any) -> Any:
        X = super()._do(problem, n_samples, *args, random_state=random_state, **kwargs)
        X[: int(round(self.fraction * n_samples)), 2] = problem.xu[2]
        return X


class SpmMutation(PM):
    """The study's mutation: for each offspring, either a difference-vector step (probability
    ``difference_prob``) or polynomial mutation; then, with probability ``mirror_prob``, the mirror
    alpha1 -> lower + upper - alpha1 (180 deg - alpha1 for the paper's bounds [45, 135] deg).

    Difference-vector step (as in differential evolution): x <- x + F (x_r1 - x_r2), with r1 != r2 two
    members of the current population drawn at random and F uniform in ``difference_scale``, clipped to
    the bounds. Why: the Pareto designs lie where several constraints are active at once (g1 with
    R sin(alpha1) = R0, g5 with the link thickness a at its limit, beta at its bound of 90 deg), so moving
    along the front means changing alpha1, alpha2, a and R together in fixed proportions. SBX and polynomial
    mutation change the variables independently and almost always step off that curve; differences of
    population members lie along it. Without this step the light end of the front creeps (the lightest
    design of a 40 x 1000 run was still improving at generation 1000); see the README, "Convergence".

    Mirror: the feasible designs form two families, alpha1 < 90 deg and alpha1 > 90 deg (g1 and the bounds
    are symmetric about 90 deg, and the mass does not depend on alpha1). The second family are the kinematic
    twins (180 - alpha1, 180 - alpha2) of alpha1 < 90, alpha2 > 90 designs, with the shorter, lighter distal
    arc; on the face beta = 90 deg, alpha1 -> 180 - alpha1 alone keeps the kinematics too (tests/test_evaluate.py).
    A population that settles early in one family rarely crosses to the other by small steps, and the mirror
    rarely rescues it (the mirror images of a trapped population's designs mostly cannot reach the workspace):
    the study searches the families apart instead (:class:`FamilySplitSearch`) and the mirror is off by default.

    Every draw comes from pymoo's seeded generator (deterministic, so resume and all backends agree). With
    ``difference_prob = 0`` and ``mirror_prob = 0`` this is pymoo's polynomial mutation, draw for draw.
    """

    def __init__(
        self,
        mirror_prob: float = 0.0,
        difference_prob: float = 0.0,
        difference_scale: tuple[float, float] = (0.2, 1.0),
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.mirror_prob = float(mirror_prob)
        self.difference_prob = float(difference_prob)
        self.difference_scale = (float(difference_scale[0]), float(difference_scale[1]))

    def _do(
        self, problem: Any, X: Any, *args: Any, random_state: Any = None, algorithm: Any = None, **kwargs: Any
    ) -> Any:
        Xp = super()._do(problem, X, *args, random_state=random_state, **kwargs)
        xl, xu = np.asarray(problem.xl, dtype=float), np.asarray(problem.xu, dtype=float)
        if self.difference_prob > 0.0 and algorithm is None:
            raise RuntimeError("SpmMutation with difference_prob > 0 needs the algorithm (pymoo's Mating passes it)")
        pop = getattr(algorithm, "pop", None)
        if self.difference_prob > 0.0 and pop is not None and len(pop) >= 2:
            Y = np.asarray(pop.get("X"), dtype=float)
            step = np.flatnonzero(random_state.random(len(Xp)) < self.difference_prob)
            for i in step:
                r1, r2 = random_state.choice(len(Y), size=2, replace=False)
                f = random_state.uniform(*self.difference_scale)
                Xp[i] = np.clip(np.asarray(X[i], dtype=float) + f * (Y[r1] - Y[r2]), xl, xu)
        if self.mirror_prob > 0.0:
            flip = random_state.random(len(Xp)) < self.mirror_prob
            Xp[flip, 0] = xl[0] + xu[0] - Xp[flip, 0]
        return Xp


class MirrorPM(SpmMutation):
    """spm_pin 0.1.0's mutation (polynomial mutation and the alpha1 mirror, no difference steps), kept so that
    checkpoints written by 0.1.0 still resume, with their behaviour. New studies use :class:`SpmMutation`."""

    difference_prob = 0.0
    difference_scale = (0.2, 1.0)


def make_algorithm(settings: AlgorithmSettings) -> NSGA2:
    """NSGA-II with SBX (mating probability ``crossover_prob``, eta ``crossover_eta``, per-variable
    probability ``crossover_var_prob``: Table 3) and polynomial mutation (eta ``mutation_eta``, per-variable
    probability ``mutation_prob`` or 1 / n_var), replaced for a fraction ``difference_prob`` of the offspring
    by a difference-vector step, then the alpha1 mirror (:class:`SpmMutation`, ``mirror_prob``); initial
    population uniform in the bounds, ``beta_face_fraction`` of it with beta at its upper bound
    (:class:`FaceSampling`); pymoo's elimination of duplicate offspring and Deb's constraint domination
    (feasible first, then the summed violation). One population: the study's search is :func:`make_search`."""
    return NSGA2(
        pop_size=settings.population,
        sampling=FaceSampling(settings.beta_face_fraction),
        crossover=SBX(prob=settings.crossover_prob, eta=settings.crossover_eta, prob_var=settings.crossover_var_prob),
        mutation=SpmMutation(
            mirror_prob=settings.mirror_prob,
            difference_prob=settings.difference_prob,
            difference_scale=settings.difference_scale,
            prob=1.0,
            prob_var=settings.mutation_prob,
            eta=settings.mutation_eta,
        ),
        eliminate_duplicates=True,
    )


#: alpha1 [deg] that separates the two families of designs (the intermediate joints R v_i on the guide's plane)
FAMILY_SPLIT_DEG = 90.0


class FamilySplitSearch:
    """NSGA-II run as two sub-populations, one per family of designs: alpha1 below and above 90 deg.

    The families are the two assemblies of the proximal links: v_i = [.., -cos(alpha1)] puts the
    intermediate joints R v_i below the guide's plane for alpha1 < 90 deg and above it for alpha1 > 90 deg.
    Each has its own part of the front (README, "Convergence"), and no small step leads from one family's
    Pareto designs to the other's. One population from the start keeps whichever family its first feasible
    designs came from: 3 runs in 10 settled in alpha1 > 90 deg and ended 7-9 % short of the reference
    hypervolume. Here each family is searched by its own NSGA-II (the study's operators, half the population
    each, the odd one to alpha1 < 90 deg, alpha1 bounded by its half of the range) and the study's front is
    their non-dominated union. Every generation evaluates at most ``population`` designs, as one batch (fewer
    only if pymoo ends a sub-population early: its mating yields no new distinct design; the other goes on).
    Both halves include alpha1 = 90 deg, where the families meet (the intermediate joints on the guide's
    plane), so a design clipped onto it may be proposed by either. If the alpha1 bounds do not straddle
    90 deg, there is one family and one population (seeded as below, so not the same draws as
    ``split_families = false``).

    The object offers what the study uses of a pymoo algorithm: ``setup``, ``has_next``, ``ask``, ``tell``,
    ``pop``, ``opt``, ``problem``; it pickles with its sub-algorithms (and their random generators) for the
    checkpoints. Seeds of the sub-algorithms: ``numpy.random.SeedSequence(seed).generate_state(k)`` for k
    sub-populations.
    """

    def __init__(self, settings: AlgorithmSettings) -> None:
        self.settings = settings
        self.islands: list[NSGA2] = []
        self.problem: Any = None
        self._sizes: list[int] = []
        self._ended: set[int] = set()  # sub-populations that pymoo has ended early (ask() gave None)

    def setup(self, problem: SpmProblem, seed: int, termination: Any, verbose: bool = False) -> FamilySplitSearch:
        """Split ``problem``'s alpha1 range at 90 deg and set up one NSGA-II per part."""
        self.problem = problem
        xl, xu = np.asarray(problem.xl, dtype=float), np.asarray(problem.xu, dtype=float)
        n = self.settings.population
        if xl[0] < FAMILY_SPLIT_DEG < xu[0]:
            parts = [(xl[0], FAMILY_SPLIT_DEG, n - n // 2), (FAMILY_SPLIT_DEG, xu[0], n // 2)]
        else:
            parts = [(xl[0], xu[0], n)]
        if self.settings.mirror_prob > 0.0 and len(parts) > 1:
            raise ValueError(
                "mirror_prob must be 0 with two families (each has its own population), "
                f"got {self.settings.mirror_prob}"
            )
        if min(size for _, _, size in parts) < 4:
            raise ValueError(f"population {n} is too small: each of the {len(parts)} families needs >= 4")
        seeds = np.random.SeedSequence(seed).generate_state(len(parts))
        self.islands = []
        for (lo, hi, size), sub_seed in zip(parts, seeds, strict=True):
            bounds = Bounds(tuple(map(float, np.r_[lo, xl[1:]])), tuple(map(float, np.r_[hi, xu[1:]])))
            island = make_algorithm(replace(self.settings, population=size))
            island.setup(
                SpmProblem(bounds, problem.n_ieq_constr),
                seed=int(sub_seed),
                termination=copy.deepcopy(termination),  # each its own: one family may end before the other
                verbose=verbose,
            )
            self.islands.append(island)
        self._ended = set()
        return self

    def has_next(self) -> bool:
        """Whether another generation is due (for any sub-population)."""
        return any(a.has_next() and k not in self._ended for k, a in enumerate(self.islands))

    def ask(self) -> Population | None:
        """The offspring of every sub-population, concatenated (lower family first).

        A sub-population that has ended (pymoo ends one whose mating cannot produce a new, distinct design)
        contributes nothing; ``None`` once all have ended."""
        parts: list[Population | None] = []
        for k, a in enumerate(self.islands):
            part = a.ask() if a.has_next() and k not in self._ended else None
            if part is None or len(part) == 0:
                self._ended.add(k)
            parts.append(part)
        self._sizes = [0 if p is None else len(p) for p in parts]
        given = [p for p in parts if p is not None and len(p) > 0]
        if not given:
            return None
        return given[0] if len(given) == 1 else Population.merge(*given)

    def tell(self, infills: Population) -> None:
        """Hand each sub-population its evaluated offspring back."""
        if sum(self._sizes) != len(infills):
            raise RuntimeError(f"tell() got {len(infills)} individuals, ask() gave {sum(self._sizes)}")
        start = 0
        for algorithm, size in zip(self.islands, self._sizes, strict=True):
            if size:
                algorithm.tell(infills=infills[start : start + size])
            start += size

    @property
    def pop(self) -> Population | None:
        """The current populations, concatenated (lower family first)."""
        pops = [a.pop for a in self.islands]
        if not pops or any(p is None for p in pops):
            return None
        return pops[0] if len(pops) == 1 else Population.merge(*pops)

    @property
    def opt(self) -> Population | None:
        """The non-dominated feasible designs of the union of the sub-populations (or the least infeasible)."""
        pop = self.pop
        return None if pop is None else filter_optimum(pop, least_infeasible=True)


def make_search(settings: AlgorithmSettings) -> NSGA2 | FamilySplitSearch:
    """The study's search: :class:`FamilySplitSearch` if ``settings.split_families``, else one NSGA-II
    (:func:`make_algorithm`). Call ``setup(problem, seed=..., termination=("n_gen", generations))`` on it."""
    return FamilySplitSearch(settings) if settings.split_families else make_algorithm(settings)
