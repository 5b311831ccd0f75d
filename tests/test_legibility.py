"""Figures and animation frames as a researcher reads them: no legend or text over data
or over another text, and nothing on an animation frame cut off at its edge."""

import numpy as np
import pytest

from bodyexp import Settings
from bodyexp.experiments.analysis.points import Point

pytest.importorskip("matplotlib")
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from legibility import problems


@pytest.fixture
def checked(monkeypatch):
    """Every figure a view saves is checked first; the names of those checked."""
    import bodyexp.views.draw as draw

    seen, found = [], []
    real = draw.save_figure

    def check_then_save(fig, out, stem, dpi=110):
        seen.append(stem)
        found.extend(f"{stem}: {p}" for p in problems(fig))
        return real(fig, out, stem, dpi)

    for module in ("bodyexp.views.figures", "bodyexp.views.plots", "bodyexp.views.forest"):
        monkeypatch.setattr(f"{module}.save_figure", check_then_save)
    yield seen, found
    assert not found, found


#: The widths of Simulation 1, of its quick variant (uneven) and of Simulation 2.
WIDTHS = {"sim1": [800, 900, *range(1000, 3001, 100)],
          "sim1-quick": [800, 900, 1000, 1200, 1500, 2000, 2500, 3000],
          "sim2": list(range(600, 3001, 200))}  # fmt: skip


def _points(with_ci: bool, widths=WIDTHS["sim1"]) -> list[Point]:
    rng = np.random.default_rng(3)
    pts = []
    for case in "ABC":
        for w in widths:
            runs = 16 if with_ci else 4
            conv = runs if w > 1000 or case == "A" else runs // 4
            trials = float(rng.uniform(300, 9000))
            steps = float(rng.uniform(55, 160))
            ci = (
                ((trials * 0.8, trials * 1.2), (steps * 0.9, steps * 1.1))
                if with_ci
                else (None, None)
            )
            pts.append(Point(case, case, float(w), runs, conv, trials, steps, ci[0], ci[1],
                             conv / runs >= 0.75))  # fmt: skip
    return pts


@pytest.mark.parametrize("with_ci", [False, True])
@pytest.mark.parametrize("widths", list(WIDTHS))
def test_paper_figures_keep_legends_off_the_data(checked, tmp_path, with_ci, widths):
    from bodyexp.views.figures import plot_paper_figures

    ws = WIDTHS[widths]
    ref = {"ORCA (4 runs; sweep orca-sim1)": {w: 52.0 + w / 100 for w in ws},
           "straight-line bound (farthest goal at full speed)": {w: 50.0 for w in ws}}  # fmt: skip
    plot_paper_figures(_points(with_ci, ws), tmp_path, "Simulation 1 (straightway), 4 runs", ref)
    assert checked[0] == ["fig7", "fig8"]


