"""The fast update of spm_pin.collisions takes its shapes from spm_pin.mjcf.body_shapes: they are the URDF's
``<collision>`` shapes (names, kinds, sizes, placements in the link frames) for both architectures."""

from __future__ import annotations

import numpy as np
import pytest

from spm_pin.collisions import CollisionModel
from spm_pin.collisions.shapes import shape_of
from spm_pin.design import Design
from spm_pin.mjcf import body_shapes

DESIGNS = {
    "coaxial": Design.from_degrees(56.0, 88.0, 84.0, 0.018, 0.144),
    "coaxial-above": Design.from_degrees(120.0, 70.0, 80.0, 0.012, 0.25),
    "general": Design.from_degrees(70.0, 80.0, 60.0, 0.01, 0.2, architecture="general", gamma=40.0),
}


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_mjcf_body_shapes_are_the_urdf_collision_shapes(name: str) -> None:
    design = DESIGNS[name]
    cm = CollisionModel(design)
    assert cm.template_checked
    expected = {f"{link}_{k}": s for link, shapes in body_shapes(design).items() for k, s in enumerate(shapes)}
    objects = list(cm.geometry_model.geometryObjects)
    assert sorted(go.name for go in objects) == sorted(expected)
    for go in objects:
        s = expected[go.name]
        got = shape_of(go.geometry)
        assert got is not None and got[0] == s.kind
        np.testing.assert_allclose(got[1], s.size, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(go.placement.rotation, s.R, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(go.placement.translation, s.pos, rtol=0.0, atol=1e-12)
