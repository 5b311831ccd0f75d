"""Every dotted ``bodyexp.`` name the source, the docs, the examples and the benchmarks
mention is a module, or a name defined in one: words that follow the code when it moves.
Resolved from the source itself (no import), so a module of an extra not installed here
is checked all the same."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
NAME = re.compile(r"(?<![\w./-])bodyexp(?:\.[A-Za-z_][A-Za-z0-9_]*)+")


def _mentions() -> dict[str, set[str]]:
    found: dict[str, set[str]] = {}
    places = [ROOT / "README.md", *(ROOT / "docs").rglob("*.md")]
    for folder in ("src", "examples", "benchmarks"):
        places += (ROOT / folder).rglob("*.py")
    places += (ROOT / "docs" / "_gen").rglob("*.py")
    for path in places:
        for m in NAME.finditer(path.read_text(encoding="utf-8", errors="replace")):
            found.setdefault(m.group(0), set()).add(str(path.relative_to(ROOT)))
    return found


def _defined(body: list[ast.stmt]) -> set[str]:
    """The names a module (or class) body defines, in its branches too."""
    out: set[str] = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            out |= {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            out |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, (ast.If, ast.Try, ast.With)):
            inner = [*node.body, *getattr(node, "orelse", []), *getattr(node, "finalbody", [])]
            inner += [s for h in getattr(node, "handlers", []) for s in h.body]
            out |= _defined(inner)
    return out


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        base = SRC.joinpath(*parts[:i])
        path = base / "__init__.py" if (base / "__init__.py").exists() else base.with_suffix(".py")
        if not path.exists():
            continue
        rest = parts[i:]
        if not rest:
            return True
        tree = ast.parse(path.read_text(encoding="utf-8"))
        if rest[0] not in _defined(tree.body):
            return False
        if len(rest) == 1:
            return True
        cls = next((n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == rest[0]),
                   None)  # fmt: skip
        return cls is None or rest[1] in _defined(cls.body)
    return False


def test_every_dotted_name_mentioned_resolves():
    found = _mentions()
    assert len(found) > 50
    bad = {name: sorted(where) for name, where in found.items() if not _resolves(name)}
    assert not bad, bad


def test_the_resolver_can_fail():
    assert _resolves("bodyexp.model.loop.kernel")
    assert _resolves("bodyexp.model.config.Settings.replace")
    assert not _resolves("bodyexp.kernel.reset")
    assert not _resolves("bodyexp.model.config.Settings.no_such_method")
    assert not _resolves("bodyexp.model.config.NoSuchName")
