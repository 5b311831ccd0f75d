"""The reproduction report and the paper's claims, from a small real database."""

from html.parser import HTMLParser

import pytest

from bodyexp.experiments.analysis.claims import HOLDS, NOT, PARTLY, check_claims
from bodyexp.experiments.analysis.points import Point
from bodyexp.interfaces.cli import main

pytest.importorskip("matplotlib")


def pt(case, width, conv, trials=100.0, steps=60.0, runs=4):
    drawn = conv >= 3
    return Point(case, case, width, runs, conv, trials if conv else None,
                 steps if conv else None, None, None, drawn)  # fmt: skip


def test_claims_on_the_papers_own_pattern():
    # the pattern Sec. 5.2 reports: B fails at 800/900, C at 800, A everywhere, C fastest
    # when wide, A shortest
    sim1 = []
    for w in (800.0, 900.0, 1500.0, 3000.0):
        sim1.append(pt("A", w, 4, trials=300, steps=50))
        sim1.append(pt("B", w, 0 if w < 1000 else 4, trials=400, steps=60))
        sim1.append(pt("C", w, 0 if w == 800 else 4, trials=200 if w >= 2000 else 500, steps=55))
    claims = {c.number: c for c in check_claims(sim1, None)}
    assert [claims[k].verdict for k in range(1, 6)] == [HOLDS] * 5
    # and the opposite pattern
    flipped = [pt(p.case, p.width, 4 if p.case != "A" else 0, trials=100 if p.case == "A" else 50,
                  steps=40 if p.case == "B" else 70) for p in sim1]  # fmt: skip
    claims = {c.number: c for c in check_claims(flipped, None)}
    assert claims[2].verdict == NOT and claims[3].verdict == NOT and claims[4].verdict == NOT
    assert claims[5].verdict == NOT
    assert {c.verdict for c in claims.values()} <= {HOLDS, PARTLY, NOT}


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.links, self.tags = [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag == "img":
            self.images.append(a["src"])
        if tag == "a":
            self.links.append(a["href"])


@pytest.mark.slow
def test_report_markdown_and_self_contained_html(tmp_path):
    f = tmp_path / "sim1.toml"
    f.write_text('[sweep]\nname = "sim1"\nworld = "straightway"\nwidths = [800, 3000]\n'
                 'cases = ["A", "B", "C"]\nruns = 4\ntrials = 400\n'
                 '[settings.learning]\ndistance_unit = 1.0\n')  # fmt: skip
    db = tmp_path / "r.db"
    assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 0
    notes = tmp_path / "notes.md"
    notes.write_text("## Discussion\n\nA hand-written note.\n")
    out = tmp_path / "report"
    # without Simulation 2 the report says so, and how to add it
    argv = ["report", str(db), "--out", str(out), "--notes", str(notes)]
    assert main([*argv, "--no-animations"]) == 0  # the animations are drawn below
    md = (out / "reproduction.md").read_text()
    assert f"Simulation 2: not in this database (`bodyexp reproduce sim2 --db {db}`" in md
    argv += ["--sim2", "none"]
    assert main(argv) == 0
    md = (out / "reproduction.md").read_text()
    assert "Simulation 2" not in md
    assert "Sweeps used:" in md and "`sim1`: widths 800..3000 mm" in md and "budget 400" in md
    assert "## The paper's claims, 4 runs per point" in md and "A hand-written note." in md
    for k in range(1, 6):
        assert f"| {k} | " in md
    for ref in ("sim1/fig7.png", "sim1/fig8.png"):
        assert f"]({ref})" in md and (out / ref).exists()
    page = _Page()
    page.feed((out / "reproduction.html").read_text())
    assert page.tags.count("table") >= 1 and "h1" in page.tags
    assert len(page.images) >= 2
    assert all(src.startswith("data:image/") for src in page.images)  # embedded, no network
    for href in page.links:
        assert (out / href).exists(), href
    assert main(["report", str(tmp_path / "none.db")]) == 2


@pytest.mark.slow
def test_after_the_readme_main_job_the_report_shows_the_quick_sweep(tmp_path, capsys):
    db = tmp_path / "r.db"
    spec = tmp_path / "quick.toml"
    spec.write_text('[sweep]\nname = "sim1-quick"\nworld = "straightway"\nwidths = [800, 3000]'
                    '\ncases = ["A", "C"]\nruns = 4\ntrials = 300\n')  # fmt: skip
    assert main(["sweep", str(spec), "--db", str(db), "--no-progress"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(db), "--out", str(out), "--no-animations"]) == 0
    md = (out / "reproduction.md").read_text()
    assert "`sim1-quick`" in md and "4 runs per point" in md and "the quick variant" in md
    assert "claims, 4 runs per point (quick variant sim1-quick" in md
    # the hint to add Simulation 2 names this database, where it is
    assert f"bodyexp reproduce sim2 --db {db}" in md
    # a database of no paper sweep at all is refused, naming the sweeps it holds
    other = tmp_path / "o.toml"
    other.write_text(spec.read_text().replace("sim1-quick", "mine"))
    db2 = tmp_path / "o.db"
    assert main(["sweep", str(other), "--db", str(db2), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["report", str(db2), "--out", str(tmp_path / "r2")]) == 2
    err = capsys.readouterr().err
    assert "holds no sweep of Simulation 1 or 2" in err and "sweeps in it: mine" in err
    assert not (tmp_path / "r2").exists()


@pytest.mark.slow
def test_a_report_of_16_runs_gives_the_replication_probabilities(tmp_path):
    from bodyexp.experiments.analysis.replication import point_probability
    from bodyexp.experiments.storage.store import Store

    f = tmp_path / "sim1.toml"
    f.write_text('[sweep]\nname = "sim1-16runs"\nworld = "straightway"\nwidths = [800, 3000]\n'
                 'cases = ["A", "C"]\nruns = 16\ntrials = 300\n')  # fmt: skip
    db = tmp_path / "r.db"
    assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(db), "--out", str(out), "--sim2", "none", "--no-animations"]) == 0
    md = (out / "reproduction.md").read_text()
    assert "## How likely the paper's own 4-run experiment shows each statement" in md
    assert "`sim1-16runs` (16 runs per point)" in md
    # claim 3 depends on one point: C at 800 not drawn, whose value is the hypergeometric one
    with Store(db, readonly=True) as st:
        c800 = [r for r in st.runs() if r["case_name"] == "C" and r["width"] == 800]
    k = sum(r["converged"] for r in c800)
    row = next(line for line in md.splitlines() if line.startswith("| C not drawn at 800"))
    three, four = (float(v) for v in row.strip("|").split("|")[1:3])
    assert abs(three - (1 - point_probability(16, k, 3))) < 0.04
    assert abs(four - (1 - point_probability(16, k, 4))) < 0.04
    # the same point read by the statement as the paper words it (Fig. 7's caption)
    assert "### The statements as the paper words them" in md
    row = next(line for line in md.splitlines() if "Sim. 1: C is not drawn at 800 mm" in line)
    three_w, four_w = (float(v) for v in row.strip("|").split("|")[2:4])
    assert (three_w, four_w) == (three, four)  # the same experiments, the same point
    # B is not in this database: every statement about B is false in every experiment
    row = next(line for line in md.splitlines() if "B is not drawn at 800 nor at 900" in line)
    assert row.strip("|").split("|")[2:4] == [" 1.00 ", " 1.00 "]  # no B point at 800 or 900
    row = next(line for line in md.splitlines() if "B's trials to convergence change" in line)
    assert row.strip("|").split("|")[2:4] == [" 0.00 ", " 0.00 "]  # B never drawn: no swing


def test_a_quick_variant_is_named_so_whatever_its_number_of_runs():
    from bodyexp.experiments.spec import SweepSpec
    from bodyexp.views.report import is_quick

    def named(name):
        return SweepSpec(name, {}, 4, 0, {}, [])

    assert is_quick(named("sim1-quick")) and is_quick(named("sim1-quick-16runs"))
    assert not is_quick(named("sim1-16runs")) and not is_quick(named("sim1"))
    assert not is_quick(named("quickest"))
