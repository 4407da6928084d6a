"""Design validation and TOML configuration: bad input gives one-line errors naming the field."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from spm_pin.config import design_from_config, load_toml
from spm_pin.design import BodyMass, Design
from spm_pin.errors import ConfigError

GOOD = """
[design]
alpha1 = 60.0
alpha2 = 75.0
beta = 75.0
R = 0.11
a = 0.010
working_mode = [1, 1, 1]
[mass]
platform = { mass = 0.332, inertia = [3.855e-4, 3.855e-4, 7.688e-4] }
distal   = { mass = 0.107, inertia = [1.816e-4, 0.081e-4, 1.894e-4] }
proximal = { mass = 0.123 }
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


def test_good_config_loads(tmp_path: Path) -> None:
    d = design_from_config(load_toml(write(tmp_path, GOOD)))
    assert d.alpha1 == pytest.approx(math.radians(60))
    assert d.mass.is_explicit and d.mass.distal is not None and d.mass.distal.mass == 0.107
    assert d.degrees["beta"] == pytest.approx(75.0)


@pytest.mark.parametrize(
    "old,new,field",
    [
        ("alpha1 = 60.0", "alpha1 = 190.0", "design.alpha1"),
        ("alpha2 = 75.0", "alpha2 = 0.0", "design.alpha2"),
        ("beta = 75.0", "beta = 95.0", "design.beta"),
        ("R = 0.11", "R = -0.11", "design.R"),
        ("a = 0.010", "a = 0", "design.a"),
        ("working_mode = [1, 1, 1]", "working_mode = [1, 1]", "design.working_mode"),
        ("working_mode = [1, 1, 1]", "working_mode = [1, 0, 1]", "design.working_mode"),
        ("R = 0.11", "R = 0.11\nradius = 3", "design.radius"),
        ("mass = 0.332", "mass = -0.332", "mass.platform.mass"),
        ("inertia = [1.816e-4, 0.081e-4, 1.894e-4]", "inertia = [1.816e-4, 0.081e-4]", "mass.distal.inertia"),
        ("alpha1 = 60.0", 'alpha1 = "sixty"', "design.alpha1"),
    ],
)
def test_bad_values_name_the_field(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in GOOD
    with pytest.raises(ConfigError) as err:
        design_from_config(load_toml(write(tmp_path, GOOD.replace(old, new, 1))))
    assert err.value.field == field
    assert "\n" not in str(err.value)


def test_unknown_section_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="desing: unknown key"):
        load_toml(write(tmp_path, GOOD.replace("[design]", "[desing]")))
    with pytest.raises(ConfigError, match="no such config file"):
        load_toml(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_toml(write(tmp_path, "[design\nalpha1 = 3"))


def test_design_type_validates_directly() -> None:
    with pytest.raises(ConfigError, match="design.alpha2"):
        Design.from_degrees(60, 180, 75, 0.01, 0.1)
    with pytest.raises(ConfigError, match="design.a"):
        Design.from_degrees(60, 70, 75, 0.2, 0.1)
    with pytest.raises(ConfigError):
        BodyMass(0.0)
