"""``hyauto check``: exit codes, the text and JSON reports, several files, ``--param``."""

from __future__ import annotations

import json

import pytest

from hyauto.cli import main

GOOD = """\
param tau = 2.0
const N = 2
shared int k[N] = 0
automaton A {
    clock c = 0
    initial mode X { invariant c <= tau }
    edge X -> X when c >= tau do c := 0, k[0] := k[1]
}
system { a: A() }
"""

WARNED = """\
channel lonely
automaton A {
    initial mode X {}
    mode Island {}
}
system { a: A() }
"""

BROKEN = """\
automaton A {
    initial mode X {}
    edge X -> Y
}
system { a: A() }
"""


@pytest.fixture
def files(tmp_path):
    out = {}
    for name, text in [("good.ha", GOOD), ("warned.ha", WARNED), ("broken.ha", BROKEN)]:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        out[name] = str(path)
    return out


def test_a_good_file_exits_0(files, capsys):
    assert main(["check", files["good.ha"]]) == 0
    out, err = capsys.readouterr()
    assert out == "ok: 1 file checked\n"
    assert err == ""


def test_warnings_exit_0_and_are_listed(files, capsys):
    assert main(["check", files["warned.ha"]]) == 0
    out, err = capsys.readouterr()
    assert out == "ok: 1 file checked (2 warnings)\n"
    path = files["warned.ha"]
    assert f"{path}:1:9: warning: channel 'lonely' is never used\n" in err
    assert f"{path}:4:10: warning: mode 'Island' of 'A' is unreachable from initial mode 'X'\n" in err


def test_an_error_exits_2_with_position_and_caret(files, capsys):
    assert main(["check", files["broken.ha"]]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == (
        f"{files['broken.ha']}:3:15: error: unknown target mode 'Y' (the modes of 'A' are X)\n"
        "    edge X -> Y\n"
        "              ^\n"
    )


def test_syntax_error_exits_2(tmp_path, capsys):
    path = tmp_path / "syntax.ha"
    path.write_text("const N = (1 + 2\n", encoding="utf-8")
    assert main(["check", str(path)]) == 2
    assert f"{path}:1:11: error: '(' is never closed" in capsys.readouterr().err


def test_missing_file_exits_2(tmp_path, capsys):
    missing = tmp_path / "absent.ha"
    assert main(["check", str(missing)]) == 2
    assert f"error: {missing}: no such file" in capsys.readouterr().err


def test_non_utf8_file_exits_2(tmp_path, capsys):
    path = tmp_path / "latin1.ha"
    path.write_bytes(b"const N = 1 // caf\xe9\n")
    assert main(["check", str(path)]) == 2
    assert "not UTF-8 text" in capsys.readouterr().err


def test_json_lists_every_finding(files, capsys):
    assert main(["check", "--json", files["warned.ha"], files["broken.ha"]]) == 2
    out, err = capsys.readouterr()
    findings = json.loads(out)
    assert err == ""
    assert all(set(f) == {"file", "line", "column", "severity", "message"} for f in findings)
    assert {"file": files["broken.ha"], "line": 3, "column": 15, "severity": "error",
            "message": "unknown target mode 'Y' (the modes of 'A' are X)"} in findings
    assert {"file": files["warned.ha"], "line": 1, "column": 9, "severity": "warning",
            "message": "channel 'lonely' is never used"} in findings
    assert sorted({f["file"] for f in findings}) == sorted([files["warned.ha"], files["broken.ha"]])


def test_json_of_a_good_file_is_an_empty_list(files, capsys):
    assert main(["check", "--json", files["good.ha"]]) == 0
    assert json.loads(capsys.readouterr().out) == []


def test_json_names_an_unreadable_file(tmp_path, capsys):
    missing = str(tmp_path / "absent.ha")
    assert main(["check", "--json", missing]) == 2
    (finding,) = json.loads(capsys.readouterr().out)
    assert finding == {"file": missing, "line": None, "column": None, "severity": "error",
                       "message": f"{missing}: no such file"}


def test_several_files_one_bad_exits_2(files, capsys):
    assert main(["check", files["good.ha"], files["broken.ha"], files["warned.ha"]]) == 2
    err = capsys.readouterr().err
    assert f"{files['broken.ha']}:3:15: error:" in err
    assert f"{files['warned.ha']}:1:9: warning:" in err


def test_several_good_files(files, capsys):
    assert main(["check", files["good.ha"], files["warned.ha"]]) == 0
    assert capsys.readouterr().out == "ok: 2 files checked (2 warnings)\n"


def test_quiet_prints_nothing_when_fine(files, capsys):
    assert main(["check", "-q", files["good.ha"]]) == 0
    assert capsys.readouterr().out == ""


def test_param_override_is_checked(files, capsys):
    assert main(["check", files["good.ha"], "--param", "tau=3.5"]) == 0
    capsys.readouterr()


def test_param_with_an_unknown_name_is_an_error(files, capsys):
    assert main(["check", files["good.ha"], "--param", "tua=1"]) == 2
    err = capsys.readouterr().err
    assert "unknown parameter 'tua' (did you mean 'tau'?)" in err


def test_param_naming_a_const_is_an_error(files, capsys):
    assert main(["check", files["good.ha"], "--param", "N=3"]) == 2
    assert "'N' is a const, not a param" in capsys.readouterr().err


def test_param_that_is_not_a_number_is_an_error(files, capsys):
    assert main(["check", files["good.ha"], "--param", "tau=fast"]) == 2
    assert "'fast' is not a number" in capsys.readouterr().err


def test_param_without_value_is_an_error(files, capsys):
    assert main(["check", files["good.ha"], "--param", "tau"]) == 2
    assert "--param expects NAME=VALUE, got 'tau'" in capsys.readouterr().err


def test_param_that_breaks_the_model_is_an_error(tmp_path, capsys):
    path = tmp_path / "sized.ha"
    path.write_text("param n = 2\nshared int k[n] = 0\nautomaton A { initial mode X {} }\n"
                    "system { a: A() goal: k[0] > 0 }\n", encoding="utf-8")
    assert main(["check", str(path)]) == 0
    capsys.readouterr()
    assert main(["check", str(path), "--param", "n=0"]) == 2
    assert "the size of 'k' must be a positive integer, got 0" in capsys.readouterr().err
