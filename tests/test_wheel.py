"""Packaging: the wheel holds the whole package and the URDF template, and works when installed on its own.

The template lives in the top-level folder ``urdf_templates/``; pyproject.toml maps it to the package
``spm_pin.urdf_templates`` (``package-dir``) and ``spm_pin.urdf`` finds it with ``importlib.resources``,
in the editable install of the development environment as in an installed wheel.

The wheel check builds the wheel from a copy of the working tree (pip, no build isolation, no index: nothing
is downloaded), installs it without dependencies into a fresh venv without system site-packages, and
gives that venv the development environment's third-party packages through a folder of links to them
that leaves out every trace of the editable spm_pin (its dist-info, ``.pth`` file and import finder).
So spm_pin can only come from the wheel.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from spm_pin import cli
from spm_pin.urdf import TEMPLATE_PATH

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "spm_pin"
TEMPLATE = "spm_pin/urdf_templates/spm.urdf.xacro"
CONFIG = ROOT / "studies" / "wu2014-id-i.toml"
#: top-level entries of the working tree that are not copied for the build
_NOT_COPIED = {"build", "dist", "results"}


def _source_packages() -> set[str]:
    """The packages of the source tree: the folders of spm_pin/ that hold an ``__init__.py``."""
    return {
        ".".join(p.parent.relative_to(ROOT).parts) for p in PACKAGE.rglob("__init__.py") if "__pycache__" not in p.parts
    }


def _source_files() -> set[str]:
    """The package's files in the source tree, as wheel member names (``spm_pin/...``)."""
    return {
        p.relative_to(ROOT).as_posix()
        for p in PACKAGE.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    }


def _ignore(directory: str, names: list[str]) -> set[str]:
    top = Path(directory).resolve() == ROOT
    return {
        n
        for n in names
        if n == "__pycache__"
        or n.endswith(".egg-info")
        or (top and (n.startswith(".") or n in _NOT_COPIED))  # .git, .venv, caches
    }


