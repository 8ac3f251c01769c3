"""The setup entry points: .ci/run, the Makefile and scripts/ensure_graphviz.sh.

These guard the README's promise that `make demo` and `make test` work on a
fresh machine: the scripts must parse, CI must run exactly `make test`, and
the Graphviz installer must install `dot` when it can and carry on (exit 0,
with advice) when it cannot.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CI_RUN = ROOT / ".ci" / "run"
ENSURE_GRAPHVIZ = ROOT / "scripts" / "ensure_graphviz.sh"
BASH = shutil.which("bash")
MAKE = shutil.which("make")

needs_bash = pytest.mark.skipif(BASH is None, reason="bash is not installed")
needs_make = pytest.mark.skipif(MAKE is None, reason="make is not installed")


def test_ci_run_is_executable_and_runs_make_test() -> None:
    assert CI_RUN.stat().st_mode & stat.S_IXUSR, ".ci/run must be executable"
    lines = [line.strip() for line in CI_RUN.read_text().splitlines()]
    assert lines[0].startswith("#!") and "bash" in lines[0]
    assert "set -euo pipefail" in lines
    commands = [line for line in lines if line and not line.startswith("#")]
    # The last command is the README's test command, and its status is CI's.
    assert commands[-1].split("<")[0].strip() == "make test"


@needs_bash
@pytest.mark.parametrize("script", [CI_RUN, ENSURE_GRAPHVIZ], ids=lambda p: p.name)
def test_shell_scripts_parse(script: Path) -> None:
    result = subprocess.run([BASH, "-n", str(script)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


@needs_make
@pytest.mark.parametrize(
    ("target", "expected"),
    [
        ("test", ["-m pytest -q"]),
        ("demo", ["hyauto check models/*.ha", "hyauto render", "hyauto fmt --check"]),
        ("test-slow", ["-m pytest -q -m slow"]),
        ("bench", ["-m benchmark tests/benchmarks"]),
    ],
)
def test_make_targets_dry_run(target: str, expected: list[str]) -> None:
    result = subprocess.run(
        [MAKE, "-n", "-C", str(ROOT), target], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    for fragment in expected:
        assert fragment in result.stdout, f"{fragment!r} not in `make -n {target}`"
    assert "ensure_graphviz.sh" in result.stdout  # every target sets up first


def test_gitignore_keeps_generated_files_out() -> None:
    ignored = set((ROOT / ".gitignore").read_text().split())
    for entry in [".venv/", "build/", "runs/", "results/", "__pycache__/", ".pytest_cache/"]:
        assert entry in ignored


# --- scripts/ensure_graphviz.sh against a fake system ----------------------
# The script runs with PATH limited to a directory of stand-ins, so these
# tests never touch the real package manager.


def _fake_bin(
    tmp_path: Path, *, dot: bool, apt_get: bool, sudo: bool, uid: int = 0
) -> Path:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    real_env = shutil.which("env")
    if real_env is None:
        pytest.skip("env is not installed")
    (bin_dir / "env").symlink_to(real_env)

    def script(name: str, body: str) -> None:
        path = bin_dir / name
        path.write_text(f"#!{sys.executable}\n{body}")
        path.chmod(0o755)

    script("id", f"print({uid})\n")  # the script only asks `id -u`

    dot_body = "print('dot - graphviz version fake')\n"
    if dot:
        script("dot", dot_body)
    if apt_get:
        # Log each call with the DEBIAN_FRONTEND it saw; `install graphviz`
        # "installs" a fake dot next to itself.
        script(
            "apt-get",
            "import os, sys, pathlib\n"
            "here = pathlib.Path(sys.argv[0]).parent\n"
            "with open(here.parent / 'apt.log', 'a') as log:\n"
            "    log.write(os.environ.get('DEBIAN_FRONTEND', '-') + ' '"
            " + ' '.join(sys.argv[1:]) + '\\n')\n"
            "if 'install' in sys.argv and 'graphviz' in sys.argv:\n"
            "    dot = here / 'dot'\n"
            f"    dot.write_text('#!{sys.executable}\\n' + {dot_body!r})\n"
            "    dot.chmod(0o755)\n",
        )
    if sudo:
        script(
            "sudo",
            "import os, sys\n"
            "args = [a for a in sys.argv[1:] if a != '-n']\n"
            "os.execvp(args[0], args)\n",
        )
    return bin_dir


def _run_ensure(bin_dir: Path, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [BASH, str(ENSURE_GRAPHVIZ)],
        env={"PATH": str(bin_dir), "HOME": str(bin_dir.parent), **env},
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=60,
    )


def _apt_log(bin_dir: Path) -> list[str]:
    log = bin_dir.parent / "apt.log"
    return log.read_text().splitlines() if log.exists() else []


@needs_bash
def test_ensure_graphviz_does_nothing_when_dot_is_present(tmp_path: Path) -> None:
    bin_dir = _fake_bin(tmp_path, dot=True, apt_get=True, sudo=True)
    result = _run_ensure(bin_dir)
    assert result.returncode == 0, result.stderr
    assert "Graphviz found" in result.stdout
    assert _apt_log(bin_dir) == []


@needs_bash
@pytest.mark.parametrize(
    ("uid", "sudo"), [(0, False), (1000, True)], ids=["root", "user-with-sudo"]
)
def test_ensure_graphviz_installs_with_apt_noninteractively(
    tmp_path: Path, uid: int, sudo: bool
) -> None:
    bin_dir = _fake_bin(tmp_path, dot=False, apt_get=True, sudo=sudo, uid=uid)
    if sudo:
        # Record that apt went through sudo, and with -n (never prompt).
        (bin_dir / "sudo").write_text(
            f"#!{sys.executable}\n"
            "import os, sys\n"
            "open(os.path.join(os.path.dirname(sys.argv[0]), '..', 'sudo.log'), 'a')"
            ".write(' '.join(sys.argv[1:]) + '\\n')\n"
            "args = [a for a in sys.argv[1:] if a != '-n']\n"
            "os.execvp(args[0], args)\n"
        )
    result = _run_ensure(bin_dir)
    assert result.returncode == 0, result.stderr
    assert "Graphviz installed" in result.stdout
    if sudo:
        sudo_calls = (tmp_path / "sudo.log").read_text().splitlines()
        assert len(sudo_calls) == 2 and all(c.startswith("-n ") for c in sudo_calls)
    calls = _apt_log(bin_dir)
    assert len(calls) == 2
    assert calls[0].startswith("noninteractive ") and calls[0].endswith(" update")
    assert calls[1].startswith("noninteractive ") and calls[1].endswith(" install -y graphviz")


@needs_bash
@pytest.mark.parametrize(
    ("apt_get", "env"),
    [(False, {}), (True, {"HYAUTO_SKIP_APT": "1"})],
    ids=["no-apt-get", "skip-requested"],
)
def test_ensure_graphviz_continues_with_advice_when_it_cannot_install(
    tmp_path: Path, apt_get: bool, env: dict[str, str]
) -> None:
    bin_dir = _fake_bin(tmp_path, dot=False, apt_get=apt_get, sudo=True)
    result = _run_ensure(bin_dir, **env)
    assert result.returncode == 0, "a missing dot must not stop the build"
    assert "apt-get install graphviz" in result.stderr
    assert ".dot" in result.stderr
    assert _apt_log(bin_dir) == []
    assert not (bin_dir / "dot").exists()


@needs_bash
def test_ensure_graphviz_gives_up_without_root_or_sudo(tmp_path: Path) -> None:
    bin_dir = _fake_bin(tmp_path, dot=False, apt_get=True, sudo=False, uid=1000)
    result = _run_ensure(bin_dir)
    assert result.returncode == 0
    assert "sudo" in result.stderr and "apt-get install graphviz" in result.stderr
    assert _apt_log(bin_dir) == []


@needs_bash
def test_ensure_graphviz_continues_when_apt_fails(tmp_path: Path) -> None:
    bin_dir = _fake_bin(tmp_path, dot=False, apt_get=False, sudo=True)
    failing = bin_dir / "apt-get"
    failing.write_text("#!/bin/sh\nexit 100\n")
    failing.chmod(0o755)
    result = _run_ensure(bin_dir)
    assert result.returncode == 0
    assert "failed" in result.stderr and "apt-get install graphviz" in result.stderr


@pytest.mark.skipif(os.name != "posix", reason="POSIX permissions")
def test_ensure_graphviz_is_executable() -> None:
    assert os.access(ENSURE_GRAPHVIZ, os.X_OK)
