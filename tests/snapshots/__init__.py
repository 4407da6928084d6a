"""Regression snapshots: values of spm_pin's OWN output, recorded once and compared later.

These are not independent checks: a snapshot only says that a figure has not moved since it was
recorded (the figures the README and the docs quote). The independent checks of the same quantities are
in the tests that load the snapshots (e.g. tests/test_stiffness.py compares the deflections with a
second stiffness model first).

The values live in ``regression.json`` next to this file; regenerate them (after a deliberate change of the
model) with

    .venv/bin/python tests/snapshots/regenerate.py

which recomputes every value with spm_pin and rewrites the file. The tolerances stay in the tests.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

PATH = Path(__file__).resolve().with_name("regression.json")

__all__ = ["PATH", "snapshot"]


@cache
def _values() -> dict[str, Any]:
    return json.loads(PATH.read_text(encoding="utf-8"))["values"]


def snapshot(key: str) -> float:
    """The recorded value of ``key`` (a key of ``regression.json``'s "values"; KeyError if there is none)."""
    return float(_values()[key]["value"])
