"""The package as pip installs it: the wheel carries the bundled models and the LICENSE,
runs from a fresh venv outside the checkout, and the sdist holds what its tests need.

``test_wheel_installs_and_runs_outside_the_checkout`` builds the wheel with ``pip wheel``
(build isolation: pip fetches the setuptools that pyproject.toml asks for from PyPI),
installs it with ``--no-deps`` into a fresh venv in a temporary directory, gives that venv
the current environment's dependencies through a ``.pth`` file (CI has no index other
than PyPI, and downloading scipy each run would be slow), and runs ``hyauto check
builtin:bouncing_ball`` and the README's Python snippet from ``/``.  It takes about 20 s,
so it runs in the default suite, as the issue asks of CI.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import tomllib
import venv
import zipfile
from pathlib import Path

import pytest

import hyauto.models
from hyauto.errors import HyautoError

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
IGNORED = shutil.ignore_patterns(".git", ".venv", "build", "__pycache__", "*.egg-info", ".hypothesis",
                                 ".pytest_cache", "runs", "results", "dist")
CLEAN_ENV = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}  # (not this checkout)


def readme_python() -> str:
    """The README's Python snippet (its one ```python block)."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 1, "the README has one Python snippet"
    return blocks[0]


def bundled_files() -> set[str]:
    return {p.name for p in (ROOT / "models").iterdir() if p.suffix in (".ha", ".q")}


# ---- metadata ------------------------------------------------------------------------


def test_license_is_an_spdx_string_with_its_file() -> None:
    project = PYPROJECT["project"]
    assert project["license"] == "MIT"
    assert project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "Copyright (c) 2026 the hyauto authors" in text
    # setuptools refuses a license classifier next to an SPDX expression
    assert not any(c.startswith("License ::") for c in project["classifiers"])
    assert project["keywords"] and "urls" not in project  # no project URLs: there are none yet


def test_setuptools_minimum_knows_spdx_license_strings() -> None:
    requires = PYPROJECT["build-system"]["requires"]
    minimum = next(int(r.split(">=")[1].split(".")[0]) for r in requires if r.startswith("setuptools"))
    assert minimum >= 77  # setuptools 77 is the first to take license = "MIT" and license-files


def test_package_list_names_every_package_of_the_tree() -> None:
    """pyproject.toml lists the packages (the models' mapping needs it): a new package
    directory must be listed too, or the wheel would lack it."""
    on_disk = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "hyauto").rglob("__init__.py")}
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert listed == on_disk | {"hyauto._models"}
    assert PYPROJECT["tool"]["setuptools"]["package-dir"] == {"hyauto._models": "models"}


def test_optional_pandas_extra() -> None:
    assert any(r.startswith("pandas") for r in PYPROJECT["project"]["optional-dependencies"]["pandas"])


# ---- hyauto.models -----------------------------------------------------------------


def test_models_names_and_paths_are_the_files_of_models_dir() -> None:
    expected = sorted(p.stem for p in (ROOT / "models").glob("*.ha"))
    assert hyauto.models.names() == expected
    for name in expected:
        assert hyauto.models.path(name) == (ROOT / "models" / f"{name}.ha").resolve()
    assert hyauto.models.path("dining_philosophers.q").read_text() == (ROOT / "models/dining_philosophers.q").read_text()


@pytest.mark.parametrize(("name", "expected"), [
    ("bouncing_bal", r"no bundled model 'bouncing_bal' \(did you mean 'bouncing_ball'\?\); the bundled models are "),
    ("../pyproject.toml", "no bundled model '../pyproject.toml'"),
    ("nothing_like_it", "no bundled model 'nothing_like_it'; the bundled models are bouncing_ball, "),
])
def test_unknown_model_names_are_errors_with_the_names(name: str, expected: str) -> None:
    with pytest.raises(HyautoError, match=expected):
        hyauto.models.path(name)


def test_models_name_must_be_text() -> None:
    with pytest.raises(HyautoError, match="a bundled model's name is a str, not int 3"):
        hyauto.models.path(3)


def run_cli(*args: str, cwd: Path | str = ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "hyauto", *args], capture_output=True, text=True, cwd=cwd, env=env)


