"""Mode diagrams: the DOT text of hyauto.render and the ``hyauto render`` command.

The DOT assertions read the statements back with a small parser of the one-statement-
a-line text the graphviz package writes, so each check names a node or an edge and
one attribute, with the expected value written out by hand.
"""

from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET

import graphviz
import pytest

import hyauto
from hyauto.cli import main
from hyauto.errors import HyautoError
from hyauto.model.ir import Automaton, Edge, Mode
from hyauto.render import automaton_dot, model_dot, render, to_svg

HAS_DOT = shutil.which("dot") is not None
needs_dot = pytest.mark.skipif(not HAS_DOT, reason="Graphviz 'dot' is not installed")

ROBOT = """\
param tau = 2.0
channel c[2]
broadcast channel b
automaton Robot {
    continuous x = 0, y = 0
    clock t = 0
    initial mode Explore {
        flow x' = 1, y' = -x
        invariant x <= 10 and t <= 5
    }
    mode Approach {}
    urgent mode Decide {}
    final mode Done {}
    edge go: Explore -> Approach
        select j in 0..1
        when x >= tau
        on c[j]?
        do x := 0, t := 0
        kind reallocation
    edge Explore -> Decide when x + y + t >= 100 and x - y <= 3 * t and y >= 0 kind allocation
    edge Decide -> Done on b! kind exchange
    edge Approach -> Done when t >= 1 priority 2 do y := x + y + t + x * y * t + 12345.5
}
automaton Leader {
    initial mode Offer {}
    edge Offer -> Offer on c[0]!
    edge Offer -> Offer on b?
}
system { r: Robot() l: Leader() }
"""

_ID = r'"(?:[^"\\]|\\.)*"|[^\s\[\]"]+'
_EDGE = re.compile(rf"^({_ID}) -> ({_ID})(?: \[(.*)\])?$")
_NODE = re.compile(rf"^({_ID}) \[(.*)\]$")
_ATTR = re.compile(r'(\w+)=("(?:[^"\\]|\\.)*"|[^\s"]+)')


def _unquote(text: str) -> str:
    return text[1:-1].replace('\\"', '"') if text.startswith('"') else text


def _attrs(text: str | None) -> dict[str, str]:
    return {k: _unquote(v) for k, v in _ATTR.findall(text or "")}


def parse_dot(source: str) -> tuple[dict[str, dict], list[tuple[str, str, dict]]]:
    """Nodes {id: attrs} and edges [(tail, head, attrs)] of graphviz-package DOT text."""
    nodes: dict[str, dict] = {}
    edges: list[tuple[str, str, dict]] = []
    for line in source.splitlines():
        line = line.strip()
        if m := _EDGE.match(line):
            edges.append((_unquote(m[1]), _unquote(m[2]), _attrs(m[3])))
        elif (m := _NODE.match(line)) and m[1] not in ("node", "edge", "graph"):
            nodes[_unquote(m[1])] = _attrs(m[2])
    return nodes, edges


@pytest.fixture(scope="module")
def model():
    return hyauto.loads(ROBOT, "robot.ha")


@pytest.fixture(scope="module")
def robot(model):
    return parse_dot(automaton_dot(model.automaton("Robot")))


@pytest.fixture(scope="module")
def robot_detail(model):
    return parse_dot(automaton_dot(model.automaton("Robot"), detail=True))


def _edge(edges, tail, head):
    found = [a for t, h, a in edges if (t, h) == (tail, head)]
    assert len(found) == 1, f"expected one edge {tail} -> {head}, found {len(found)}"
    return found[0]


def test_every_mode_is_one_rounded_box(robot):
    nodes, _ = robot
    boxes = {n: a for n, a in nodes.items() if a.get("shape") == "box"}
    assert set(boxes) == {"Explore", "Approach", "Decide", "Done"}
    assert all(a["style"].split(",")[0] == "rounded" for a in boxes.values())


