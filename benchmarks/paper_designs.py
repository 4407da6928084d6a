"""The paper's Table 5 designs evaluated by spm_pin: the README's markdown table, under both readings of
the moment range of Eq. 28 ("box": worst corner, the default; "axes": one axis at a time).

    .venv/bin/python benchmarks/paper_designs.py
"""

from __future__ import annotations

import dataclasses

from spm_pin.evaluate import EvaluationSettings, Evaluator, WorkspaceSettings
from spm_pin.paper import TABLE5
from spm_pin.stiffness import StiffnessSettings


def main() -> None:
    area = Evaluator(EvaluationSettings(workspace=WorkspaceSettings(gci_measure="area")))
    print(
        "| design | moment set | mass [kg] (paper) | MGCI mean (area) (paper) | min 1/kappa (paper) | "
        "max transl. [mm] | max rot. [rad] | max tau_a [N m] | min gap [deg] | feasible | violated |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for moment_set in ("box", "axes"):
        settings = dataclasses.replace(EvaluationSettings(), stiffness=StiffnessSettings(moment_set=moment_set))
        ev = Evaluator(settings)
        for name, ref in TABLE5.items():
            e = ev.evaluate_variables(ref["x"])
            d = e.diagnostics
            mgci_area = area.evaluate_variables(ref["x"]).mgci
            print(
                f"| {name} | {moment_set} | {e.mass:.3f} ({ref['mass']:.3f}) | {e.mgci:.3f} ({mgci_area:.3f}) "
                f"({ref['mgci']:.3f}) | {d.min_inverse_condition:.3f} ({ref['min_inverse_condition']:.3f}) | "
                f"{1e3 * d.max_translation_m:.3f} | {d.max_rotation_rad:.4f} | {d.max_torque_Nm:.2f} | "
                f"{d.min_gap_deg:.2f} | {'yes' if e.feasible else 'no'} | {', '.join(e.violated) or '-'} |"
            )
    print()
    print(
        "Grid 12 x 10 x 12 (tilt 0-45 deg), 200 samples per Eq. 30 trajectory, m = [5, 5, 5] N m, "
        "moment box +-10 N m, limits 1 mm / 0.0349 rad / 15 N m / 10 deg / R0 = 0.120 m / min 1/kappa 0.1."
    )


if __name__ == "__main__":
    main()