def _env() -> dict[str, str]:
    """The environment of the subprocesses: nothing that adds to or changes their sys.path."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k
        not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PYTHONUSERBASE", "VIRTUAL_ENV", "__PYVENV_LAUNCHER__")
    }
    env["PYTHONNOUSERSITE"] = "1"
    env["PYTHONSAFEPATH"] = "1"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


def _run(cmd: list[str], cwd: Path, timeout: float = 240) -> subprocess.CompletedProcess[str]:
    res = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(cmd)} exited with {res.returncode}\n{res.stdout}\n{res.stderr}"
    return res


def _is_editable_spm_pin(entry: Path) -> bool:
    """Whether a site-packages entry belongs to the development install of spm_pin."""
    if "spm_pin" in entry.name.lower().replace("-", "_"):  # dist-info, __editable__ .pth and finder
        return True
    if entry.suffix == ".pth" and entry.is_file():
        text = entry.read_text(errors="replace")
        return "spm_pin" in text or str(ROOT) in text
    return False


# ------------------------------------------------------------------------------------------------------
# fast checks of the configuration and of the editable install
# ------------------------------------------------------------------------------------------------------


def test_pyproject_lists_every_package() -> None:
    """pyproject.toml names every package (the template's package is mapped, which `find` cannot do)."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    expected = _source_packages() | {"spm_pin.urdf_templates"}
    assert listed == expected, (
        f"not listed: {sorted(expected - listed)}, listed but absent: {sorted(listed - expected)}"
    )
    assert setuptools["package-dir"] == {"spm_pin.urdf_templates": "urdf_templates"}


def test_editable_install_finds_the_top_level_template() -> None:
    assert TEMPLATE_PATH == ROOT / "urdf_templates" / "spm.urdf.xacro"
    assert TEMPLATE_PATH.is_file()
    assert not (PACKAGE / "urdf_templates").exists(), "spm_pin/urdf_templates must not exist (the folder is mapped)"


# ------------------------------------------------------------------------------------------------------
# the wheel
# ------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel, built from a copy of the working tree (no build isolation, no index)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=_ignore, symlinks=True)
    dist = tmp / "dist"
    cmd = [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "--no-index"]
    _run([*cmd, "--wheel-dir", str(dist), str(src)], cwd=tmp)
    (whl,) = dist.glob("spm_pin-*.whl")
    return whl


@pytest.fixture(scope="module")
def fresh_venv(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A venv without system site-packages holding the wheel, and the dev environment's other packages."""
    tmp = tmp_path_factory.mktemp("fresh")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp)
    python = venv / "bin" / "python"
    cmd = [sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps", "--no-index"]
    _run([*cmd, str(wheel)], cwd=tmp)
    # the third-party packages: links to the development site-packages, less the editable spm_pin
    deps = tmp / "deps"
    deps.mkdir()
    for site_dir in dict.fromkeys(Path(sysconfig.get_paths()[k]) for k in ("purelib", "platlib")):
        for entry in site_dir.iterdir():
            if not _is_editable_spm_pin(entry) and not (deps / entry.name).exists():
                (deps / entry.name).symlink_to(entry)
    site = Path(
        _run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp).stdout.strip()
    )
    assert site.is_relative_to(venv)
    # processed after the wheel's own files are on sys.path; runs the .pth files of deps (cmeel's, for pin)
    (site / "zz_spm_pin_test_dependencies.pth").write_text(f"import site; site.addsitedir({str(deps)!r})\n")
    return venv


@pytest.mark.slow
def test_wheel_holds_every_package_and_the_template(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    assert TEMPLATE in names
    assert "spm_pin/urdf_templates/__init__.py" in names
    missing = sorted(p for p in _source_packages() if f"{p.replace('.', '/')}/__init__.py" not in names)
    assert not missing, f"packages missing from the wheel: {missing}"
    missing_files = sorted(_source_files() - names)
    assert not missing_files, f"files missing from the wheel: {missing_files}"
    assert any(n.endswith(".dist-info/entry_points.txt") for n in names)


_PROBE = """
import importlib, json, sys
import spm_pin
import spm_pin.urdf
mods = {n: importlib.import_module(n).__file__ for n in json.loads(sys.argv[1])}
print(json.dumps({
    "modules": mods,
    "template": str(spm_pin.urdf.TEMPLATE_PATH),
    "meta_path": [repr(f) for f in sys.meta_path],
    "path": sys.path,
}))
"""


@pytest.mark.slow
def test_wheel_installs_on_its_own(fresh_venv: Path, tmp_path: Path) -> None:
    """In the fresh venv every package of spm_pin, and the template, come from the installed wheel."""
    packages = sorted(_source_packages() | {"spm_pin.urdf_templates"})
    res = _run([str(fresh_venv / "bin" / "python"), "-c", _PROBE, json.dumps(packages)], cwd=tmp_path)
    probe = json.loads(res.stdout)
    site = fresh_venv.resolve()
    for name, file in probe["modules"].items():
        assert Path(file).resolve().is_relative_to(site), f"{name} imported from {file}, not from the wheel"
    template = Path(probe["template"])
    assert template.resolve().is_relative_to(site) and template.is_file()
    assert template.as_posix().endswith(TEMPLATE)
    assert not [f for f in probe["meta_path"] if "editable" in f.lower()], probe["meta_path"]
    # no other entry of sys.path holds an spm_pin (the working tree, the development site-packages)
    others = [p for p in probe["path"] if (Path(p) / "spm_pin").exists() and not Path(p).resolve().is_relative_to(site)]
    assert not others, probe["path"]


@pytest.mark.slow
def test_wheel_console_script_exports_a_urdf(fresh_venv: Path, tmp_path: Path) -> None:
    """``spm-pin urdf export`` of the installed wheel, run outside the repository, writes the same URDF."""
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(CONFIG, work / CONFIG.name)
    exe = fresh_venv / "bin" / "spm-pin"
    assert exe.read_text().splitlines()[0] == f"#!{fresh_venv / 'bin' / 'python'}"
    _run([str(exe), "urdf", "export", CONFIG.name, "-o", "X.urdf"], cwd=work)
    text = (work / "X.urdf").read_text()
    assert "<robot" in text
    assert sorted(p.name for p in work.iterdir()) == sorted([CONFIG.name, "X.urdf"])
    # the same text as the development install's
    assert cli.main(["urdf", "export", str(CONFIG), "-o", str(tmp_path / "dev.urdf")]) == 0
    assert text == (tmp_path / "dev.urdf").read_text()