def test_one_entry_arrow_from_a_point_to_the_initial_mode(robot):
    nodes, edges = robot
    points = [n for n, a in nodes.items() if a.get("shape") == "point"]
    assert len(points) == 1
    assert [(t, h) for t, h, _ in edges if t == points[0]] == [(points[0], "Explore")]
    assert not [t for t, h, _ in edges if h == points[0]]


def test_final_modes_have_a_double_border_and_only_they(robot):
    nodes, _ = robot
    assert {n for n, a in nodes.items() if a.get("peripheries") == "2"} == {"Done"}


def test_urgent_modes_are_bold_and_marked_U(robot):
    nodes, _ = robot
    assert nodes["Decide"]["label"] == "Decide (U)"
    assert nodes["Decide"]["style"] == "rounded,bold"
    assert nodes["Approach"]["label"] == "Approach"
    assert nodes["Approach"]["style"] == "rounded"


def test_edge_style_follows_kind(robot):
    _, edges = robot
    assert _edge(edges, "Explore", "Approach")["style"] == "dashed"  # reallocation
    assert _edge(edges, "Explore", "Decide")["style"] == "solid"  # allocation
    assert _edge(edges, "Decide", "Done")["style"] == "dotted"  # exchange
    assert _edge(edges, "Approach", "Done")["style"] == "solid"  # no kind


def test_edge_label_has_name_select_guard_sync_resets_one_a_line(robot):
    _, edges = robot
    label = _edge(edges, "Explore", "Approach")["label"]
    assert label.split("\\l") == ["go", "j: [x >= tau]", "c[j]?", "x := 0", "t := 0", ""]


def test_long_parts_are_cut_to_30_characters_with_an_ellipsis(robot):
    _, edges = robot
    assert _edge(edges, "Explore", "Decide")["label"] == "[x + y + t >= 100 and x - y <=…]\\l"
    reset = _edge(edges, "Approach", "Done")["label"].split("\\l")[1]
    assert reset == "y := x + y + t + x * y * t + …"
    assert len(reset) == 30


def test_detail_prints_parts_in_full_with_ranges_and_priorities(robot_detail):
    _, edges = robot_detail
    assert _edge(edges, "Explore", "Decide")["label"] == "[x + y + t >= 100 and x - y <= 3 * t and y >= 0]\\l"
    assert _edge(edges, "Approach", "Done")["label"].split("\\l") == [
        "[t >= 1]", "y := x + y + t + x * y * t + 12345.5", "priority 2", ""]
    assert _edge(edges, "Explore", "Approach")["label"].split("\\l")[:3] == ["go", "select j in 0..1", "[x >= tau]"]


def test_detail_shows_flows_and_invariant_inside_the_mode(robot, robot_detail):
    assert robot[0]["Explore"]["label"] == "Explore"
    assert robot_detail[0]["Explore"]["label"] == "Explore\\nx' = 1\\ly' = -x\\linv x <= 10 and t <= 5\\l"
    assert robot_detail[0]["Approach"]["label"] == "Approach"


def test_model_dot_draws_every_template_as_a_cluster(model):
    source = model_dot(model)
    assert re.findall(r"subgraph (\w+) \{", source) == ["cluster_Robot", "cluster_Leader"]
    nodes, edges = parse_dot(source)
    boxes = {n for n, a in nodes.items() if a.get("shape") == "box"}
    assert boxes == {"Robot.Explore", "Robot.Approach", "Robot.Decide", "Robot.Done", "Leader.Offer"}
    assert [a["label"] for t, h, a in edges if (t, h) == ("Leader.Offer", "Leader.Offer")] == ["c[0]!\\l", "b?\\l"]


def test_model_dot_with_a_name_draws_only_that_template(model):
    assert model_dot(model, "Leader") == automaton_dot(model.automaton("Leader"))
    nodes, _ = parse_dot(model_dot(model, "Leader"))
    assert {n for n, a in nodes.items() if a.get("shape") == "box"} == {"Offer"}


