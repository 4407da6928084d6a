"""The results folder of a study: Pareto set, history, summary, plots, recordings and the index page."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import __version__
from ..atomic import atomic_write_text
from ..config import design_to_table
from ..dynamics import eq30_trajectory
from ..errors import SpmError
from ..evaluate import trajectory_torques_1thread
from ..evaluate.settings import CONSTRAINT_NAMES
from ..paper import TABLE5
from ..render import find_browser
from ..study import evaluator_for, history_columns
from ..study.front import FAMILIES, family_mask, fig11_by_family, fig11_statistics, select_designs
from .formats import csv_text, json_text, toml_text
from .index import index_html

__all__ = ["PARETO_COLUMNS", "pareto_columns", "write_results"]


PARETO_COLUMNS: tuple[str, ...] = (
    ("alpha1_deg", "alpha2_deg", "beta_deg", "a_m", "R_m", "mass_kg", "mgci") + CONSTRAINT_NAMES + ("feasible",)
)


def pareto_columns(n_var: int) -> tuple[str, ...]:
    """The columns of pareto.csv for 5 variables, or 6 with gamma (``gamma_deg`` after ``R_m``)."""
    return PARETO_COLUMNS if n_var == 5 else PARETO_COLUMNS[:5] + ("gamma_deg",) + PARETO_COLUMNS[5:]


_FAMILY_LABELS = {"alpha1 <= 90": "\u03b11 \u2264 90\u00b0", "alpha1 > 90": "\u03b11 > 90\u00b0"}  # in the pictures


def _pareto_indices(history: np.ndarray, X: np.ndarray) -> list[int]:
    """Row of ``history`` (last occurrence) holding each row of X exactly."""
    hx = history[:, 2 : 2 + X.shape[1]]
    rows = []
    for x in X:
        hits = np.nonzero(np.all(hx == x, axis=1))[0]
        if hits.size == 0:
            raise RuntimeError("a Pareto individual is missing from the history")
        rows.append(int(hits[-1]))
    return rows


def write_results(out: Any, state: Any, config: Any, backend_description: str = "") -> dict[str, Any]:
    """Write pareto.csv, history.csv, the pictures, designs/<id>/ and finally summary.json into ``out``.

    ``state`` is a finished :class:`spm_pin.study.StudyState`, ``config`` its
    :class:`spm_pin.config.StudyConfig`. Returns the summary.
    """
    import dataclasses
    import platform
    from pathlib import Path

    import pinocchio
    import pymoo

    out = Path(out)
    history = state.history
    names = config.bounds.names
    columns = history_columns(names)
    nv = len(names)
    if len(state.archive):  # the archive: every feasible non-dominated design evaluated (study/archive.py)
        rows = history[np.asarray(state.archive, dtype=np.int64)]
        X, F = rows[:, 2 : 2 + nv], rows[:, [2 + nv, 3 + nv]]
        feas = np.ones(len(rows), dtype=bool)
    else:  # no feasible design: the population's least infeasible one
        opt = state.algorithm.opt
        X = np.asarray(opt.get("X"), dtype=float).reshape(-1, nv)[:1]
        F = np.asarray(opt.get("F"), dtype=float).reshape(-1, 2)[:1]
        feas = np.zeros(len(X), dtype=bool)
        rows = history[_pareto_indices(history, X)]
    order = np.lexsort((F[:, 1], F[:, 0]))
    X, F, rows = X[order], F[order], rows[order]
    c0 = columns.index("g1")
    nc = len(CONSTRAINT_NAMES)
    pareto_rows = [[*x, *f, *row[c0 : c0 + nc], bool(row[-1])] for x, f, row in zip(X, F, rows, strict=True)]
    atomic_write_text(out / "pareto.csv", csv_text(pareto_columns(len(names)), pareto_rows))
    if config.outputs.history:
        hist_rows = [[int(r[0]), int(r[1]), *r[2:-1], bool(r[-1])] for r in history]
        atomic_write_text(out / "history.csv", csv_text(columns, hist_rows))

    evaluator = evaluator_for(config.evaluation, config.template)
    cs = config.evaluation.constraints
    selected = select_designs(F) if bool(np.any(feas)) else []
    sel_info: list[dict[str, Any]] = []
    for sel in selected:
        ev = evaluator.evaluate_variables(X[sel.index])
        design = evaluator.design(X[sel.index])
        folder = out / "designs" / sel.id
        tab: dict[str, Any] = {
            "design": {
                **dict(zip(names, map(float, X[sel.index]), strict=True)),
                "working_mode": list(design.working_mode),
            }
        }
        if not design.is_coaxial:
            tab["design"] = {"architecture": design.architecture, **tab["design"]}
            tab["design"].setdefault("gamma", design.degrees["gamma"])
        if "density" in config.raw.get("design", {}):
            tab["design"]["density"] = config.raw["design"]["density"]
        # the sections the evaluation depends on, so that `spm-pin evaluate design.toml` reproduces it
        tab.update({k: config.raw[k] for k in ("mass", "workspace", "constraints", "stiffness") if k in config.raw})
        atomic_write_text(folder / "design.toml", toml_text(tab, header=f"{config.name}: {sel.id} ({sel.role})"))
        atomic_write_text(folder / "evaluation.json", ev.to_json() + "\n")
        files = ["design.toml", "evaluation.json"]
        if config.outputs.plots:
            _torque_figure(folder / "torques.png", design, cs, f"{config.name}: {sel.id} ({sel.role})")
            files.append("torques.png")
        if config.outputs.urdf:
            from ..urdf import export_urdf

            export_urdf(design, folder / "spm.urdf")
            files.append("spm.urdf")
        if config.visualization.record:
            files.extend(_record_selected(folder, design, config, f"{config.name}: {sel.id} ({sel.role})"))
        sel_info.append(
            {
                "id": sel.id,
                "role": sel.role,
                "variables": dict(zip(names, map(float, X[sel.index]), strict=True)),
                "objectives": ev.objectives,
                "feasible": ev.feasible,
                "files": files,
            }
        )

    paper: dict[str, Any] = {}
    table5: dict[str, dict[str, Any]] = TABLE5  # type: ignore[assignment]
    for name, ref in table5.items() if config.template.is_coaxial else ():  # the paper's designs are coaxial
        ev = evaluator.evaluate_variables(ref["x"])
        paper[name] = {
            "paper": {
                "x": list(ref["x"]),
                "mass": ref["mass"],
                "mgci": ref["mgci"],
                "min_inverse_condition": ref["min_inverse_condition"],
            },
            "spm_pin": {
                "mass": ev.mass,
                "mgci": ev.mgci,
                "min_inverse_condition": ev.diagnostics.min_inverse_condition,
                "feasible": ev.feasible,
                "violated": list(ev.violated),
                "constraints": ev.constraint_values,
            },
        }
    fig11: dict[str, Any] = fig11_statistics(X, F) if bool(np.any(feas)) else {"n_designs": 0}
    if bool(np.any(feas)):
        fig11["by_family"] = fig11_by_family(X, F)
    if config.outputs.plots:
        from .. import plots

        feas_hist = history[history[:, -1] > 0.5]
        plots.pareto_plot(
            out / "pareto.png",
            F if np.any(feas) else np.zeros((0, 2)),
            feas_hist[:, columns.index("mass") : columns.index("mgci") + 1],
            {n: (p["spm_pin"]["mass"], p["spm_pin"]["mgci"], p["spm_pin"]["feasible"]) for n, p in paper.items()},
            {s["id"]: (s["objectives"]["mass"], s["objectives"]["mgci"]) for s in sel_info},
            title=f"{config.name}: Pareto front ({state.generation} generations)",
        )
        plots.scatter_matrix_plot(
            out / "scatter_matrix.png",
            np.column_stack([F, X]),
            ["m_spm [kg]", "MGCI", "alpha1 [deg]", "alpha2 [deg]", "beta [deg]", "a [m]", "R [m]", "gamma [deg]"][
                : 2 + len(names)
            ],
            title=f"{config.name}: Pareto set (Fig. 11)",
            groups=[(_FAMILY_LABELS[label], family_mask(X, label)) for label in FAMILIES]
            if bool(np.any(feas))
            else None,
        )
        plots.convergence_plot(out / "convergence.png", state.hv, config.hv_reference)

    summary = {
        "name": config.name,
        "seed": config.seed,
        "complete": bool(state.complete),
        "versions": {
            "spm_pin": __version__,
            "pymoo": pymoo.__version__,
            "pin": pinocchio.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "backend": backend_description,
        "algorithm": dataclasses.asdict(config.algorithm),
        "generations_done": state.generation,
        "evaluations": state.n_evaluations,
        "wall_time_s": state.wall_time,
        "hv_reference": list(config.hv_reference),
        "hypervolume": list(state.hv),
        "final_hypervolume": state.final_hypervolume,
        "hypervolume_population": list(state.hv_population),
        "hypervolume_solves": list(state.hv_solves),
        "hypervolume_polish": list(state.hv_polish),
        "search_evaluations": state.n_evaluations - state.solve_evaluations - state.polish_evaluations,
        "solve_evaluations": state.solve_evaluations,
        "polish_evaluations": state.polish_evaluations,
        "feasible_fraction": list(state.feasible_fraction),
        "pareto_size": int(F.shape[0]) if np.any(feas) else 0,
        "pareto_feasible": bool(np.any(feas)),
        "moment_set": config.evaluation.stiffness.moment_set,
        "gci_measure": config.evaluation.workspace.gci_measure,
        "active_constraints": list(cs.active),
        "selected": sel_info,
        "paper_designs": paper,
        "fig11": fig11,
        "template_design": design_to_table(config.template),
    }
    atomic_write_text(out / "index.html", index_html(summary, config.outputs.plots))
    atomic_write_text(out / "summary.json", json_text(summary))
    return summary


def _record_selected(folder: Any, design: Any, config: Any, title: str) -> list[str]:
    """Record a selected design along its Eq. 30 trajectory: anim.html (+ poster.png). Returns the files."""
    import logging

    from ..viz import record_design

    vis = config.visualization
    n = int(round(2.0 * np.pi * vis.fps)) + 1  # one sample per animation frame over one period
    traj = eq30_trajectory(design, vis.trajectory, n)
    png = folder / "poster.png" if vis.poster else None
    if png is not None:
        try:
            find_browser()
        except SpmError as err:
            logging.getLogger(__name__).warning("poster of %s skipped: %s", folder.name, err)
            png = None
    record_design(design, traj, folder / "anim.html", png=png, fps=vis.fps, title=title)
    return ["anim.html", "poster.png"] if png is not None else ["anim.html"]


def _torque_figure(path: Any, design: Any, cs: Any, title: str) -> None:
    from .. import plots

    curves = {}
    for which in cs.trajectories:
        try:
            res = trajectory_torques_1thread(design, which, cs.trajectory_samples, cs.external_moment)
        except SpmError:
            continue
        curves[which] = (res.t, res.tau)
    plots.torques_plot(path, curves, cs.T_max, title)
