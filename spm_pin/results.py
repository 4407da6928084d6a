"""The results folder of a study: config as run, Pareto set, history, summary, selected designs.

Layout (every file written atomically; ``summary.json`` is written last and marks a finished study)::

    config.toml          the config as run (CLI overrides applied)
    checkpoint.pkl       the resumable state (spm_pin.study)
    pareto.csv           the feasible non-dominated designs of the final population (of both
                         families' populations with split_families; when none is feasible, the least
                         infeasible one): variables [deg, m], objectives, g1..g7
    history.csv          every evaluated individual with its generation (columns: study.HISTORY_COLUMNS)
    summary.json         seed, versions, evaluations, wall time, hypervolume per generation, selected
                         designs, Fig. 11 statistics (of the whole front and of each family)
    pareto.png, scatter_matrix.png (points coloured by family), convergence.png
    designs/<ID-I|ID-II|ID-III>/  design.toml, evaluation.json, torques.png, spm.urdf

Selected designs (like the paper's Table 5): ID-I = the best-MGCI extreme of the front (heaviest), ID-III
= the lightest extreme, ID-II = the knee: the point of largest distance to the straight line through the
two extremes in objective space normalized to [0, 1] by the front's extremes (on a front of two points,
the one of smallest normalized sum; of one point, that point).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .evaluate import CONSTRAINT_NAMES, VARIABLE_NAMES
from .problem import FAMILY_SPLIT_DEG

__all__ = [
    "PARETO_COLUMNS",
    "toml_text",
    "csv_text",
    "non_dominated",
    "SelectedDesign",
    "select_designs",
    "fig11_statistics",
    "fig11_by_family",
    "family_mask",
    "FAMILIES",
    "json_text",
]

PARETO_COLUMNS: tuple[str, ...] = (
    ("alpha1_deg", "alpha2_deg", "beta_deg", "a_m", "R_m", "mass_kg", "mgci") + CONSTRAINT_NAMES + ("feasible",)
)


# --------------------------------------------------------------------------------------------- text formats
def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else json.dumps(key)


def toml_text(data: Mapping[str, Any], header: str = "") -> str:
    """TOML text of nested tables (str, bool, int, float, lists, tables); sub-tables as [a.b] sections."""
    lines: list[str] = [f"# {line}" for line in header.splitlines()] if header else []

    def emit(table: Mapping[str, Any], path: list[str]) -> None:
        scalars = [(k, v) for k, v in table.items() if not isinstance(v, Mapping)]
        subs = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
        if path and (scalars or not subs):
            lines.append("")
            lines.append("[" + ".".join(_key(p) for p in path) + "]")
        for k, v in scalars:
            lines.append(f"{_key(k)} = {_toml_value(v)}")
        for k, v in subs:
            emit(v, [*path, k])

    emit(data, [])
    return "\n".join(lines).lstrip("\n") + "\n"


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    v = float(value)
    if math.isnan(v):
        return ""
    return repr(v)


def csv_text(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """CSV with a header; floats with 17 significant digits (exact round trip), missing values empty."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_fmt(v) for v in row])
    return buf.getvalue()


def json_text(data: Any) -> str:
    """Indented JSON (NaN written as null)."""
    return json.dumps(_json_safe(data), indent=2, allow_nan=False) + "\n"


