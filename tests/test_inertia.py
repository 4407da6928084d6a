"""Mass properties against numerical integration over the links' volume and the paper's Table 5 masses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spm_pin.design import BodyMass, Design, MassModel
from spm_pin.inertia import (
    arc_com_distance,
    arc_inertia_about_end_axis,
    arc_inertia_about_o,
    arc_inertia_com,
    arc_mass,
    mass_properties,
    total_mass,
)
from spm_pin.paper import TABLE5 as _T5

TABLE5 = {k: (v["x"], (v["mass"], v["mgci"], v["min_inverse_condition"])) for k, v in _T5.items()}


def volume_samples(R: float, alpha: float, a: float, n: int = 64, m: int = 6):
    """Gauss-Legendre quadrature over the toroidal sector: points (N, 3) and volume weights (N,)."""
    xg, wg = np.polynomial.legendre.leggauss(n)
    xs, wsec = np.polynomial.legendre.leggauss(m)
    phi, wphi = xg * alpha / 2, wg * alpha / 2
    s, ws = xs * a / 2, wsec * a / 2
    P, S, Z = np.meshgrid(phi, s, s, indexing="ij")
    WP, WS, WZ = np.meshgrid(wphi, ws, ws, indexing="ij")
    r = R + S
    pts = np.stack([r * np.cos(P), r * np.sin(P), Z], axis=-1).reshape(-1, 3)
    dV = (r * WP * WS * WZ).ravel()
    return pts, dV


@pytest.mark.parametrize("alpha_deg,a", [(75.0, 0.0), (91.7, 0.012), (135.0, 0.03), (45.0, 0.005)])
def test_curved_link_against_numerical_integration(alpha_deg: float, a: float) -> None:
    R, rho, alpha = 0.16, 7850.0, math.radians(alpha_deg)
    aa = a if a > 0 else 1e-5  # a thin arc as the limit of a tiny section
    a = aa
    pts, dV = volume_samples(R, alpha, aa)
    m_num = rho * dV.sum()
    m = arc_mass(rho, aa, R, alpha)
    assert m == pytest.approx(m_num, rel=1e-10)
    com = (pts * dV[:, None]).sum(0) / dV.sum()
    assert com[0] == pytest.approx(arc_com_distance(R, alpha, a), rel=1e-10)
    assert abs(com[1]) < 1e-12 and abs(com[2]) < 1e-12
    d = pts - com
    I_num = rho * np.einsum(
        "n,nij->ij", dV, (np.einsum("ni,ni->n", d, d)[:, None, None] * np.eye(3) - np.einsum("ni,nj->nij", d, d))
    )
    # the quadrature error is absolute (Iyy is a small difference of large terms): compare on the scale of I
    scale = np.max(np.abs(I_num))
    np.testing.assert_allclose(np.diag(I_num), arc_inertia_com(m, R, alpha, a), rtol=0, atol=1e-9 * scale)
    assert np.max(np.abs(I_num - np.diag(np.diag(I_num)))) < 1e-9 * np.max(np.abs(I_num))
    I_o = rho * np.einsum(
        "n,nij->ij",
        dV,
        (np.einsum("ni,ni->n", pts, pts)[:, None, None] * np.eye(3) - np.einsum("ni,nj->nij", pts, pts)),
    )
    np.testing.assert_allclose(np.diag(I_o), arc_inertia_about_o(m, R, alpha, a), rtol=1e-9)


def test_thin_arc_closed_forms_a4_and_erratum() -> None:
    """A.4a, A.4b as printed; A.4c printed: half of Izz = Ixx + Iyy (docs/model.md, 'Errata in the paper')."""
    m, R, al = 0.107, 0.11, math.radians(75)
    xb = 2 * R / al * math.sin(al / 2)
    Ixx, Iyy, Izz = arc_inertia_com(m, R, al)
    assert Ixx == pytest.approx(0.5 * m * R**2 * (1 - math.sin(al) / al))
    assert Iyy == pytest.approx(
        0.5 * m * (R**2 * math.sin(al) / al - 8 * R * xb / al * math.sin(al / 2) + R**2 + 2 * xb**2)
    )
    a4c_printed = 0.5 * m * (R**2 + xb**2 - 4 * R * xb / al * math.sin(al / 2))
    assert Izz == pytest.approx(Ixx + Iyy)
    assert Izz == pytest.approx(2 * a4c_printed)


def test_inertia_about_end_axis_against_integration() -> None:
    m, R, al = 0.2, 0.15, math.radians(60)
    phi = (np.arange(20000) + 0.5) / 20000 * al  # from the end axis (phi = 0) along the arc
    I_num = m / al * np.sum((R * np.sin(phi)) ** 2) * (al / 20000)
    assert arc_inertia_about_end_axis(m, R, al) == pytest.approx(I_num, rel=1e-7)
    xb = 2 * R / al * math.sin(al / 2)
    a5_printed = 0.25 * m * R**2 * ((1 - math.cos(al)) ** 2 / al**2 + 2 - math.sin(2 * al) / al)
    assert (
        abs(a5_printed - I_num) / I_num > 0.05
    )  # Eq. A.5 as printed double-counts (docs/model.md, 'Errata in the paper')
    del xb


@pytest.mark.parametrize("name", list(TABLE5))
def test_table5_masses(name: str) -> None:
    x, (m_paper, _, _) = TABLE5[name]
    d = Design.from_degrees(*x)
    assert total_mass(d) == pytest.approx(m_paper, rel=0.005)
    # independent: plate + links + units from the dimensions
    a1, a2, b, a, R = math.radians(x[0]), math.radians(x[1]), math.radians(x[2]), x[3], x[4]
    r = R * math.sin(b)
    plate = 7850 * 0.5 * 3 * r * r * math.sin(2 * math.pi / 3) * 0.006
    link = 7850 * a * a * R * a2
    assert total_mass(d) == pytest.approx(plate + 3 * link + 3 * 2.1, rel=1e-12)
    del a1


def test_explicit_table2_mass_model(table1: Design) -> None:
    d = Design(
        table1.alpha1,
        table1.alpha2,
        table1.beta,
        table1.a,
        table1.R,
        mass=MassModel(
            platform=BodyMass(0.332, (3.855e-4, 3.855e-4, 7.688e-4)),
            distal=BodyMass(0.107, (1.816e-4, 0.081e-4, 1.894e-4)),
            proximal=BodyMass(0.123),
        ),
    )
    mp = mass_properties(d)
    assert mp.total == pytest.approx(0.332 + 3 * 0.107 + 3 * 0.123)
    np.testing.assert_allclose(np.diag(mp.distal.inertia), [1.816e-4, 0.081e-4, 1.894e-4])
    np.testing.assert_allclose(np.diag(mp.slider.inertia), arc_inertia_com(0.123, 0.11, table1.alpha1))
    assert mp.slider.com[0] == pytest.approx(arc_com_distance(0.11, table1.alpha1))
    assert mp.platform.com[2] == pytest.approx(0.11 * math.cos(table1.beta))
    # parallel axis theorem about O
    Io = mp.platform.about_origin()
    assert Io[0, 0] == pytest.approx(3.855e-4 + 0.332 * (0.11 * math.cos(table1.beta)) ** 2)


def test_derived_sliding_unit_sits_at_the_intermediate_joint(id1: Design) -> None:
    mp = mass_properties(id1)
    assert np.linalg.norm(mp.slider.com) == pytest.approx(id1.R)
    # angle between COM and the bisector h is alpha1/2, on the v side (+e_y)
    assert math.atan2(mp.slider.com[1], mp.slider.com[0]) == pytest.approx(id1.alpha1 / 2)
    assert np.all(np.linalg.eigvalsh(mp.slider.inertia) > 0)


def test_mass_properties_are_reused_only_for_the_same_design_object() -> None:
    """An evaluation asks twice for one design's mass properties (Eq. 20 and the Pinocchio inertias): the
    second call returns the first result; another design, even one equal to it, is computed anew."""
    from dataclasses import replace

    d = Design.from_degrees(47.2, 91.7, 88.4, 0.012, 0.1659)
    first = mass_properties(d)
    assert mass_properties(d) is first
    other = replace(d, R=0.2)
    assert mass_properties(other).total != first.total
    twin = replace(d)
    again = mass_properties(twin)
    assert again is not first and again.total == first.total
    assert mass_properties(d) is not first  # the slot now holds the twin's
