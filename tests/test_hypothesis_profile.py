"""The suite's Hypothesis profiles (tests/conftest.py): under CI the same examples on
every run, elsewhere new ones."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

DRAWS = '''
from hypothesis import given, settings, strategies as st

@settings(max_examples=20)
@given(st.floats(allow_nan=False), st.text())
def test_draw(x, s):
    with open("draws.txt", "a") as out:
        out.write(repr((x, s)) + "\\n")
'''


def _draws(tmp_path: Path, name: str, **env: str) -> str:
    where = tmp_path / name
    where.mkdir()
    shutil.copy(Path(__file__).with_name("conftest.py"), where / "conftest.py")
    (where / "test_draws.py").write_text(DRAWS)
    clean = {k: v for k, v in os.environ.items() if k not in ("CI", "HYAUTO_HYPOTHESIS_PROFILE")}
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_draws.py"],
                   cwd=where, env={**clean, **env}, check=True, capture_output=True)
    return (where / "draws.txt").read_text()


def test_ci_runs_draw_the_same_examples(tmp_path):
    # (Hypothesis releases since about 6.100 do this by themselves under CI; the profile makes
    # it hold for the older ones pyproject admits: test_the_profile_can_be_chosen_by_hand is
    # the one that needs tests/conftest.py)
    first = _draws(tmp_path, "a", CI="true")
    assert first.count("\n") >= 20
    assert _draws(tmp_path, "b", CI="true") == first


def test_other_runs_draw_new_examples(tmp_path):
    assert _draws(tmp_path, "a") != _draws(tmp_path, "b")


def test_the_profile_can_be_chosen_by_hand(tmp_path):
    assert _draws(tmp_path, "a", HYAUTO_HYPOTHESIS_PROFILE="ci") == _draws(tmp_path, "b", CI="true")
