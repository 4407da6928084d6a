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


PYTHON_BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_readme_quickstart_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    """The quickstart runs as printed, from an empty folder, and does what it says."""
    assert len(PYTHON_BLOCKS) == 1
    monkeypatch.chdir(tmp_path)
    exec(compile(PYTHON_BLOCKS[0], "README.md", "exec"), {"__name__": "__readme__"})
    out = capsys.readouterr().out
    assert "mass 8.883 kg" in out  # Table 5 reports 8.882 kg for ID-I (6 mm plate: docs/model.md, 'Derived model')
    urdf = (tmp_path / "spm.urdf").read_text(encoding="utf-8")
    assert "<robot" in urdf and urdf.count("<joint") >= 9
    assert "torques (200, 3)" in out


DOC_REFERENCE = re.compile(r"docs/(\w+\.md), '([^']+)'")
SOURCES = [
    p
    for d in ("spm_pin", "tests", "studies", "urdf_templates", "benchmarks")
    for p in (ROOT / d).rglob("*")
    if p.suffix in (".py", ".toml", ".xacro", ".md", ".sh")
]


def _headings(doc: Path) -> set[str]:
    return {m.group(1).strip() for m in re.finditer(r"^#{1,6} (.+)$", doc.read_text(encoding="utf-8"), flags=re.M)}


def test_references_into_docs_name_real_sections() -> None:
    """Every "docs/<file>.md, '<section>'" in code, tests, studies, templates names a heading of that file."""
    refs = [
        (p, m.group(1), " ".join(m.group(2).split()))
        for p in SOURCES
        for m in DOC_REFERENCE.finditer(p.read_text(encoding="utf-8"))
    ]
    assert len(refs) >= 10
    missing = [
        f"{p.relative_to(ROOT)}: docs/{doc}, '{sec}'"
        for p, doc, sec in refs
        if not (ROOT / "docs" / doc).is_file() or sec not in _headings(ROOT / "docs" / doc)
    ]
    assert missing == []


def test_nothing_refers_outside_the_repository() -> None:
    outside = ("DESIGN" + ".md", "CONVENTIONS" + "-internal", ".." + "/shared")  # split: this file is searched too
    pattern = re.compile("|".join(re.escape(x) for x in outside))
    files = [*SOURCES, ROOT / "README.md", *(ROOT / "docs").glob("*.md")]
    bad = [str(p.relative_to(ROOT)) for p in files if pattern.search(p.read_text(encoding="utf-8"))]
    assert bad == []