def test_study_scenes_and_learning_figures_are_legible(checked, tmp_path):
    from bodyexp.experiments.sensitivity import parse_study
    from bodyexp.views.figures import plot_beyond, plot_study
    from bodyexp.views.plots import learning_curves, request_types

    study = parse_study({"study": {"name": "s", "runs": 4, "cases": ["A", "B", "C"],
                                   "worlds": {"straightway": {"widths": [800, 1500]},
                                              "crossroad": {"widths": [600]}}},
                         "vary": {"learning.q_init": [0.0, 10.0],
                                  "sensing.wall_range": [300.0, 500.0, 800.0]}})  # fmt: skip
    rows = [{"setting": k, "value": v, "world": w, "case": c, "rate": (hash((k, v, c)) % 5) / 4}
            for k, vs in (("learning.q_init", [0.0, 10.0]),
                          ("sensing.wall_range", [300.0, 500.0, 800.0]))
            for v in vs for w in ("straightway", "crossroad") for c in "ABC"]  # fmt: skip
    plot_study(rows, study, tmp_path)
    scenes = [
        {
            "scene": f"scene {k}",
            "case": c,
            "rate": 0.5,
            "rate_low": 0.2,
            "rate_high": 0.8,
            "trials": 900.0,
            "trials_low": 700.0,
            "trials_high": 1200.0,
            "steps": 90.0,
            "steps_low": 80.0,
            "steps_high": 100.0,
        }
        for k in range(5)
        for c in ("A", "C")
    ]
    # equal values: the interval's ends round to just beside the mean
    scenes.append({**scenes[-1], "scene": "ORCA only", "case": "ORCA", "trials": None,
                   "steps": 53.29999999999999, "steps_low": 53.3, "steps_high": 53.3})  # fmt: skip
    plot_beyond(scenes, tmp_path, "beyond")
    n = 3000
    rng = np.random.default_rng(0)
    records = {"outcome": rng.integers(0, 4, n), "steps": rng.integers(40, 200, n)}
    for i in range(2):
        for kind in ("sent", "accepted", "refused"):
            records[f"requests_{kind}_{i}"] = rng.integers(0, 9, n)
    learning_curves(records, "straightway, width 800 mm, case A", tmp_path)
    request_types(
        {
            m: {"sent": 9, "seen": 5, "accepted": 3}
            for m in ("keep", "slower", "faster", "left", "right")
        },
        "t",
        tmp_path,
    )
    assert checked[0] == ["s", "beyond", "learning", "requests"]


def test_the_replication_figure_is_legible(checked, tmp_path):
    from bodyexp.experiments.analysis.replication import STATEMENTS
    from bodyexp.views.figures import plot_replication

    rng = np.random.default_rng(1)
    held = [{"label": label, "sets": {seed: {**{n: float(rng.uniform()) for n in STATEMENTS},
                                             "score": 0.4, "all": 0.0} for seed in (16, 32)}}
            for label in ("today's defaults", "lifetime_a=2, lifetime_b=2, decide=every-cycle, "
                          "request_answer=once, speed_change=every-step")]  # fmt: skip
    plot_replication(held, tmp_path, "search")
    assert checked[0] == ["search-replication"]


def test_the_forest_of_the_shipped_confirmations_is_legible(checked, tmp_path):
    from pathlib import Path

    from bodyexp.studies.confirmations import draw

    tables = sorted(Path(__file__).parent.parent.glob("docs/*/*-confirmation.csv"))
    assert tables
    draw(tables, tmp_path, "answer-forest", "Each hypothesis on fresh seeds")
    assert checked[0] == ["answer-forest"]


@pytest.mark.parametrize(("scenario", "width", "robots"),
                         [("straightway", 800, 0), ("crossroad", 1200, 0), ("circle-6", 1500, 8),
                          ("straightway", 3000, 4)])  # fmt: skip
@pytest.mark.slow
def test_animation_frames_are_legible(scenario, width, robots):
    from bodyexp.model.runs.replay import replay
    from bodyexp.views.animate import figure

    s = Settings().replace(**{"world.name": scenario, "world.width": width,
                              "world.robots": robots, "run.trials": 30})  # fmt: skip
    rep = replay(s, 0, 30)
    fig, draw = figure(rep, note="run 1 (sweep sim1, seed 0; settings changed: run.trials=30)")
    try:
        for t in sorted({0, rep.steps // 2, rep.steps}):
            draw(t)
            assert problems(fig, inside_figure=True) == [], (scenario, t)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("scenario", ["straightway", "t-junction", "circle-6"])
def test_scenario_pictures_are_legible(monkeypatch, tmp_path, scenario):
    import bodyexp.views.draw as draw

    found = []
    real = draw.write_whole

    def check_then_write(out, write):
        found.extend(problems(plt.gcf()))
        return real(out, write)

    monkeypatch.setattr(draw, "write_whole", check_then_write)
    s = Settings().replace(**{"world.name": scenario})
    draw.draw_scenario(s, tmp_path / "s.png")
    assert found == []
