"""``spm-pin mjcf export``: write the closed-loop MJCF of a design (from a config file and/or design flags).

spm-pin mjcf export CONFIG.toml -o spm.xml
spm-pin mjcf export --alpha1 47.2 --alpha2 91.7 --beta 88.4 --a 0.012 --R 0.1659 -o spm.xml
spm-pin mjcf export CONFIG.toml --orientation 0 20 0 -o spm.xml   # assembled at another orientation
spm-pin mjcf export CONFIG.toml            # (or -o -) prints the MJCF on stdout
"""

from __future__ import annotations

import argparse
import math

from ._common import add_design_arguments, add_orientation_argument, design_and_config, write_output

NAME = "mjcf"
HELP = "closed-loop MJCF of a design (MuJoCo; also read by Pinocchio's MJCF parser)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``mjcf`` subcommands."""
    sub = parser.add_subparsers(dest="mjcf_command", metavar="SUBCOMMAND", required=True)
    export = sub.add_parser(
        "export",
        help="write the MJCF of a design",
        description="Write the closed-loop MJCF of a design: the URDF's bodies, the loops closed by equality "
        "constraints, a motor on each input joint, assembled at the home orientation.",
    )
    add_design_arguments(export)
    add_orientation_argument(export, "at which the mechanism is assembled (qpos0 and keyframe 'home')")
    export.add_argument(
        "-o", "--output", default="-", metavar="PATH", help="output MJCF file ('-' or omitted: standard output)"
    )


def run(args: argparse.Namespace) -> int:
    """Build the MJCF, then write it atomically (nothing is written when anything fails)."""
    from ..errors import AssemblyError, UnreachableError
    from ..mjcf import mjcf_string

    design, _cfg = design_and_config(args)
    try:
        text = mjcf_string(design, [math.radians(x) for x in args.orientation])
    except UnreachableError as err:
        raise AssemblyError(f"cannot assemble the mechanism: {err}; choose another --orientation") from None
    write_output(args.output, text)
    return 0
