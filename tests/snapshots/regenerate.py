"""Recompute the regression snapshots (spm_pin's own output) and rewrite tests/snapshots/regression.json.

    .venv/bin/python tests/snapshots/regenerate.py           # rewrite the file
    .venv/bin/python tests/snapshots/regenerate.py --check   # only print the differences, exit 1 if any

Run it only after a deliberate change of the model, and say in the change which figures moved and why.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
OUT = HERE / "regression.json"
REGENERATE = "python tests/snapshots/regenerate.py"


def _stiffness(name: str, moment_set: str) -> Callable[[], float]:
    def compute() -> float:
        from spm_pin.design import Design
        from spm_pin.kinematics import workspace_grid
        from spm_pin.paper import TABLE5
        from spm_pin.stiffness import StiffnessSettings, worst_deflections

        design = Design.from_degrees(*TABLE5[name]["x"])
        res = worst_deflections(design, StiffnessSettings(moment_set=moment_set), workspace_grid())
        return float(res.translation_m.max())

    return compute


def _static_share(which: int) -> Callable[[], float]:
    def compute() -> float:
        import numpy as np

        from spm_pin.design import Design
        from spm_pin.dynamics import trajectory_torques
        from spm_pin.paper import TABLE5

        r = trajectory_torques(Design.from_degrees(*TABLE5["ID-I"]["x"]), which)
        return float(np.max(np.abs(r.tau_external)) / r.tau_a_max)

    return compute


def _parallel_singularity_time() -> float:
    from spm_pin.config import design_from_config, load_toml, simulation_settings
    from spm_pin.dynamics import validation_motion
    from spm_pin.errors import SingularityError

    cfg = load_toml(ROOT / "studies" / "wu2014-validation.toml")
    try:
        validation_motion(design_from_config(cfg), replace(simulation_settings(cfg["simulation"]), duration=1.0))
    except SingularityError as err:
        return float(err.time)
    raise RuntimeError("the validation motion met no parallel singularity within 1 s")


#: key -> (what it is, how it is computed)
SNAPSHOTS: dict[str, tuple[str, Callable[[], float]]] = {
    **{
        f"stiffness.max_translation_m.{name}.{ms}": (
            f"{name} (paper Table 5), worst |translation| [m] over the default 12 x 10 x 12 grid (tilt <= 45 deg), "
            f'moment_set = "{ms}", default stiffness settings: worst_deflections(...).translation_m.max()',
            _stiffness(name, ms),
        )
        for name in ("ID-I", "ID-II", "ID-III")
        for ms in ("box", "axes")
    },
    **{
        f"dynamics.eq30_static_peak_share.ID-I.trajectory{which}": (
            f"ID-I along Eq. 30 trajectory {which} (200 samples, m = [5, 5, 5] N m): max|J^-T m| / tau_a_max "
            "from trajectory_torques",
            _static_share(which),
        )
        for which in (1, 2)
    },
    "validation.parallel_singularity_time_s": (
        "studies/wu2014-validation.toml (paper Table 1) run for 1 s: time [s] of the SingularityError "
        "(parallel singularity) raised by validation_motion",
        _parallel_singularity_time,
    ),
}


def compute_all() -> dict[str, dict[str, object]]:
    return {key: {"value": fn(), "what": what} for key, (what, fn) in SNAPSHOTS.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the file, do not write it")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    import spm_pin

    values = compute_all()
    if args.check:
        old = json.loads(OUT.read_text(encoding="utf-8"))["values"]
        moved = [k for k in values if k not in old or old[k]["value"] != values[k]["value"]]
        for k in moved:
            print(f"{k}: {old.get(k, {}).get('value')} -> {values[k]['value']}")
        return 1 if moved else 0
    doc = {
        "_about": (
            "Regression snapshots of spm_pin's OWN output (not independent checks): they only say that these figures "
            "have not moved since they were recorded. The tests that load them check the same quantities against "
            "independent references first. Tolerances are in the tests."
        ),
        "_regenerate": REGENERATE,
        "_spm_pin_version": spm_pin.__version__,
        "values": values,
    }
    OUT.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {OUT} ({len(values)} values)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
