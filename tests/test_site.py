"""The documentation site: it builds with ``mkdocs build --strict`` (no link to anything
missing), its generated reference holds every command and every setting, and the README
stays a page a newcomer reads in minutes."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from bodyexp.interfaces import site
from bodyexp.interfaces.cli import build_parser
from bodyexp.model.config import describe

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_is_short_with_its_two_set_up_commands_and_the_activation():
    text = (ROOT / "README.md").read_text()
    lines = text.splitlines()
    assert len(lines) <= 250
    prose, code = [], False
    for line in lines:
        code = code != line.startswith("```")
        if not code and not line.startswith("```"):
            prose.append(line)
    assert max(len(line) for line in prose) <= 100  # the set-up commands stay one line each
    assert "source .venv/bin/activate" in text
    commands = [line for line in lines if line.startswith("python3 -m venv .venv &&")]
    assert len(commands) == 2
    assert any("bodyexp reproduce sim1 --quick" in c for c in commands)
    assert any("python -m pytest" in c for c in commands)
    # the README's links to pages all exist
    for target in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / target).exists(), target


def test_the_cli_page_holds_every_command_and_option():
    page = site.cli_markdown()
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        assert f"## `bodyexp {name}`" in page
        for a in p._actions:
            for flag in a.option_strings:
                if flag not in ("-h", "--help"):
                    assert f"`{flag}`" in page, (name, flag)


def test_the_settings_page_holds_every_setting_with_who_reads_it():
    page = site.settings_markdown()
    for key, _typ, default, _doc in describe():
        row = next(line for line in page.splitlines() if line.startswith(f"| `{key}` |"))
        assert f"`{default!r}`" in row, key
    assert "read by" in page


def test_the_layout_page_names_every_module_with_its_docstring():
    page = site.layout_markdown()
    for path in (ROOT / "src" / "bodyexp").rglob("*.py"):
        rel = path.relative_to(ROOT / "src").with_suffix("")
        dotted = ".".join(rel.parts).removesuffix(".__init__")
        if dotted.count(".") == 0 or dotted.split(".")[1] not in site.PARTS:
            continue
        row = next(line for line in page.splitlines() if line.startswith(f"| `{dotted}` |"))
        assert not row.endswith("|  |"), f"{dotted} has no docstring"


def test_a_study_page_is_made_of_its_stored_tables():
    pages = site.study_pages(ROOT / "docs")
    assert "studies/index.md" in pages
    hearing = pages["studies/hearing.md"]
    stored = (ROOT / "docs" / "hearing" / "hearing-vs-c.md").read_text()
    row = next(line for line in stored.splitlines() if line.startswith("| straightway"))
    assert row in hearing
    assert "](../hearing/hearing-curves-time.png)" in hearing


@pytest.mark.slow
def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    pytest.importorskip("mkdocs_gen_files")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"}
    out = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q",
                        "-f", str(ROOT / "mkdocs.yml"), "-d", str(out)],
                       capture_output=True, text=True, env=env, cwd=ROOT)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    for page in (
        "index.html",
        "answer/index.html",
        "reference/cli/index.html",
        "reference/settings/index.html",
        "reference/api/index.html",
        "studies/hearing/index.html",
    ):
        assert (out / page).is_file(), page
    api = (out / "reference" / "api" / "index.html").read_text()
    assert "replace" in api and "parallel_env" in api
    shutil.rmtree(out)
