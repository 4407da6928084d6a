"""Shared fixtures: the paper's designs."""

from __future__ import annotations

import pytest

from spm_pin.design import Design
from spm_pin.paper import TABLE5 as _T5

#: paper Table 5 (alpha1, alpha2, beta [deg], a, R [m]) and (m_spm [kg], MGCI, min 1/kappa)
TABLE5 = {k: (v["x"], (v["mass"], v["mgci"], v["min_inverse_condition"])) for k, v in _T5.items()}


@pytest.fixture
def id1() -> Design:
    """Paper Table 5, design ID-I, derived mass model."""
    return Design.from_degrees(*_T5["ID-I"]["x"])


@pytest.fixture
def table1() -> Design:
    """Paper Table 1 geometry (60, 75, 75 deg) with R = 0.11 m, a = 0.01 m."""
    return Design.from_degrees(60.0, 75.0, 75.0, 0.010, 0.11)
