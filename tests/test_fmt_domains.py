"""``hyauto fmt`` and the domains of ints (issue #21, item 5): a domain the printer cannot
print back is an error of the model, with its position, never "a bug in the printer"."""

from __future__ import annotations

import pytest

from hyauto.cli import main


@pytest.mark.parametrize("text, hint", [("shared int m in (0, 3) = 1\n", ""),
                                        ("shared int n in [0, 3] = 1\n", ": write 'in 0..3'")])
def test_fmt_reports_an_int_interval_as_a_model_error(tmp_path, capsys, text, hint):
    path = tmp_path / "m.ha"
    path.write_text(text)
    assert main(["fmt", str(path)]) == 2
    err = capsys.readouterr().err
    name = text.split()[2]
    assert f"m.ha:1:17: error: int '{name}' takes a range 'lo..hi' (both ends included), not an interval{hint}" in err
    assert "printer" not in err
    assert err.splitlines()[-1].strip().startswith("^")  # the caret under the interval
    assert path.read_text() == text


def test_fmt_prints_a_reals_range_as_its_closed_interval(tmp_path, capsys):
    path = tmp_path / "m.ha"
    path.write_text("shared real r in 0..3 = 1\n")
    assert main(["fmt", str(path)]) == 0
    assert capsys.readouterr().out.startswith("shared real r in [0, 3] = 1\n")
