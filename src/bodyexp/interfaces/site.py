"""The documentation site's generated pages: the command line from its parser, every
setting from its declaration, each study from the files it stored.

``docs/gen_pages.py`` (run by MkDocs through mkdocs-gen-files at every ``mkdocs build``)
writes them; nothing here is hand-kept, so the reference cannot lag the code.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from ..model import readers
from ..model.config import SECTIONS, Settings, describe


def _cell(text: object) -> str:
    """A Markdown table cell: one line, pipes escaped."""
    return " ".join(str(text).split()).replace("|", "\\|")


def cli_markdown() -> str:
    """The command line, command by command: what it does, its usage and every option,
    from the parser that ``bodyexp`` itself runs."""
    from .cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    md = ["# Command line", "",
          "Every command of `bodyexp`, as `bodyexp COMMAND --help` prints it (this page is "
          "made from the same parser). Every command exits 0 when done, 2 for a bad input "
          "(one line on stderr naming it), 130 after Ctrl-C.", ""]  # fmt: skip
    for name, p in sub.choices.items():
        md += [f"## `bodyexp {name}`", "", _cell(helps.get(name, "")) + ".", ""]
        if p.description:
            md += [" ".join(p.description.split()), ""]
        md += ["```text", p.format_usage().strip(), "```", ""]
        rows = []
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            flags = ", ".join(f"`{o}`" for o in a.option_strings) or f"`{a.metavar or a.dest}`"
            default = "" if a.default in (None, False, argparse.SUPPRESS, []) else f"`{a.default}`"
            choices = f" (one of {', '.join(map(str, a.choices))})" if a.choices else ""
            rows.append(f"| {flags} | {_cell((a.help or '') % vars(a) if a.help else '')}"
                        f"{choices} | {default} |")  # fmt: skip
        if rows:
            md += ["| option | what it does | default |", "|---|---|---|", *rows, ""]
        if p.epilog:
            md += ["```text", p.epilog.strip("\n"), "```", ""]
    return "\n".join(md)


def _allowed(meta: dict, typ: str) -> str:
    if meta.get("choices") is not None:
        return ", ".join(f"`{c}`" for c in meta["choices"])
    if meta.get("lo") is not None:
        lo, hi = meta["lo"], meta["hi"]
        left = "(" if meta.get("lo_open") else "["
        return f"{left}{lo:g}, {hi:g}]" + (f" {meta['unit']}" if meta.get("unit") else "")
    return typ


def settings_markdown() -> str:
    """Every setting, section by section, from its declaration: its default, the values
    it takes, who reads it, its source (P: the paper, D: this project's default) and
    meaning."""
    s = Settings()
    docs = {key: (typ, default, doc) for key, typ, default, doc in describe()}
    md = ["# Settings", "",
          "Every setting of a run, made from its declaration (`bodyexp settings` prints the "
          "same for the settings given). Source: **P** the paper states it, **D** this "
          "project's default where the paper is silent (every D can be changed: "
          "`--set KEY=VALUE`, a TOML file with `--config`, a sweep's `[settings]`). Read "
          "by: what reads it in a run; a run refuses a changed setting it does not read, "
          "and a run's key holds only what it reads.", ""]  # fmt: skip
    for section in SECTIONS:
        md += [f"## `{section}.*`", ""]
        cls = SECTIONS[section]
        if cls.__doc__:
            md += [" ".join(cls.__doc__.split()), ""]
        md += ["| setting | default | values | read by | meaning |", "|---|---|---|---|---|"]
        for key in [k for k in docs if k.startswith(section + ".")]:
            typ, default, doc = docs[key]
            meta = readers.declaration(s, key)
            md.append(f"| `{key}` | `{default!r}` | {_cell(_allowed(meta, typ))} | "
                      f"{_cell(readers.readers_of(s, key))} | {_cell(doc)} |")  # fmt: skip
        md.append("")
    return "\n".join(md)


def _header(path: Path) -> str:
    """The leading comment of a study or sweep file, as prose."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def study_pages(docs: Path) -> dict[str, str]:
    """A page per shipped study whose folder the docs hold (``docs/<name>/``): its file's
    description, how to run it, its stored tables (the study's own Markdown, as it wrote
    it), its confirmation where it has one, and its figures. Keys are page paths."""
    from ..experiments.spec import shipped_files
    from ..model.tomlfile import read_toml

    pages: dict[str, str] = {}
    index = ["# Studies", "",
             "Each study of the project, a page made from the files it stored in `docs/` "
             "(its tables as the study wrote them, its figures). Run one with `bodyexp study "
             "NAME` (`--quick` for a short variant, `--confirm` to judge its hypotheses on "
             "fresh seeds).", "", "| study | kind | what it asks |", "|---|---|---|"]  # fmt: skip
    for name, path in shipped_files("study").items():
        table = read_toml(path, "study file")["study"]
        out = str(table.get("name", name))
        folder = docs / out
        if not folder.is_dir():
            continue
        about = _header(path)
        page = [f"# {out}", "", about, "",
                f"Run: `bodyexp study {name}` (kind `{table.get('kind')}`; its file: "
                f"`configs/{name}.toml`).", ""]  # fmt: skip
        for md in sorted(folder.glob("*.md")):
            page += [_relinked(md.read_text(encoding="utf-8"), out), ""]
        for png in sorted(folder.glob("*.png")):
            page += [f"![{png.stem}](../{out}/{png.name})", ""]
        pages[f"studies/{out}.md"] = "\n".join(page)
        index.append(f"| [{out}]({out}.md) | {table.get('kind')} | {_cell(about)[:160]} |")
    pages["studies/index.md"] = "\n".join(index) + "\n"
    return pages


def _relinked(text: str, folder: str) -> str:
    """A study's Markdown shown from studies/: its relative images and links point into its
    folder; its first heading made a level lower."""
    text = re.sub(r"^# ", "### ", text, flags=re.M)
    return re.sub(r"\]\((?!https?:|/|#|\.\./)([^)]+)\)", rf"](../{folder}/\1)", text)


#: What each top-level part of the package is, in the order imports run (each imports
#: only from the parts after it).
PARTS = {
    "interfaces": "for people and for other programs: the command line, the envs, this site",
    "studies": "a study per kind, the confirmation protocol and the seed ledger",
    "views": "pictures and pages: the one drawing of world and robots, figures, the report",
    "experiments": "sweeps, storage and what is computed from stored runs",
    "model": "the model and its compiled loop, in layers (world, loop, learners, runs)",
}


def _first_sentence(doc: str | None) -> str:
    text = re.sub(r":(mod|func|class|data|meth|attr):`", "`", " ".join((doc or "").split()))
    end = re.search(r"(?<!e\.g)(?<!i\.e)\.(\s|$)", text)
    return text[: end.start() + 1] if end else text


def layout_markdown(package: Path | None = None) -> str:
    """The package's layout, part by part and module by module, each with the first
    sentence of its docstring: read from the source (nothing imported), so it cannot lag."""
    import ast

    root = package or Path(__file__).resolve().parent.parent
    md = ["# Layout of the package", "",
          "Five parts, imports running one way: interfaces → studies → views → experiments "
          "→ model, and `bodyexp.testing` above them all (a test checks it, and the "
          "layers within the model: world → loop → learners → runs). Each module is one "
          "idea; its line below is the first sentence of its docstring.", ""]  # fmt: skip
    top = sorted(p for p in root.glob("*.py"))
    md += ["## `bodyexp`", "", "The package's own modules: what `import bodyexp` gives, its "
           "version, the contracts a new part is checked with.", "",
           "| module | what it is |", "|---|---|"]  # fmt: skip
    for path in top:
        dotted = "bodyexp" if path.stem == "__init__" else f"bodyexp.{path.stem}"
        tree = ast.parse(path.read_text(encoding="utf-8"))
        md.append(f"| `{dotted}` | {_cell(_first_sentence(ast.get_docstring(tree)))} |")
    md.append("")
    for part, about in PARTS.items():
        md += [f"## `bodyexp.{part}`", "", about[0].upper() + about[1:] + ".", "",
               "| module | what it is |", "|---|---|"]  # fmt: skip
        for path in sorted((root / part).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            rel = path.relative_to(root).with_suffix("")
            dotted = ".".join(("bodyexp", *rel.parts))
            dotted = dotted.removesuffix(".__init__")
            tree = ast.parse(path.read_text(encoding="utf-8"))
            md.append(f"| `{dotted}` | {_cell(_first_sentence(ast.get_docstring(tree)))} |")
        md.append("")
    return "\n".join(md)