def _json_safe(data: Any) -> Any:
    if isinstance(data, Mapping):
        return {str(k): _json_safe(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [_json_safe(v) for v in data]
    if isinstance(data, np.ndarray):
        return _json_safe(data.tolist())
    if isinstance(data, (np.floating, float)):
        v = float(data)
        return v if math.isfinite(v) else None
    if isinstance(data, (np.integer,)):
        return int(data)
    if isinstance(data, np.bool_):
        return bool(data)
    return data


# --------------------------------------------------------------------------------------------- fronts
def non_dominated(F: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows of ``F`` (n, m), minimization, in input order."""
    F = np.asarray(F, dtype=float)
    keep = []
    for i in range(F.shape[0]):
        dominated = np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
        if not dominated:
            keep.append(i)
    return np.array(keep, dtype=int)


@dataclass(frozen=True)
class SelectedDesign:
    """One selected Pareto design: ``id`` (ID-I, ID-II, ID-III), ``role`` and its row of the front."""

    id: str
    role: str
    index: int


def select_designs(F: np.ndarray) -> list[SelectedDesign]:
    """ID-I (best MGCI), ID-II (knee), ID-III (lightest) of a front ``F`` (n, 2) = (mass, MGCI).

    See the module docstring for the knee. A front of one or two designs has no knee (and one design is
    both extremes): each design is selected once, under its first role.
    """
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    if F.shape[0] == 0:
        return []
    i_mgci = int(np.lexsort((F[:, 0], F[:, 1]))[0])
    i_mass = int(np.lexsort((F[:, 1], F[:, 0]))[0])
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    N = (F - lo) / span
    if i_mgci == i_mass:
        i_knee = i_mass
    else:
        p, q = N[i_mgci], N[i_mass]
        d = q - p
        dist = np.abs(d[0] * (N[:, 1] - p[1]) - d[1] * (N[:, 0] - p[0])) / np.hypot(d[0], d[1])
        dist[[i_mgci, i_mass]] = -1.0
        i_knee = int(np.argmax(dist)) if F.shape[0] > 2 else int(np.argmin(N.sum(axis=1)))
    chosen = [
        SelectedDesign("ID-I", "best MGCI (heaviest extreme)", i_mgci),
        SelectedDesign("ID-II", "knee of the front", i_knee),
        SelectedDesign("ID-III", "lightest extreme", i_mass),
    ]
    unique: list[SelectedDesign] = []
    for sel in chosen:
        if all(sel.index != u.index for u in unique):
            unique.append(sel)
    return unique


def fig11_statistics(X: np.ndarray, F: np.ndarray) -> dict[str, Any]:
    """The paper's Fig. 11 findings on a Pareto set: X (n, 5) deg/m, F (n, 2) = (mass, MGCI).

    Returns the correlation matrix of (mass, MGCI, alpha1, alpha2, beta, a, R), the correlations the paper
    comments on with the paper's sign, and the range of beta.
    """
    X = np.asarray(X, dtype=float).reshape(-1, 5)
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    names = ["mass", "mgci", *VARIABLE_NAMES]
    data = np.column_stack([F, X])
    out: dict[str, Any] = {"n_designs": int(X.shape[0]), "names": names}
    if X.shape[0] == 0:
        return out
    out["beta_min_deg"], out["beta_max_deg"] = float(X[:, 2].min()), float(X[:, 2].max())
    out["beta_mean_deg"] = float(X[:, 2].mean())
    if X.shape[0] < 3:
        return out
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.corrcoef(data, rowvar=False)
    out["correlation"] = [[None if not math.isfinite(v) else float(v) for v in row] for row in corr]

    def c(a: str, b: str) -> float | None:
        v = corr[names.index(a), names.index(b)]
        return float(v) if math.isfinite(v) else None

    checks = {
        "mass_mgci": (c("mass", "mgci"), -0.984, "strongly negative"),
        "mass_alpha1": (c("mass", "alpha1"), None, "negative"),
        "mass_alpha2": (c("mass", "alpha2"), None, "positive"),
        "mass_R": (c("mass", "R"), None, "positive"),
    }
    out["paper_checks"] = {}
    for key, (val, paper, expect) in checks.items():
        sign_ok = None if val is None else (val < 0 if expect.endswith("negative") else val > 0)
        out["paper_checks"][key] = {
            "value": val,
            "paper": paper if paper is not None else expect,
            "same_sign_as_paper": sign_ok,
        }
    return out


#: the two families of designs (spm_pin.problem.FamilySplitSearch); the paper's Fig. 11 is of the first
FAMILIES = ("alpha1 <= 90", "alpha1 > 90")


_SHORT = {"alpha1 <= 90": "\u03b11 \u2264 90\u00b0", "alpha1 > 90": "\u03b11 > 90\u00b0"}  # in the pictures


def family_mask(X: np.ndarray, family: str) -> np.ndarray:
    """Rows of X (n, 5) [deg, m] in ``family`` (one of FAMILIES; a design at alpha1 = 90 deg, where the families
    meet, counts as the first whichever search proposed it; a NaN alpha1 is in neither)."""
    alpha1 = np.asarray(X, dtype=float).reshape(-1, 5)[:, 0]
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, got {family!r}")
    return alpha1 <= FAMILY_SPLIT_DEG if family == FAMILIES[0] else alpha1 > FAMILY_SPLIT_DEG


def fig11_by_family(X: np.ndarray, F: np.ndarray) -> dict[str, dict[str, Any]]:
    """:func:`fig11_statistics` of each family of the Pareto set apart (the paper's front is all of the first;
    over a front of both, alpha1's correlations mix two opposite trends)."""
    X = np.asarray(X, dtype=float).reshape(-1, 5)
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    masks = {label: family_mask(X, label) for label in FAMILIES}
    return {label: fig11_statistics(X[m], F[m]) for label, m in masks.items()}


# --------------------------------------------------------------------------------------------- writing
def _pareto_indices(history: np.ndarray, X: np.ndarray) -> list[int]:
    """Row of ``history`` (last occurrence) holding each row of X exactly."""
    hx = history[:, 2:7]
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
    :class:`spm_pin.problem.StudyConfig`. Returns the summary.
    """
    import dataclasses
    import platform
    from pathlib import Path

    import pinocchio
    import pymoo

    from . import __version__
    from .atomic import atomic_write_text
    from .config import design_to_table
    from .paper import TABLE5
    from .study import HISTORY_COLUMNS, _evaluator_for

    out = Path(out)
    history = state.history
    algorithm = state.algorithm
    opt = algorithm.opt
    X = np.asarray(opt.get("X"), dtype=float).reshape(-1, 5)
    F = np.asarray(opt.get("F"), dtype=float).reshape(-1, 2)
    feas = np.asarray(opt.get("feas"), dtype=bool).ravel()
    if np.any(feas):
        X, F = X[feas], F[feas]
    else:
        X, F = X[:1], F[:1]
    order = np.lexsort((F[:, 1], F[:, 0]))
    X, F = X[order], F[order]
    rows = history[_pareto_indices(history, X)]
    c0 = HISTORY_COLUMNS.index("g1")
    pareto_rows = [[*x, *f, *row[c0 : c0 + 7], bool(row[-1])] for x, f, row in zip(X, F, rows, strict=True)]
    atomic_write_text(out / "pareto.csv", csv_text(PARETO_COLUMNS, pareto_rows))
    if config.outputs.history:
        hist_rows = [[int(r[0]), int(r[1]), *r[2:-1], bool(r[-1])] for r in history]
        atomic_write_text(out / "history.csv", csv_text(HISTORY_COLUMNS, hist_rows))

    evaluator = _evaluator_for(config.evaluation, config.template)
    cs = config.evaluation.constraints
    selected = select_designs(F) if bool(np.any(feas)) else []
    sel_info: list[dict[str, Any]] = []
    for sel in selected:
        ev = evaluator.evaluate_variables(X[sel.index])
        design = evaluator.design(X[sel.index])
        folder = out / "designs" / sel.id
        tab = {
            "design": {
                **dict(zip(VARIABLE_NAMES, map(float, X[sel.index]), strict=True)),
                "working_mode": list(design.working_mode),
            }
        }
        atomic_write_text(folder / "design.toml", toml_text(tab, header=f"{config.name}: {sel.id} ({sel.role})"))
        atomic_write_text(folder / "evaluation.json", ev.to_json() + "\n")
        files = ["design.toml", "evaluation.json"]
        if config.outputs.plots:
            _torque_figure(folder / "torques.png", design, cs, f"{config.name}: {sel.id} ({sel.role})")
            files.append("torques.png")
        if config.outputs.urdf:
            from .urdf import export_urdf

            export_urdf(design, folder / "spm.urdf")
            files.append("spm.urdf")
        if config.visualization.record:
            files.extend(_record_selected(folder, design, config, f"{config.name}: {sel.id} ({sel.role})"))
        sel_info.append(
            {
                "id": sel.id,
                "role": sel.role,
                "variables": dict(zip(VARIABLE_NAMES, map(float, X[sel.index]), strict=True)),
                "objectives": ev.objectives,
                "feasible": ev.feasible,
                "files": files,
            }
        )

    paper: dict[str, Any] = {}
    table5: dict[str, dict[str, Any]] = TABLE5  # type: ignore[assignment]
    for name, ref in table5.items():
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
        from . import plots

        feas_hist = history[history[:, -1] > 0.5]
        plots.pareto_plot(
            out / "pareto.png",
            F if np.any(feas) else np.zeros((0, 2)),
            feas_hist[:, 7:9],
            {n: (p["spm_pin"]["mass"], p["spm_pin"]["mgci"], p["spm_pin"]["feasible"]) for n, p in paper.items()},
            {s["id"]: (s["objectives"]["mass"], s["objectives"]["mgci"]) for s in sel_info},
            title=f"{config.name}: Pareto front ({state.generation} generations)",
        )
        plots.scatter_matrix_plot(
            out / "scatter_matrix.png",
            np.column_stack([F, X]),
            ["m_spm [kg]", "MGCI", "alpha1 [deg]", "alpha2 [deg]", "beta [deg]", "a [m]", "R [m]"],
            title=f"{config.name}: Pareto set (Fig. 11)",
            groups=[(_SHORT[label], family_mask(X, label)) for label in FAMILIES] if bool(np.any(feas)) else None,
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
        "final_hypervolume": state.hv[-1] if state.hv else 0.0,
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

    from .dynamics import eq30_trajectory
    from .errors import SpmError
    from .render import find_browser
    from .viz import record_design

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


def index_html(summary: dict[str, Any], plots: bool) -> str:
    """The results folder's index.html: the pictures, the selected designs and links to their files."""
    import html

    esc = html.escape
    rows = []
    for s in summary["selected"]:
        v, o = s["variables"], s["objectives"]
        links = " ".join(f'<a href="designs/{esc(s["id"])}/{esc(f)}">{esc(f)}</a>' for f in s["files"])
        poster = (
            f'<a href="designs/{esc(s["id"])}/anim.html"><img class="thumb" src="designs/{esc(s["id"])}/poster.png"'
            f' alt="{esc(s["id"])}"></a>'
            if "poster.png" in s["files"]
            else ""
        )
        rows.append(
            "<tr>"
            f"<td>{esc(s['id'])}</td><td>{esc(s['role'])}</td>"
            + "".join(f"<td>{v[k]:.4g}</td>" for k in ("alpha1", "alpha2", "beta", "a", "R"))
            + f"<td>{o['mass']:.3f}</td><td>{o['mgci']:.4f}</td><td>{'yes' if s['feasible'] else 'no'}</td>"
            f"<td>{links}</td><td>{poster}</td></tr>"
        )
    paper_rows = []
    for name, p in summary.get("paper_designs", {}).items():
        sp, pp = p["spm_pin"], p["paper"]
        paper_rows.append(
            f"<tr><td>{esc(name)}</td><td>{sp['mass']:.3f} ({pp['mass']:.3f})</td>"
            f"<td>{sp['mgci']:.3f} ({pp['mgci']:.3f})</td>"
            f"<td>{sp['min_inverse_condition']:.3f} ({pp['min_inverse_condition']:.3f})</td>"
            f"<td>{'yes' if sp['feasible'] else 'no'}</td><td>{esc(', '.join(sp['violated']))}</td></tr>"
        )
    pictures = (
        "".join(
            f'<figure><img src="{f}" alt="{f}"><figcaption>{c}</figcaption></figure>'
            for f, c in (
                ("pareto.png", "Pareto front (paper Fig. 8)"),
                ("scatter_matrix.png", "scatter matrix of the Pareto set (paper Fig. 11)"),
                ("convergence.png", "hypervolume per generation"),
            )
        )
        if plots
        else ""
    )
    hv = summary.get("final_hypervolume", 0.0)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(summary["name"])}: spm_pin study</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }}
figure {{ display: inline-block; margin: 0.5em; }} figure img {{ max-width: 46em; border: 1px solid #ddd; }}
img.thumb {{ height: 8em; }}
</style></head><body>
<h1>{esc(summary["name"])}</h1>
<p>seed {summary["seed"]}, {summary["generations_done"]} generations, {summary["evaluations"]} evaluations in
{summary["wall_time_s"]:.1f} s on {esc(str(summary.get("backend", "")))}; {summary["pareto_size"]} Pareto designs;
hypervolume {hv:.4f} (reference {esc(str(summary["hv_reference"]))}); moment set "{esc(summary["moment_set"])}".
Files: <a href="pareto.csv">pareto.csv</a>, <a href="history.csv">history.csv</a>,
<a href="summary.json">summary.json</a>, <a href="config.toml">config.toml</a>.</p>
<h2>Selected designs</h2>
<table><tr><th>id</th><th>role</th><th>alpha1 [deg]</th><th>alpha2 [deg]</th><th>beta [deg]</th><th>a [m]</th>
<th>R [m]</th><th>m_spm [kg]</th><th>MGCI</th><th>feasible</th><th>files</th><th>recording</th></tr>
{"".join(rows) or '<tr><td colspan="12">no feasible design</td></tr>'}
</table>
<h2>The paper's Table 5 designs re-evaluated (paper's values in brackets)</h2>
<table><tr><th>design</th><th>m_spm [kg]</th><th>MGCI</th><th>min 1/kappa</th><th>feasible</th><th>violated</th></tr>
{"".join(paper_rows)}
</table>
{pictures}
</body></html>
"""


def _torque_figure(path: Any, design: Any, cs: Any, title: str) -> None:
    from . import plots
    from .errors import SpmError
    from .evaluate import trajectory_torques_1thread

    curves = {}
    for which in (1, 2):
        try:
            res = trajectory_torques_1thread(design, which, cs.trajectory_samples, cs.external_moment)
        except SpmError:
            continue
        curves[which] = (res.t, res.tau)
    plots.torques_plot(path, curves, cs.T_max, title)