def test_unknown_template_name_lists_the_templates_and_suggests_one(model):
    with pytest.raises(HyautoError) as info:
        model_dot(model, "Robt")
    assert info.value.message == "robot.ha: no automaton template 'Robt' (did you mean 'Robot'?); templates: Robot, Leader"


def test_dot_output_is_the_dot_source(model, tmp_path):
    out = render(model, tmp_path / "m.dot", automaton="Robot", detail=True)
    assert out.read_text(encoding="utf-8") == automaton_dot(model.automaton("Robot"), detail=True)


@needs_dot
def test_dot_accepts_the_source_and_draws_labels_with_lt_and_gt():
    m = hyauto.loads("automaton A { continuous x = 0  initial mode P {} mode Q {} "
                     "edge P -> Q when x < 1 or x > 2 }  system { a: A() }")
    svg = ET.fromstring(to_svg(m.automaton("A")))
    texts = [t.text for t in svg.iter("{http://www.w3.org/2000/svg}text")]
    assert "[x < 1 or x > 2]" in texts
    assert {"P", "Q"} <= set(texts)


@needs_dot
def test_labels_keep_quotes_backslashes_and_angle_brackets_literal():
    odd = Automaton(name="Odd", modes=(Mode('say "hi"', initial=True), Mode("<b>"), Mode("a\\lb")),
                    edges=(Edge('say "hi"', "<b>", name="<e\\n>"), Edge("<b>", "a\\lb")))
    svg = ET.fromstring(to_svg(odd))
    texts = [t.text for t in svg.iter("{http://www.w3.org/2000/svg}text")]
    assert sorted(texts) == sorted(['say "hi"', "<b>", "a\\lb", "<e\\n>"])


@needs_dot
def test_a_model_read_from_a_string_is_drawn():
    m = hyauto.loads("automaton A { initial mode P {} }  system { a: A() }")
    assert automaton_dot(m.automaton("A")).startswith("digraph A {")
    assert model_dot(m).startswith('digraph "<string>" {')
    assert "<svg" in to_svg(m)


@needs_dot
def test_repr_svg_of_model_and_automaton(model):
    ns = "{http://www.w3.org/2000/svg}"
    for item, boxes in ((model, 5), (model.automaton("Robot"), 4)):
        svg = ET.fromstring(item._repr_svg_())
        nodes = [g for g in svg.iter(f"{ns}g") if g.get("class") == "node"]
        assert len(nodes) == boxes + (2 if item is model else 1)  # boxes and entry points


# --- the command ---------------------------------------------------------------


@pytest.fixture
def robot_file(tmp_path):
    path = tmp_path / "robot.ha"
    path.write_text(ROBOT, encoding="utf-8")
    return path


def _no_dot(monkeypatch):
    which = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: None if name == "dot" else which(name, *a, **k))


