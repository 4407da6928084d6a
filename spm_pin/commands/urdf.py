"""``spm-pin urdf export``: write the URDF of a design (from a config file and/or design flags).

spm-pin urdf export CONFIG.toml -o spm.urdf
spm-pin urdf export --alpha1 47.2 --alpha2 91.7 --beta 88.4 --a 0.012 --R 0.1659 -o spm.urdf
spm-pin urdf export CONFIG.toml            # (or -o -) prints the URDF on stdout

With a [mount] section the URDF is that of the SPM on its host robot (spm_pin.mount.combined_urdf).
"""

from __future__ import annotations

import argparse

from ._common import add_design_arguments, design_and_config, write_output

NAME = "urdf"
HELP = "URDF of a design (xacro template urdf_templates/spm.urdf.xacro)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``urdf`` subcommands."""
    sub = parser.add_subparsers(dest="urdf_command", metavar="SUBCOMMAND", required=True)
    export = sub.add_parser("export", help="write the URDF of a design", description="Write the URDF of a design.")
    add_design_arguments(export)
    export.add_argument(
        "-o", "--output", default="-", metavar="PATH", help="output URDF file ('-' or omitted: standard output)"
    )


def run(args: argparse.Namespace) -> int:
    """Render the URDF, then write it atomically (nothing is written when anything fails)."""
    from ..config import mount_settings
    from ..kinematics import require_assembly
    from ..mount import combined_urdf
    from ..urdf import urdf_string

    design, cfg = design_and_config(args)
    mount = mount_settings(cfg)
    require_assembly(design)
    text = urdf_string(design) if mount is None else combined_urdf(design, mount)
    write_output(args.output, text)
    return 0
