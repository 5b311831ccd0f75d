"""The report page built from a hostile database and notes file, opened in a real
headless browser (Debian's chromium): it runs no script, loads nothing from outside its
own page, and renders its lists, tables and figures."""

import http.server
import re
import shutil
import subprocess
import threading
from pathlib import Path
from typing import ClassVar

import pytest

from bodyexp.interfaces.cli import main

pytest.importorskip("nh3")
pytest.importorskip("markdown_it")
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(BROWSER is None, reason="no chromium (apt-get install chromium)"),
]


class _Counter(http.server.BaseHTTPRequestHandler):
    hits: ClassVar[list[str]] = []

    def do_GET(self):
        _Counter.hits.append(self.path)
        self.send_response(200)
        self.end_headers()

    def log_message(self, *args):
        pass


@pytest.fixture
def server():
    """A web server on the loopback address that counts the requests it gets."""
    _Counter.hits = []
    srv = http.server.HTTPServer(("127.0.0.1", 0), _Counter)
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


def _dom(page: Path, out: Path) -> str:
    proc = subprocess.run(
        [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--virtual-time-budget=3000", "--run-all-compositor-stages-before-draw",
         f"--user-data-dir={out / 'profile'}", f"--screenshot={out / 'page.png'}",
         "--window-size=1200,3000", "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_a_report_of_a_hostile_database_runs_and_loads_nothing(tmp_path, server):
    script = "<script>document.body.insertAdjacentHTML('beforeend','<i id=pwned></i>')</script>"
    evil = (
        f"x{script}<img src={server}/name.png onerror=alert(1)>![a](/etc/passwd)"
        f"[b](javascript:alert(1))`"
    )
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[sweep]\nname = """{evil}"""\nworld = "straightway"\nwidths = [800, 3000]'
                     '\ncases = ["A", "C"]\nruns = 4\ntrials = 300\n')  # fmt: skip
    db = tmp_path / "r.db"
    assert main(["sweep", str(sweep), "--db", str(db), "--no-progress"]) == 0
    notes = tmp_path / "notes.md"
    notes.write_text(
        "## Discussion\n\n- first point\n- second point\n\n"
        "| a | b |\n|---|---:|\n| 1 | 2 |\n\n"
        f"{script}\n\n<iframe src='{server}/frame'></iframe>\n\n"
        f"![local](/etc/passwd) ![remote]({server}/remote.png) ![up](../../etc/hosts)\n\n"
        f"[js](javascript:alert(1)) [data](data:text/html,<script>alert(1)</script>) "
        f"[file](file:///etc/passwd) [ok](https://example.org/paper) [here](sim1/points.md)\n\n"
        f'<img src="{server}/raw.png"> <link rel=stylesheet href="{server}/s.css">\n'
    )
    out = tmp_path / "report"
    assert main(["report", str(db), "--out", str(out), "--sim1", evil, "--sim2", "none",
                 "--notes", str(notes)]) == 0  # fmt: skip
    html = (out / "reproduction.html").read_text()
    assert "<script" not in html.lower() and "<iframe" not in html.lower()
    targets = re.findall(r'(?:href|src)="([^"]*)"', html)
    assert not [t for t in targets if t.startswith(("javascript:", "file:", "/", "data:text"))]
    dom = _dom(out / "reproduction.html", tmp_path)
    assert 'id="pwned"' not in dom  # no script ran
    assert _Counter.hits == []  # nothing was loaded from outside the page
    assert re.search(r"<ul>\s*<li>first point</li>", dom)  # Markdown lists render as lists
    assert dom.count("<table") >= 2 and "<th" in dom
    images = re.findall(r'<img[^>]*src="([^"]*)"', dom)
    assert len(images) >= 2 and all(src.startswith("data:image/") for src in images), images
    hrefs = re.findall(r'<a[^>]*href="([^"]*)"', dom)
    assert "https://example.org/paper" in hrefs and "sim1/points.md" in hrefs
    assert all(h.startswith(("https://", "http://", "mailto:")) or not re.match(r"\w+:", h)
               for h in hrefs), hrefs  # fmt: skip
    assert "[image not shown: local]" in dom
    assert (tmp_path / "page.png").stat().st_size > 10_000  # it drew a page
