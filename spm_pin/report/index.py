"""The results folder's index page (self-contained HTML)."""

from __future__ import annotations

from typing import Any

__all__ = ["index_html"]


def index_html(summary: dict[str, Any], plots: bool) -> str:
    """The results folder's index.html: the pictures, the selected designs and links to their files."""
    import html

    esc = html.escape
    gamma = any("gamma" in s["variables"] for s in summary["selected"])
    names = ("alpha1", "alpha2", "beta", "a", "R") + (("gamma",) if gamma else ())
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
            + "".join(f"<td>{v[k]:.4g}</td>" for k in names)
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
<th>R [m]</th>{"<th>gamma [deg]</th>" if gamma else ""}<th>m_spm [kg]</th><th>MGCI</th><th>feasible</th><th>files</th>
<th>recording</th></tr>
{"".join(rows) or '<tr><td colspan="13">no feasible design</td></tr>'}
</table>
<h2>The paper's Table 5 designs re-evaluated (paper's values in brackets)</h2>
<table><tr><th>design</th><th>m_spm [kg]</th><th>MGCI</th><th>min 1/kappa</th><th>feasible</th><th>violated</th></tr>
{"".join(paper_rows)}
</table>
{pictures}
</body></html>
"""
