"""The README's commands are real: every ``spm-pin ...`` line of its shell blocks parses with the CLI, and the
files it names exist."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from spm_pin.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
LINES = [ln.strip() for b in BLOCKS for ln in b.splitlines() if ln.strip().startswith("spm-pin ")]


def test_readme_has_commands() -> None:
    assert len(LINES) >= 10


@pytest.mark.parametrize("line", LINES)
def test_readme_command_parses(line: str) -> None:
    argv = shlex.split(line.split("#")[0])[1:]
    args = build_parser().parse_args(argv)
    assert callable(args._run)
    for token in argv:
        if token.startswith("studies/"):
            assert (ROOT / token).is_file(), token


def test_readme_python_scripts_exist() -> None:
    for script in set(re.findall(r"python (benchmarks/\w+\.py)", README)):
        assert (ROOT / script).is_file(), script
