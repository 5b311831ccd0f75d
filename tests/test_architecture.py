"""Imports go one way: no module imports itself through others, the five subpackages are
layers, and model/'s parts are layers too (every import counted, those inside functions
as well)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1] / "src" / "bodyexp"


def _graph() -> dict[str, set[str]]:
    mods = {}
    for f in ROOT.rglob("*.py"):
        parts = list(f.relative_to(ROOT.parent).with_suffix("").parts)
        init = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if init else parts)] = (f, init)
    graph = {}
    for name, (f, init) in mods.items():
        pkg = name if init else name.rpartition(".")[0]
        out = set()
        for n in ast.walk(ast.parse(f.read_text())):
            if isinstance(n, ast.ImportFrom):
                if n.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (n.level - 1)]
                    target = ".".join(base + ([n.module] if n.module else []))
                else:
                    target = n.module or ""
                names = [target, *(f"{target}.{a.name}" for a in n.names)]
            elif isinstance(n, ast.Import):
                names = [a.name for a in n.names]
            else:
                continue
            out |= {m for m in names if m in mods and m != name}
        graph[name] = out
    return graph


GRAPH = _graph()


def test_no_module_imports_itself_through_others():
    seen, stack, cycles = set(), [], []

    def visit(v):
        if v in stack:
            cycles.append([*stack[stack.index(v) :], v])
            return
        if v in seen:
            return
        seen.add(v)
        stack.append(v)
        for w in sorted(GRAPH[v]):
            visit(w)
        stack.pop()

    for v in sorted(GRAPH):
        visit(v)
    assert not cycles, cycles[0]


LAYERS = [
    "bodyexp.model",
    "bodyexp.experiments",
    "bodyexp.views",
    "bodyexp.studies",
    "bodyexp.interfaces",
    "bodyexp.testing",
]


def _layer(m: str, layers: list) -> int | None:
    """The layer of module ``m``: a layer is a package or module name, or a tuple of them."""
    return next((k for k, layer in enumerate(layers)
                 for p in (layer if isinstance(layer, tuple) else (layer,))
                 if m == p or m.startswith(p + ".")), None)  # fmt: skip


#: The modules of the model's base, which import nothing of the model above them: the
#: words, errors, files, compiled-code decorator, package data, a setting's declaration,
#: the schemes' declarations and the learners' (their settings sections among them).
BASE = tuple(f"bodyexp.model.{m}" for m in ("declare", "errors", "files", "jit", "records",
                                            "registered", "schemes", "shipped", "tomlfile",
                                            "words"))  # fmt: skip


#: Inside the model: its base, the world, who reads each setting and a run's key, the
#: settings, the compiled loop, the learners, the runs (every module of the model in one
#: of them: checked below).
MODEL_LAYERS = [BASE, "bodyexp.model.world", ("bodyexp.model.readers", "bodyexp.model.keys"),
                "bodyexp.model.config", "bodyexp.model.loop", "bodyexp.model.learners",
                "bodyexp.model.runs"]  # fmt: skip


@pytest.mark.parametrize("layers", [LAYERS, MODEL_LAYERS])
def test_a_layer_imports_only_the_layers_below_it(layers):
    wrong = [(a, b) for a, deps in GRAPH.items() for b in deps
             if _layer(a, layers) is not None and _layer(b, layers) is not None
             and _layer(b, layers) > _layer(a, layers)]  # fmt: skip
    assert not wrong, wrong


def test_a_scheme_declares_and_imports_nothing_of_the_model():
    for a, deps in GRAPH.items():
        if a.startswith("bodyexp.model.schemes"):
            assert all(b.startswith("bodyexp.model.schemes") for b in deps), (a, deps)


def test_every_module_of_the_model_is_in_one_of_its_layers():
    loose = [m for m in GRAPH
             if m.startswith("bodyexp.model.") and _layer(m, MODEL_LAYERS) is None]  # fmt: skip
    assert not loose, loose


def test_the_compiled_loop_s_slots_are_read_by_the_loop_and_its_learners_only():
    """``loop/layout.py`` (the parameter vector's slots, the robots' array columns) is the
    compiled code's: what sizes a table or names a record column outside it asks
    ``loop/spaces.py`` and ``model/records.py``."""
    inside = ("bodyexp.model.loop", "bodyexp.model.learners")
    users = sorted(a for a, deps in GRAPH.items() if "bodyexp.model.loop.layout" in deps
                   and not a.startswith(inside))  # fmt: skip
    assert not users, users
