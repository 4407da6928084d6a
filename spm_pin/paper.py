"""Values published in Wu, Caro, Bai, Kepler (2014), for comparison with spm_pin's results.

Angles in degrees, lengths in metres, masses in kg (as printed in the paper's tables).
"""

from __future__ import annotations

__all__ = ["TABLE1", "TABLE2", "TABLE3", "TABLE4", "TABLE5", "CORRELATION_MASS_MGCI"]

#: Table 1: validation geometry and initial condition (R is not given; 0.11 m is implied by Table 2)
TABLE1 = {
    "alpha1": 60.0,
    "alpha2": 75.0,
    "beta": 75.0,
    "orientation0_deg": (0.0, 30.0, 0.0),
    "input_speed": (-6.0, -5.0, -7.0),
    "external_moment": (0.1, 0.1, 0.1),
}

#: Table 2: mass properties of the validation model (inertias 1e-4 kg m^2 as printed, here in kg m^2)
TABLE2 = {
    "platform": {"mass": 0.332, "inertia": (3.855e-4, 3.855e-4, 7.688e-4)},
    "distal": {"mass": 0.107, "inertia": (1.816e-4, 0.081e-4, 1.894e-4)},
    "sliding_unit": {"mass": 0.123},
}

#: Table 3: NSGA-II parameters
TABLE3 = {"population": 40, "generations": 200, "crossover_var_prob": 0.5, "crossover_prob": 0.9, "eta": 20}

#: Table 4: bounds of x = [alpha1, alpha2, beta, a, R]
TABLE4 = {
    "lower": (45.0, 45.0, 45.0, 0.005, 0.120),
    "upper": (135.0, 135.0, 90.0, 0.030, 0.300),
}

#: Table 5: the three selected Pareto-optimal designs: variables (alpha1, alpha2, beta, a, R) and
#: objectives (m_spm, MGCI, min 1/kappa)
TABLE5 = {
    "ID-I": {"x": (47.2, 91.7, 88.4, 0.0120, 0.1659), "mass": 8.882, "mgci": 0.449, "min_inverse_condition": 0.253},
    "ID-II": {"x": (51.9, 85.0, 88.3, 0.0113, 0.1525), "mass": 8.394, "mgci": 0.545, "min_inverse_condition": 0.240},
    "ID-III": {"x": (63.5, 72.2, 89.6, 0.0119, 0.1342), "mass": 7.962, "mgci": 0.745, "min_inverse_condition": 0.102},
}

#: Sec. 5.2 / Fig. 11: correlation coefficient of m_spm and MGCI over the Pareto set
CORRELATION_MASS_MGCI = -0.984
