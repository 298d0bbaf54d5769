"""Hands as plug-ins: a third hand registered through the public interface only is sampled,
shaken, scored and recorded in a dataset like a built-in one; a bad plug-in is refused by name;
no module outside the hand registry tells hands apart by name; graspsim's modules import each
other without a circle."""

from __future__ import annotations

import ast
import os
from pathlib import Path

import networkx as nx
import pytest

from graspsim.assets.hands import PLUGINS_ENV, get_hand, hand_names, register_hand
from graspsim.errors import GraspsimError

PACKAGE = Path(__file__).resolve().parents[1] / "graspsim"
#: The registry: the one place that may tell hands apart by their names.
REGISTRY = {"assets/hands.py", "assets/hand_names.py"}


@pytest.fixture
def pincer(monkeypatch):
    monkeypatch.setenv(PLUGINS_ENV, "")
    return register_hand("hand_plugin:pincer")


def test_a_registered_hand_is_known_here_and_to_the_processes_started_from_here(pincer):
    assert pincer.name == "test_pincer" and get_hand("test_pincer") is pincer
    assert "test_pincer" in hand_names()
    assert os.environ[PLUGINS_ENV] == "hand_plugin:pincer"
    register_hand("hand_plugin:pincer")  # twice is once
    assert os.environ[PLUGINS_ENV] == "hand_plugin:pincer"


def test_a_bad_plug_in_is_refused_with_the_fix(monkeypatch):
    monkeypatch.setenv(PLUGINS_ENV, "")
    with pytest.raises(GraspsimError, match="cannot be loaded.*'package.module:factory'"):
        register_hand("no_such_module:spec")
    with pytest.raises(GraspsimError, match="returned dict, not a HandSpec"):
        register_hand("hand_plugin:not_a_spec")
    import dataclasses

    import hand_plugin

    monkeypatch.setattr(hand_plugin, "taken", lambda: dataclasses.replace(
        hand_plugin.pincer(), name="barrett"), raising=False)
    with pytest.raises(GraspsimError, match="'barrett' is taken \\(a built-in hand\\)"):
        register_hand("hand_plugin:taken")


def test_a_plug_in_hand_generates_scores_and_records_a_dataset(pincer, tmp_path):
    from graspsim.data import GenerateConfig, check_table, generate, read_dataset

    config = GenerateConfig.from_dict({"dataset": {
        "name": "pincer", "objects": ["soda_can"], "grasps_per_object": 2, "trials": 2,
        "seed": 0, "hand": "test_pincer"}})
    generate(config, tmp_path / "pincer", workers=1)  # its worker learns the hand from here
    table = read_dataset(tmp_path / "pincer")
    assert check_table(table, hand="test_pincer") == []
    rows = table.to_pylist()
    assert len(rows) == 2 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert r["success_rate"] is not None and r["energy_contact"] is not None
        assert r["parallel_symmetry"] is not None and r["skewness"] is not None
        # the metrics the plug-in does not name are missing, never 0
        assert r["finger_extension"] is None and r["volume_enclosed"] is None
        assert r["preshape_f3"] is None


def _compared_names(tree: ast.AST) -> list[str]:
    """The string constants and DEFAULT_HAND compared with == / != / in in a module."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for side in [node.left, *node.comparators]:
                if isinstance(side, ast.Constant) and side.value in set(get_names()):
                    found.append(repr(side.value))
                if isinstance(side, ast.Name) and side.id == "DEFAULT_HAND":
                    found.append("DEFAULT_HAND")
    return found


def get_names() -> tuple[str, ...]:
    from graspsim.assets.hand_names import BUILT_IN_HANDS

    return BUILT_IN_HANDS


def test_no_module_outside_the_registry_tells_hands_apart_by_name():
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = str(path.relative_to(PACKAGE))
        if rel in REGISTRY:
            continue
        names = _compared_names(ast.parse(path.read_text()))
        if names:
            offenders[rel] = names
    assert offenders == {}


def _import_graph() -> nx.DiGraph:
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    graph = nx.DiGraph()
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):  # function-level imports too
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, *([node.module] if node.module else [])])
                targets = [base, *(f"{base}.{a.name}" for a in node.names)]
            else:
                continue
            graph.add_edges_from((name, t) for t in targets if t in modules and t != name)
    return graph


def test_graspsims_modules_import_each_other_without_a_circle():
    graph = _import_graph()
    assert graph.number_of_nodes() > 100
    circles = [" -> ".join(c) for c in nx.simple_cycles(graph)]
    assert circles == []


def test_the_physical_trials_never_import_the_report_layer():
    # report/ draws and writes everything (the physical gallery too); physical/ replays and
    # scores: the dependency runs one way, report -> physical
    graph = _import_graph()
    upward = sorted(f"{a} -> {b}" for a, b in graph.edges
                    if a.startswith("graspsim.physical") and b.startswith("graspsim.report"))
    assert upward == []
    assert any(a.startswith("graspsim.report") and b.startswith("graspsim.physical")
               for a, b in graph.edges)  # the other way is used (the check can fail)
