"""Sampling and mutation operators of the study's search."""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling

__all__ = ["FaceSampling", "SpmMutation", "MirrorPM"]


class FaceSampling(FloatRandomSampling):
    """Uniform random designs in the bounds, the first ``round(fraction * n)`` of them with beta at its upper
    bound (90 deg for Table 4).

    The Pareto designs of the paper's family sit on that bound (Fig. 11), where uniform sampling almost never
    puts a design (docs/model.md, 'Search'). The rest of the population is uniform. (``round`` rounds halves
    to even: 0.5 of 5 designs puts 2 on the face.)
    """

    def __init__(self, fraction: float = 0.0) -> None:
        super().__init__()
        self.fraction = float(fraction)

    def _do(self, problem: Any, n_samples: int, *args: Any, random_state: Any = None, **kwargs: Any) -> Any:
        X = super()._do(problem, n_samples, *args, random_state=random_state, **kwargs)
        X[: int(round(self.fraction * n_samples)), 2] = problem.xu[2]
        return X


class SpmMutation(PM):
    """The study's mutation: per offspring, a difference-vector step or polynomial mutation, then a mirror.

    With probability ``difference_prob`` an offspring takes the step x <- x + F (x_r1 - x_r2) (as in
    differential evolution: r1 != r2 two members of the current population, F uniform in
    ``difference_scale``, clipped to the bounds), else pymoo's polynomial mutation. Then, with probability
    ``mirror_prob``, alpha1 -> lower + upper - alpha1 (180 deg - alpha1 for the bounds [45, 135] deg).
    Why the step helps along the front, and why the mirror is off by default: docs/model.md, 'Search'.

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