def test_builtin_models_from_every_model_command(tmp_path: Path) -> None:
    """builtin:NAME reads the bundled file wherever a command takes a model (or query) file."""
    assert run_cli("check", "builtin:bouncing_ball", cwd=tmp_path).stdout == "ok: 1 file checked\n"
    fmt = run_cli("fmt", "builtin:thermostat", cwd=tmp_path)
    assert fmt.returncode == 0 and fmt.stdout == (ROOT / "models/thermostat.ha").read_text()
    r = run_cli("deadlock", "builtin:dining_philosophers", "--param", "N=3", "--no-progress", cwd=tmp_path)
    assert r.returncode == 1 and r.stdout.startswith("builtin:dining_philosophers N=3: deadlock found")
    r = run_cli("verify", "builtin:dining_philosophers_ordered", "-q", "builtin:dining_philosophers_ordered.q",
                "--no-progress", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    r = run_cli("render", "builtin:bouncing_ball", "-o", str(tmp_path / "ball.dot"), cwd=tmp_path)
    assert r.returncode == 0 and (tmp_path / "ball.dot").read_text().startswith("digraph")


def test_builtin_unknown_and_fmt_write_are_usage_errors(tmp_path: Path) -> None:
    r = run_cli("check", "builtin:thermostatt", cwd=tmp_path)
    assert r.returncode == 2 and "did you mean 'thermostat'?" in r.stderr
    r = run_cli("fmt", "--write", "builtin:thermostat", cwd=tmp_path)
    assert r.returncode == 2 and "not the bundled models" in r.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written, no file named builtin:thermostat


# ---- the sdist ---------------------------------------------------------------------


def _tracked() -> set[str] | None:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return None
    out = subprocess.run(["git", "ls-files"], capture_output=True, text=True, cwd=ROOT)
    return set(out.stdout.splitlines()) if out.returncode == 0 else None


def test_manifest_takes_every_tracked_file_into_the_sdist() -> None:
    """MANIFEST.in grafts the directories the tests read; every tracked file is under one
    of them or named at the top (so the unpacked sdist is the checkout minus git)."""
    tracked = _tracked()
    if tracked is None:
        pytest.skip("not a git checkout (an unpacked sdist)")
    manifest = (ROOT / "MANIFEST.in").read_text(encoding="utf-8").splitlines()
    grafted = {line.split()[1] for line in manifest if line.startswith("graft ")}
    included = {w for line in manifest if line.startswith("include ") for w in line.split()[1:]}
    top = {"pyproject.toml", "hyauto"}  # setuptools adds these (the package, pyproject) itself
    missing = [f for f in tracked if f.split("/")[0] not in grafted | included | top]
    assert missing == []


# ---- the wheel, installed elsewhere ------------------------------------------------


def _pip_wheel(source: Path, out: Path) -> Path:
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(source)],
                       capture_output=True, text=True, env={**CLEAN_ENV, "PIP_DISABLE_PIP_VERSION_CHECK": "1"})
    assert r.returncode == 0, r.stdout + r.stderr
    (wheel,) = out.glob("hyauto-*.whl")
    return wheel


def _fresh_venv(where: Path, wheel: Path) -> Path:
    """A venv with the wheel installed, the current environment's packages (the
    dependencies) visible through a .pth file; its python."""
    venv.EnvBuilder(with_pip=False).create(where)
    python = where / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                             capture_output=True, text=True, check=True).stdout.strip()
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                        "--ignore-installed", "-q", str(wheel)], capture_output=True, text=True, env=CLEAN_ENV)
    assert r.returncode == 0, r.stdout + r.stderr
    # after the install: pip would otherwise take the current environment's hyauto for this one
    deps = {sysconfig.get_path("purelib"), sysconfig.get_path("platlib")}
    Path(purelib, "dependencies.pth").write_text("\n".join(sorted(deps)) + "\n")
    return python


def test_wheel_installs_and_runs_outside_the_checkout(tmp_path: Path) -> None:
    source = tmp_path / "src"
    shutil.copytree(ROOT, source, ignore=IGNORED)  # (the build writes build/ and *.egg-info there, not here)
    wheel = _pip_wheel(source, tmp_path / "wheels")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
    assert {f"hyauto/_models/{f}" for f in bundled_files()} <= names
    assert "hyauto/lang/grammar.lark" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert not any(n.startswith(("tests/", "models/", "docs/")) for n in names)

    python = _fresh_venv(tmp_path / "venv", wheel)
    env = CLEAN_ENV
    where = subprocess.run([str(python), "-c", "import hyauto, hyauto.models; print(hyauto.__file__); "
                            "print(hyauto.models.directory())"], capture_output=True, text=True, cwd="/", env=env)
    module, models = where.stdout.split()
    assert Path(module).is_relative_to(tmp_path / "venv") and Path(models).name == "_models", where.stderr
    check = subprocess.run([str(tmp_path / "venv" / "bin" / "hyauto"), "check", "builtin:bouncing_ball"],
                           capture_output=True, text=True, cwd="/", env=env)
    assert (check.returncode, check.stdout) == (0, "ok: 1 file checked\n"), check.stderr
    snippet = subprocess.run([str(python), "-c", readme_python()], capture_output=True, text=True, cwd="/", env=env)
    assert snippet.returncode == 0, snippet.stderr
    assert snippet.stdout.splitlines()[:2] == ["Ball ['Fall']", "zeno t = 12.85058811: 1001 discrete steps in a row "
                                               "without time passing; cycle: ball.bounce"]


# ---- the sdist's own tests -----------------------------------------------------------


def _sdist(source: Path, out: Path, tools: Path) -> Path:
    """The sdist of ``source``, made by setuptools' PEP 517 hook (the setuptools that
    pyproject.toml asks for, installed into ``tools`` by pip)."""
    requires = PYPROJECT["build-system"]["requires"]
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--target", str(tools), *requires],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run([sys.executable, "-c", f"import setuptools.build_meta as b; print(b.build_sdist({str(out)!r}))"],
                       capture_output=True, text=True, cwd=source, env={**os.environ, "PYTHONPATH": str(tools)})
    assert r.returncode == 0, r.stdout + r.stderr
    return out / r.stdout.split()[-1]


@pytest.mark.slow
def test_sdist_unpacked_passes_its_tests(tmp_path: Path) -> None:
    """The unpacked sdist holds everything its default test suite reads (a few minutes)."""
    source = tmp_path / "src"
    shutil.copytree(ROOT, source, ignore=IGNORED)
    (tmp_path / "dist").mkdir()
    sdist = _sdist(source, tmp_path / "dist", tmp_path / "tools")
    with tarfile.open(sdist) as tar:
        tar.extractall(tmp_path / "unpacked", filter="data")
    (top,) = (tmp_path / "unpacked").iterdir()
    assert {f for f in bundled_files()} <= {p.name for p in (top / "models").iterdir()}
    assert (top / ".gitignore").is_file() and (top / "LICENSE").is_file()
    env = {**os.environ, "PYTHONPATH": str(top)}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
                       capture_output=True, text=True, cwd=top, env=env)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
