"""Figures of a study (matplotlib, Agg backend): Pareto front (paper Fig. 8), scatter matrix (Fig. 11),
convergence (hypervolume per generation) and actuator torques along Eq. 30 (Fig. 10).

Every function writes one PNG atomically and returns its path; inputs are plain arrays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .atomic import atomic_write  # noqa: E402

__all__ = ["pareto_plot", "scatter_matrix_plot", "convergence_plot", "torques_plot"]

_DPI = 110


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)

    def write(tmp: Path) -> None:
        fig.savefig(tmp, format="png", dpi=_DPI)

    try:
        atomic_write(path, write)
    finally:
        plt.close(fig)
    return path


def pareto_plot(
    path: str | Path,
    front: np.ndarray,
    others: np.ndarray | None = None,
    paper: Mapping[str, tuple[float, float, bool]] | None = None,
    selected: Mapping[str, tuple[float, float]] | None = None,
    title: str = "Pareto front",
) -> Path:
    """Front (mass [kg], MGCI) as in the paper's Fig. 8.

    Args:
        front: (n, 2) Pareto objectives; others: (m, 2) other feasible evaluations (grey);
        paper: name -> (mass, MGCI, feasible) of the paper's Table 5 designs as re-evaluated by spm_pin;
        selected: id -> (mass, MGCI) of the selected designs.
    """
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    # zoom on the front: the mass axis spans the front and the marked designs, plus 1.5 times that span
    marked = [tuple(front[i]) for i in range(len(front))]
    marked += [(m, g) for m, g, _ in (paper or {}).values()] + list((selected or {}).values())
    xlim: tuple[float, float] | None = None
    if marked:
        pts = np.asarray(marked, dtype=float)
        lo, hi = float(pts[:, 0].min()), float(pts[:, 0].max())
        span = max(hi - lo, 0.05 * max(abs(hi), 1.0))
        xlim = (lo - 0.25 * span, hi + 1.5 * span)
    if others is not None and len(others):
        beyond = int(np.sum(others[:, 0] > xlim[1])) if xlim is not None else 0
        label = "feasible evaluations" + (f" ({beyond} heavier, beyond the axis)" if beyond else "")
        ax.scatter(others[:, 0], others[:, 1], s=6, c="0.8", label=label)
        if beyond and xlim is not None:
            ax.set_xlim(*xlim)
            shown = np.concatenate([others[others[:, 0] <= xlim[1]], pts])[:, 1]
            pad = 0.05 * max(float(shown.max() - shown.min()), 1e-3)
            ax.set_ylim(float(shown.min()) - pad, float(shown.max()) + pad)
    if len(front):
        order = np.argsort(front[:, 0])
        ax.plot(front[order, 0], front[order, 1], "o-", ms=4, lw=1, color="tab:blue", label="spm_pin Pareto front")
    for name, (m, g, feas) in (paper or {}).items():
        ax.scatter([m], [g], marker="s", s=50, facecolors="none" if not feas else "tab:red", edgecolors="tab:red")
        ax.annotate(
            f"paper {name}" + ("" if feas else " (infeasible here)"),
            (m, g),
            textcoords="offset points",
            xytext=(6, 4),
            fontsize=8,
            color="tab:red",
        )
    for name, (m, g) in (selected or {}).items():
        ax.scatter([m], [g], marker="*", s=120, color="tab:orange", zorder=5)
        ax.annotate(name, (m, g), textcoords="offset points", xytext=(6, -12), fontsize=8, color="tab:orange")
    ax.set_xlabel("$m_{spm}$ [kg]")
    ax.set_ylabel("MGCI")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def scatter_matrix_plot(
    path: str | Path,
    data: np.ndarray,
    names: Sequence[str],
    title: str = "",
    groups: Sequence[tuple[str, np.ndarray]] | None = None,
) -> Path:
    """Fig. 11: scatter plots above the diagonal, correlation coefficients below, densities on it.

    data: (n, k) columns named ``names`` (e.g. mass, MGCI and the five design variables). groups: optional
    (label, row mask) pairs (the families of designs). When at least two groups have rows, the points are
    coloured by group (rows in no group in grey) and below the diagonal each such group's correlation is
    written under that of all the points; otherwise the plot is as without groups. Correlations need >= 3
    points ("n/a" below that, as in :func:`spm_pin.study.fig11_statistics`).
    """
    data = np.asarray(data, dtype=float)
    n, k = data.shape
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")
    shown: list[tuple[str, np.ndarray]] = []
    for label, mask in groups or []:
        m = np.asarray(mask, dtype=bool).ravel()
        if m.shape != (n,):
            raise ValueError(f"group {label!r}: a mask of {m.size} rows for {n} points")
        if np.any(m):
            shown.append((label, m))
    if len(shown) > 1:
        rest = ~np.logical_or.reduce([m for _, m in shown])
        if np.any(rest):
            shown.append(("other", rest))
    fig, axes = plt.subplots(k, k, figsize=(1.45 * k + 1.0, 1.45 * k + 1.0), squeeze=False)

    def corr_of(rows: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.corrcoef(rows, rowvar=False) if rows.shape[0] >= 3 else np.full((k, k), np.nan)

    def colour(g: int) -> str:
        return "0.55" if shown[g][0] == "other" else colours[g % len(colours)]

    corr = corr_of(data)
    group_corr = [corr_of(data[m]) for _, m in shown] if len(shown) > 1 else []
    for i in range(k):
        for j in range(k):
            ax = axes[i, j]
            ax.tick_params(labelsize=6)
            if i < j:
                if len(shown) > 1:
                    for g, (label, m) in enumerate(shown):
                        ax.scatter(data[m, j], data[m, i], s=4, color=colour(g), label=label)
                else:
                    ax.scatter(data[:, j], data[:, i], s=4, color="tab:blue")
            elif i > j:
                lines: list[tuple[str, float, str | None]] = [
                    ("all" if group_corr else "", corr[i, j], "k" if group_corr else None)
                ]
                if group_corr:  # one per group shown
                    lines += [
                        (name, c[i, j], colour(g))
                        for g, ((name, _), c) in enumerate(zip(shown, group_corr, strict=True))
                    ]
                for n_line, (tag, val, tint) in enumerate(lines):
                    text = "n/a" if not np.isfinite(val) else f"{val:.3f}"
                    ax.text(
                        0.5,
                        0.5 + 0.24 * ((len(lines) - 1) / 2 - n_line),
                        f"{tag} {text}".strip() if len(lines) > 1 else text,
                        ha="center",
                        va="center",
                        fontsize=10 if len(lines) == 1 else 6.5,
                        transform=ax.transAxes,
                        color=tint or ("tab:red" if np.isfinite(val) and val < 0 else "tab:blue"),
                    )
                ax.set_xticks([])
                ax.set_yticks([])
            else:
                col = data[:, i]
                if col.size and np.ptp(col) > 0:
                    ax.hist(col, bins=min(15, max(3, col.size // 2)), density=True, color="0.6")
                else:
                    ax.text(
                        0.5,
                        0.5,
                        "constant" if col.size else "empty",
                        ha="center",
                        va="center",
                        transform=ax.transAxes,
                        fontsize=7,
                    )
                ax.set_yticks([])
            if i == k - 1:
                ax.set_xlabel(names[j], fontsize=8)
            if j == 0:
                ax.set_ylabel(names[i], fontsize=8)
    if len(shown) > 1 and k > 1:
        handles, labels = axes[0, k - 1].get_legend_handles_labels()
        fig.legend(handles, labels, loc="upper left", fontsize=8, markerscale=3, frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def convergence_plot(path: str | Path, hv: Sequence[float], reference: Sequence[float]) -> Path:
    """Hypervolume of the feasible front after each generation."""
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    gens = np.arange(1, len(hv) + 1)
    ax.plot(gens, hv, "-", color="tab:blue")
    ax.set_xlabel("generation")
    ax.set_ylabel("hypervolume")
    ax.set_title(f"Convergence (reference point mass {reference[0]:g} kg, MGCI {reference[1]:g})")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def torques_plot(
    path: str | Path,
    curves: Mapping[int, tuple[np.ndarray, np.ndarray]],
    T_max: float,
    title: str = "",
) -> Path:
    """Fig. 10: actuator torques tau_a (Eq. 18) of the three legs along each Eq. 30 trajectory.

    curves: trajectory (1 or 2) -> (t (n,) [s], tau (n, 3) [N m]); a missing trajectory is shown as such.
    """
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    for ax, which in zip(axes, (1, 2), strict=True):
        if which in curves:
            t, tau = curves[which]
            for leg in range(3):
                ax.plot(t, tau[:, leg], label=f"actuator {leg + 1}")
        else:
            ax.text(0.5, 0.5, "trajectory not reachable", ha="center", va="center", transform=ax.transAxes)
        ax.axhline(T_max, ls="--", color="0.4", lw=0.8)
        ax.axhline(-T_max, ls="--", color="0.4", lw=0.8, label=f"$\\pm T_{{max}}$ = {T_max:g} N m")
        ax.set_ylabel("torque [N m]")
        ax.set_title(f"trajectory {which} (Eq. 30)", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)
