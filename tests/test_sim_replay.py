"""``simulate(..., replay=witness)`` and ``hyauto simulate --replay``: following a
verifier's witness, confirmed or refuted at the step that diverges."""

from __future__ import annotations

import json

import pytest

from hyauto.cli import main
from hyauto.errors import HyautoError
from hyauto.sim import simulate

MODEL = "models/dining_philosophers.ha"


@pytest.fixture(scope="module")
def witness(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("w") / "w.json"
    assert main(["deadlock", MODEL, "--param", "N=3", "--witness-out", str(path)]) == 1
    return json.loads(path.read_text())


def takes(witness):
    return [s["move"]["first"]["component"] for s in witness["steps"]]


def test_the_philosophers_witness_replays_to_its_deadlock(witness):
    order = takes(witness)
    assert len(order) == 3
    tr = simulate(MODEL, t_end=50, seed=0, replay=witness)
    assert tr.params["N"] == 3  # the witness's params apply
    assert tr.status == "deadlock"
    assert tr.replay == {"confirmed": True, "steps": 3, "diverged_at": None,
                         "reason": "the witness's 3 steps were followed, and the run ends deadlock there"}
    # the moves in the witness's order, each at the earliest instant it is enabled: the
    # philosopher's guard t >= wait holds, and the previous step has been taken
    assert [e.component for e in tr.events] == [x for c in order for x in (c, f"fork[{c[5]}]")]
    waits = {c: tr.data[0, tr.names.index(f"{c}.wait")] for c in order}
    expected, t = [], 0.0
    for c in order:
        t = max(t, waits[c])
        expected.append(t)
    assert list(tr.event_times()[::2]) == expected
    assert tr.t_final == expected[-1]


def test_the_witness_order_is_kept_against_the_eager_order(witness):
    # seed 0 draws waits that the eager run would take in another order; the replay
    # waits for each witness move instead of firing the earlier ones
    free = simulate(MODEL, t_end=50, seed=0, params={"N": 3})
    replayed = simulate(MODEL, t_end=50, seed=0, replay=witness)
    assert [e.component for e in free.events[::2]] != takes(witness)
    assert [e.component for e in replayed.events[::2]] == takes(witness)


def test_a_move_that_never_becomes_enabled_refutes_the_witness_at_its_step(witness):
    bad = json.loads(json.dumps(witness))
    bad["steps"][1]["move"]["first"]["component"] = takes(witness)[0]  # already holds its left fork
    tr = simulate(MODEL, t_end=50, seed=0, replay=bad)
    assert tr.replay["confirmed"] is False
    assert tr.replay["diverged_at"] == 2 and tr.replay["steps"] == 1
    assert tr.replay["reason"].startswith(f"step 2 ({takes(witness)[0]}.Think->HasLeft")
    assert "never became enabled" in tr.replay["reason"]


def test_a_state_off_the_witness_refutes_it_after_the_step(witness):
    bad = json.loads(json.dumps(witness))
    last = takes(witness)[2]
    bad["steps"][2]["state"]["modes"][last] = "Eat"
    tr = simulate(MODEL, t_end=50, seed=0, replay=bad)
    assert tr.replay["confirmed"] is False and tr.replay["diverged_at"] == 3 and tr.replay["steps"] == 2
    assert f"{last} is in HasLeft, the witness says Eat" in tr.replay["reason"]


def test_a_witness_whose_end_is_not_stuck_is_refuted(witness):
    short = json.loads(json.dumps(witness))
    short["steps"] = short["steps"][:2]
    tr = simulate(MODEL, t_end=50, seed=0, replay=short)
    assert tr.replay["confirmed"] is False and tr.replay["diverged_at"] is None and tr.replay["steps"] == 2
    assert "the end state is not stuck" in tr.replay["reason"]


def test_cli_replay_exit_code_and_json(witness, tmp_path, capsys):
    path = tmp_path / "w.json"
    path.write_text(json.dumps(witness))
    assert main(["simulate", MODEL, "--t-end", "50", "--replay", str(path), "--json", "--no-progress"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "deadlock" and out["replay"]["confirmed"] is True and out["replay"]["steps"] == 3
    bad = json.loads(json.dumps(witness))
    bad["steps"][2]["state"]["modes"][takes(witness)[2]] = "Eat"
    path.write_text(json.dumps(bad))
    assert main(["simulate", MODEL, "--t-end", "50", "--replay", str(path), "--no-progress"]) == 1
    assert "replay: refuted at step 3:" in capsys.readouterr().out


def test_not_a_witness():
    with pytest.raises(HyautoError, match="not a hyauto witness"):
        simulate(MODEL, t_end=1, replay={"format": "other"})
