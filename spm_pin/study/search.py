"""The study's search: NSGA-II with Table 3's parameters, or two NSGA-IIs split by design family."""

from __future__ import annotations

import copy
import math
from dataclasses import replace
from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population
from pymoo.operators.crossover.sbx import SBX
from pymoo.util.optimum import filter_optimum

from ..config.study import AlgorithmSettings, Bounds
from .operators import FaceSampling, SpmMutation
from .problem import SpmProblem

__all__ = ["make_algorithm", "FAMILY_SPLIT_DEG", "MAX_RESTARTS", "FamilySplitSearch", "make_search"]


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


#: alpha1 [deg] that separates the two families of designs (the intermediate joints R v_i on the guide's
#: plane)
FAMILY_SPLIT_DEG = 90.0

#: how many times a family's population may be restarted (``[algorithm] restart_generations``)
MAX_RESTARTS = 3


class FamilySplitSearch:
    """NSGA-II run as two sub-populations, one per family of designs: alpha1 below and above 90 deg.

    Each family is searched by its own NSGA-II (the study's operators, half the population each, the odd
    one to alpha1 < 90 deg, alpha1 bounded by its half of the range; both halves include 90 deg) and the
    study's front is their non-dominated union. A generation evaluates at most ``population`` designs as
    one batch (fewer only if pymoo ends a sub-population early: its mating yields no new distinct design;
    the other goes on). If the alpha1 bounds do not straddle 90 deg there is one population. Why the
    families are searched apart: docs/model.md, 'Search'.

    **Restarts.** A family whose population holds no feasible design ``restart_generations`` generations after
    its start (0: never) is started again from a new initial population drawn by its own random generator, at
    most :data:`MAX_RESTARTS` times and only while as many generations are left; its generations count on, so
    the search's length is unchanged. Under constraint domination an infeasible population only descends the
    summed violation and can settle in a basin of it (docs/history.md, 'A family caught outside the feasible
    set (2026-12-20)').

    Offers what the study uses of a pymoo algorithm (``setup``, ``has_next``, ``ask``, ``tell``, ``pop``,
    ``opt``, ``problem``). Its state (the sub-algorithms' populations, counters and random generators, which
    have ended, the restarts) is saved as data by :mod:`spm_pin.study.checkpoint`, which rebuilds it from the
    config. Seeds of the k sub-algorithms: ``numpy.random.SeedSequence(seed).generate_state(k)``.
    """

    def __init__(self, settings: AlgorithmSettings) -> None:
        self.settings = settings
        self.islands: list[NSGA2] = []
        self.problem: Any = None
        self._sizes: list[int] = []
        self._ended: set[int] = set()  # sub-populations that pymoo has ended early (ask() gave None)
        self.started: list[int] = []  # per family, the generation (pymoo's n_iter) its population started at
        self.restarts: list[int] = []  # per family, how many times it was restarted
        self.pending: dict[int, int] = {}  # family -> the generation a restart's new population will be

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
            bounds = Bounds(tuple(map(float, np.r_[lo, xl[1:]])), tuple(map(float, np.r_[hi, xu[1:]])), problem.names)
            island = make_algorithm(replace(self.settings, population=size))
            island.setup(
                SpmProblem(bounds, problem.n_ieq_constr),
                seed=int(sub_seed),
                termination=copy.deepcopy(termination),  # each its own: one family may end before the other
                verbose=verbose,
            )
            self.islands.append(island)
        self._ended = set()
        self.started = [1] * len(self.islands)
        self.restarts = [0] * len(self.islands)
        self.pending = {}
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
        for k, (algorithm, size) in enumerate(zip(self.islands, self._sizes, strict=True)):
            if size:
                algorithm.tell(infills=infills[start : start + size])
                if k in self.pending:
                    self._resume_count(k)
                if self._caught(k):
                    self._restart(k)
            start += size

    def _caught(self, k: int) -> bool:
        """Whether family k is due for a restart: no feasible design in its population
        ``restart_generations`` generations after its start, restarts left, and at least that many generations
        left for the new population (counting its own)."""
        a, after = self.islands[k], self.settings.restart_generations
        if after <= 0 or self.restarts[k] >= MAX_RESTARTS or a.pop is None or len(a.pop) == 0:
            return False
        told = a.n_iter - 1  # the generations told so far
        left = getattr(a.termination, "n_max_gen", math.inf) - told
        due = told - (self.started[k] - 1) >= after and left >= after
        return bool(due and not np.any(a.pop.get("FEAS")))

    def _restart(self, k: int) -> None:
        """Make family k's next ask() draw a new initial population (pymoo's initialization, the family's own
        random generator), and remember the generation it will be."""
        a = self.islands[k]
        self.pending[k] = int(a.n_iter)
        self.restarts[k] += 1
        a.is_initialized = False

    def _resume_count(self, k: int) -> None:
        """After the restart's new population was told: pymoo counted it as generation 1; set the count back
        to the generation it is, as the termination sees it after an ordinary generation."""
        a, n = self.islands[k], self.pending.pop(k)
        a.n_iter = n
        a.termination.update(a)
        a.n_iter = n + 1
        if a.off is not None:  # pymoo tagged the new population as generation 1
            a.off.set("n_gen", n)
            a.off.set("n_iter", n)
        self.started[k] = n

    @property
    def pop(self) -> Population | None:
        """The current populations, concatenated (lower family first)."""
        pops = [a.pop for a in self.islands]
        if not pops or any(p is None for p in pops):
            return None
        return pops[0] if len(pops) == 1 else Population.merge(*pops)

    @property
    def opt(self) -> Population | None:
        """The non-dominated feasible designs of the sub-populations' union (or the least infeasible)."""
        pop = self.pop
        return None if pop is None else filter_optimum(pop, least_infeasible=True)


def make_search(settings: AlgorithmSettings) -> NSGA2 | FamilySplitSearch:
    """The study's search: :class:`FamilySplitSearch` if ``settings.split_families``, else one NSGA-II
    (:func:`make_algorithm`). Call ``setup(problem, seed=..., termination=("n_gen", generations))`` on it."""
    return FamilySplitSearch(settings) if settings.split_families else make_algorithm(settings)
