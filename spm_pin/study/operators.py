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
