"""``spm-pin mount CONFIG [--json] [-o REPORT.json]``: the SPM on the host robot of the config's [mount].

    spm-pin mount CONFIG.toml                        # a text summary
    spm-pin mount CONFIG.toml --json                 # the whole report as JSON on standard output
    spm-pin mount CONFIG.toml -o mount.json          # ... written to a file (atomically)

The report (:func:`spm_pin.mount.mount_report`; docs/configuration.md, '[mount] and spm-pin mount'): the
payload at the flange (mass, COM, inertia at the SPM's home orientation), the host's static holding torques
over random host configurations against its URDF effort limits, and along the Eq. 30 trajectories the SPM's
base reaction wrench and the host's holding torques.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ._common import add_design_arguments, atomic_write_text, design_and_config

NAME = "mount"
HELP = "the SPM on a host robot ([mount]): payload at the flange, holding torques, base reaction wrench"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CONFIG (with [mount]), the design flags, --json and -o."""
    add_design_arguments(parser, config_required=True)
    parser.add_argument("--json", action="store_true", help="print the whole report as JSON")
    parser.add_argument("-o", "--output", metavar="PATH", help="also write the JSON report to PATH")


def _text(r: dict[str, Any]) -> str:
    p, s = r["payload"], r["static"]
    com = ", ".join(f"{x:.4g}" for x in p["com_m"])
    diag = ", ".join(f"{p['inertia_com_kgm2'][k][k]:.4g}" for k in range(3))
    lines = [
        f"{r['robot']} ({r['nq']['host']} joints; combined model nq = {r['nq']['combined']}), SPM base at "
        f"{r['link']} xyz = {r['xyz_m']} m, rpy = {r['rpy_deg']} deg",
        f"payload at {p['frame']} (SPM at home): mass {p['mass_kg']:.4g} kg, COM [{com}] m, inertia about the "
        f"COM diag [{diag}] kg m^2",
        f"static holding, {s['configurations']} host configurations: max effort ratio {s['max_effort_ratio']:.3f} "
        f"({s['joint']}; host alone {s['max_effort_ratio_host_alone']:.3f})",
    ]
    for which, t in r["trajectories"].items():
        if "unreachable" in t:
            lines.append(f"Eq. 30 trajectory {which}: {t['unreachable']}")
            continue
        w = t["base_wrench"]
        lines.append(
            f"Eq. 30 trajectory {which}: base wrench max {w['max_force_N']:.4g} N, {w['max_moment_Nm']:.4g} N m "
            f"(inertial {w['max_inertial_force_N']:.3g} N, {w['max_inertial_moment_Nm']:.3g} N m); max effort "
            f"ratio {t['max_effort_ratio']:.3f} ({t['joint']}, t = {t['time_s']:.3f} s), at the nominal "
            f"configuration {t['nominal']['max_effort_ratio']:.3f}"
        )
    lines.append(
        f"max effort ratio: {r['max_effort_ratio']:.3f}" + ("  (over the limits)" if r["max_effort_ratio"] > 1 else "")
    )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Compute the report, then write and print it."""
    from ..config import mount_settings
    from ..errors import ConfigError
    from ..mount import mount_report

    design, cfg = design_and_config(args)
    mount = mount_settings(cfg)
    if mount is None:
        raise ConfigError("mount", 'the config has no [mount] section (e.g. robot = "ur10")')
    report = mount_report(design, mount)
    text = json.dumps(report, indent=2, allow_nan=False) + "\n"
    if args.output:
        atomic_write_text(args.output, text)
    print(text if args.json else _text(report), end="" if args.json else "\n")
    return 0