def test_cli_writes_dot_and_prints_the_path(robot_file, tmp_path, capsys):
    out = tmp_path / "robot.dot"
    assert main(["render", str(robot_file), "--automaton", "Robot", "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    nodes, _ = parse_dot(out.read_text(encoding="utf-8"))
    assert nodes["Explore"]["label"] == "Explore"


def test_cli_detail(robot_file, tmp_path):
    out = tmp_path / "robot.dot"
    assert main(["render", str(robot_file), "--automaton", "Robot", "--detail", "-o", str(out)]) == 0
    nodes, _ = parse_dot(out.read_text(encoding="utf-8"))
    assert nodes["Explore"]["label"] == "Explore\\nx' = 1\\ly' = -x\\linv x <= 10 and t <= 5\\l"


def test_cli_dot_needs_no_graphviz(robot_file, tmp_path, monkeypatch):
    _no_dot(monkeypatch)
    out = tmp_path / "all.dot"
    assert main(["render", str(robot_file), "-o", str(out)]) == 0
    assert "subgraph cluster_Leader" in out.read_text(encoding="utf-8")


def test_cli_svg_without_dot_says_how_to_install_it(robot_file, tmp_path, monkeypatch, capsys):
    _no_dot(monkeypatch)
    out = tmp_path / "robot.svg"
    assert main(["render", str(robot_file), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "'dot' program is not installed" in err
    assert "apt-get install graphviz" in err and "brew install graphviz" in err and ".dot" in err
    assert not out.exists()


def test_cli_dot_program_failing_to_start_is_reported_the_same(robot_file, tmp_path, monkeypatch, capsys):
    def missing(self, *args, **kwargs):
        raise graphviz.ExecutableNotFound(["dot", "-Tpng"])

    monkeypatch.setattr(shutil, "which", lambda name, *a, **k: "/usr/bin/" + name)
    monkeypatch.setattr(graphviz.Source, "pipe", missing)
    assert main(["render", str(robot_file), "-o", str(tmp_path / "robot.png")]) == 2
    assert "cannot write png: the Graphviz 'dot' program is not installed" in capsys.readouterr().err


def test_cli_unknown_automaton(robot_file, tmp_path, capsys):
    assert main(["render", str(robot_file), "--automaton", "Leadr", "-o", str(tmp_path / "x.dot")]) == 2
    err = capsys.readouterr().err
    assert "no automaton template 'Leadr' (did you mean 'Leader'?); templates: Robot, Leader" in err
    assert not (tmp_path / "x.dot").exists()


@pytest.mark.parametrize("name, problem", [
    ("x.gif", "unknown output format '.gif'"),
    ("x", "no extension to name the output format"),
])
def test_cli_unknown_extension(robot_file, tmp_path, capsys, name, problem):
    out = tmp_path / name
    assert main(["render", str(robot_file), "-o", str(out)]) == 2
    assert f"{out}: {problem}; use one of .dot, .svg, .png, .pdf" in capsys.readouterr().err
    assert not out.exists()


def test_cli_unwritable_output(robot_file, tmp_path, capsys):
    out = tmp_path / "missing_dir" / "x.dot"
    assert main(["render", str(robot_file), "-o", str(out)]) == 2
    assert f"{out}: cannot write" in capsys.readouterr().err


def test_cli_param_is_passed_to_load(robot_file, tmp_path, capsys):
    assert main(["render", str(robot_file), "--param", "tau=3", "-o", str(tmp_path / "a.dot")]) == 0
    assert main(["render", str(robot_file), "--param", "tua=3", "-o", str(tmp_path / "b.dot")]) == 2
    assert "unknown parameter 'tua'" in capsys.readouterr().err


def test_cli_model_error_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.ha"
    bad.write_text("automaton A { initial mode P {} edge P -> R }\nsystem { a: A() }\n", encoding="utf-8")
    assert main(["render", str(bad), "-o", str(tmp_path / "x.dot")]) == 2
    assert f"{bad}:1:" in capsys.readouterr().err


@needs_dot
@pytest.mark.parametrize("suffix, magic", [(".svg", b"<?xml"), (".png", b"\x89PNG"), (".pdf", b"%PDF")])
def test_cli_writes_graphviz_formats(robot_file, tmp_path, suffix, magic):
    out = tmp_path / f"robot{suffix}"
    assert main(["render", str(robot_file), "-o", str(out)]) == 0
    assert out.read_bytes().startswith(magic)


@needs_dot
def test_cli_svg_has_a_node_per_mode(robot_file, tmp_path):
    out = tmp_path / "robot.svg"
    assert main(["render", str(robot_file), "--automaton", "Robot", "-o", str(out)]) == 0
    ns = "{http://www.w3.org/2000/svg}"
    svg = ET.parse(out).getroot()
    titles = {g.find(f"{ns}title").text for g in svg.iter(f"{ns}g") if g.get("class") == "node"}
    assert titles == {"Explore", "Approach", "Decide", "Done", "Explore entry"}
