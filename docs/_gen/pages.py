"""Writes the site's generated pages at every ``mkdocs build`` (run by mkdocs-gen-files):
the command line, the settings and one page per stored study, each from the code or the
files that hold it (``bodyexp.interfaces.site``)."""

from pathlib import Path

import mkdocs_gen_files

from bodyexp.interfaces import site

DOCS = Path(__file__).resolve().parent.parent

pages = {
    "reference/cli.md": site.cli_markdown(),
    "reference/settings.md": site.settings_markdown(),
    "reference/layout.md": site.layout_markdown(),
}
pages.update(site.study_pages(DOCS))
for path, text in pages.items():
    with mkdocs_gen_files.open(path, "w") as f:
        f.write(text)
