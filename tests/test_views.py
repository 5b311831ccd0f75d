"""Replay, animation and plots, driven as a user would: through the CLI, in-process."""

import json
import re

import numpy as np
import pytest

from bodyexp.experiments.storage.store import Store
from bodyexp.interfaces.cli import main
from bodyexp.model.runs.replay import replay, resolve_trial
from helpers import whole_draw

pytest.importorskip("matplotlib")

SWEEP = """
[sweep]
name = "views"
world = "straightway"
widths = [1200]
cases = ["A", "C"]
runs = 1
trials = 3000
seed = 1
"""


@pytest.fixture(scope="module")
def db(sweep_db):
    return sweep_db(SWEEP)


def test_replayed_trials_match_their_stored_records(db):
    with Store(db) as st:
        for r in st.runs():
            recs = st.records(r["id"])
            for trial in (1, 7, r["trials_run"]):
                rep = replay(r.settings, r["seed"], trial)
                for name, col in recs.items():
                    assert rep.record[name] == col[trial - 1], (name, trial)
                assert len(rep.trajectory["x_0"]) == rep.steps + 1
                ret = rep.trajectory["reward_0"].sum()
                assert ret == pytest.approx(recs["return_0"][trial - 1])


def test_resolve_trial():
    assert resolve_trial("last", 500, 300, 100) == 500
    assert resolve_trial("first-converged", 300, 300, 100) == 201
    assert resolve_trial("12", 500, None, 100) == 12
    with pytest.raises(ValueError, match="did not converge"):
        resolve_trial("first-converged", 500, None, 100)
    with pytest.raises(ValueError, match=r"1\.\.500"):
        resolve_trial("501", 500, None, 100)
    with pytest.raises(ValueError, match="first-converged or last"):
        resolve_trial("best", 500, None, 100)


@pytest.mark.slow
def test_animate_writes_a_gif_with_a_frame_per_step(db, tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "a.gif"
    assert main(["animate", "--db", str(db), "--run", "1", "--trial", "first-converged",
                 "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    msg = capsys.readouterr().out
    # which run it drew, from which sweep, with which settings
    assert "run 1 (sweep views, seed 1; settings changed: run.trials=3000)" in msg
    steps = int(re.search(r"\((\d+) steps\)", msg).group(1))
    with Image.open(out) as im:
        assert im.n_frames == steps + 1
        first = np.asarray(im.convert("RGB"))
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    assert first.shape[2] == 3 and (first != last).any()
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind


def test_animate_says_its_progress_frame_by_frame(tmp_path):
    from bodyexp import Settings
    from bodyexp.views.animate import animate

    rep = replay(Settings().replace(**{"world.width": 1200}), 1, 3)
    calls = []
    animate(rep, tmp_path / "a.gif", every=2, progress=lambda *done_of: calls.append(done_of))
    frames = len(range(0, rep.steps + 1, 2)) + (rep.steps % 2 == 1)
    assert calls == [(k, frames) for k in range(1, frames + 1)]


def test_animate_refuses_bad_input_and_leaves_nothing(db, tmp_path, capsys):
    assert main(["animate", "--db", str(db), "--run", "99", "--out", str(tmp_path / "a.gif")]) == 2
    assert "no run with id 99" in capsys.readouterr().err
    assert main(["animate", "--db", str(db), "--run", "1", "--out", str(tmp_path / "a.avi")]) == 2
    assert ".gif or .mp4" in capsys.readouterr().err
    assert main(["animate", "--db", str(db), "--run", "1", "--trial", "0",
                 "--out", str(tmp_path / "a.gif")]) == 2  # fmt: skip
    assert list(tmp_path.iterdir()) == []


# two robots and N, requests with every answer, a note under the title, solid walls
@pytest.mark.parametrize(("changes", "seed", "trial"), [
    ({"case.name": "A", "world.width": 1000}, 1, 611),  # both arrive
    ({"case.name": "D", "world.width": 900}, 3, 500),
    ({"case.name": "A", "world.name": "circle-6"}, 1, 40),
    ({"case.name": "B", "world.name": "doorway"}, 1, 5),
])  # fmt: skip
def test_a_frame_over_its_drawn_once_background_equals_the_whole_figure(changes, seed, trial):
    import matplotlib.pyplot as plt

    from bodyexp import Settings
    from bodyexp.views.animate import figure, requests_at

    rep = replay(Settings().replace(**changes), seed, trial)
    fig, draw = figure(rep, note="run 1 (a note under the title)")
    answers = set()
    try:
        for t in range(rep.steps + 1):
            answers |= {r.accepted for r in requests_at(rep.trajectory, t)}
        for t in [*range(0, rep.steps + 1, 5), rep.steps, 0]:  # and back to the start
            fast = np.array(draw(t).frame_rgba())
            assert (fast == whole_draw(fig)).all(), t
        assert answers == ({None, True, False} if changes["case.name"] in "AD" else set())
        fig.set_dpi(60)  # a new size: a new background
        assert (np.array(draw(1).frame_rgba()) == whole_draw(fig)).all()
    finally:
        plt.close(fig)


@pytest.mark.parametrize("scenario", ["straightway", "circle-6"])
def test_what_reaches_past_the_map_is_drawn_as_in_the_whole_figure(scenario):
    import matplotlib.pyplot as plt

    from bodyexp import Settings
    from bodyexp.views.draw import RequestView, RobotView, Scene, figure_size, leave_room

    s = Settings().replace(**{"world.name": scenario})
    world = s.build_world()
    fig, ax = plt.subplots(figsize=figure_size(world))
    try:
        leave_room(fig)
        scene = Scene(ax, world, s, title="a title")
        w, h = world.size
        # long headings out of the map's right edge at the legend's height, and requests'
        # words there: the legend is drawn once, under them, as a whole draw has them
        robots = [RobotView(w, (0.5 + 0.5 * i / world.robots) * h, 5.0 * i, 400.0)
                  for i in range(world.robots)]  # fmt: skip
        asks = [RequestView(i, 2 + i % 3, (None, True, False)[i % 3], (i + 1) % world.robots)
                for i in range(world.robots)]  # fmt: skip
        for moved in (robots, [RobotView(r.x - 1, r.y, r.heading, r.speed) for r in robots]):
            scene.update(moved, asks, "robot  mm/s  decision")
            assert (np.array(scene.frame_rgba()) == whole_draw(fig)).all()
    finally:
        plt.close(fig)


def test_requests_drawn_with_their_answers():
    from bodyexp.views.animate import requests_at

    def robot(signal, target, decided, seen, sender, action):
        return {"x": np.zeros(4), "signal": np.array(signal), "target": np.array(target),
                "decided": np.array(decided), "request_seen": np.array(seen),
                "sender": np.array(sender), "action": np.array(action)}  # fmt: skip

    # three robots: robot 0 asks robot 2 "faster" (2) at step 1; robot 1, who sees a
    # request from nobody, decides "faster" too, which is no answer; robot 2 sees it at
    # step 2 and obeys
    rows = [
        robot([-1, 2, 2, 2], [-1, 2, 2, 2], [0] * 4, [-1] * 4, [-1] * 4, [-1] * 4),
        robot([-1] * 4, [-1] * 4, [1, 0, 1, 0], [-1] * 4, [-1] * 4, [0, -1, 2, -1]),
        robot([-1] * 4, [-1] * 4, [1, 0, 1, 0], [-1, -1, 2, 2], [-1, -1, 0, 0], [0, -1, 2, -1]),
    ]
    traj = {f"{k}_{i}": v for i, r in enumerate(rows) for k, v in r.items()}
    assert requests_at(traj, 0) == []
    (r,) = requests_at(traj, 1)
    assert (r.sender, r.receiver, r.move, r.accepted) == (0, 2, 2, None)
    (r,) = requests_at(traj, 3)
    assert r.accepted is True and r.receiver == 2


def test_plot_run_and_sweep_point(db, tmp_path):
    assert main(["plot", "--db", str(db), "--run", "1", "--out", str(tmp_path)]) == 0
    for name in ("learning.png", "learning.svg", "requests.png", "requests.svg"):
        assert (tmp_path / "run1" / name).stat().st_size > 0
    svg = (tmp_path / "run1" / "learning.svg").read_text()
    assert "decisions that obeyed a standing request" in svg and "all 2 robots" in svg
    assert main(["plot", "--db", str(db), "--width", "1200", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "trajectories_straightway_1200.png").read_bytes()[:4] == b"\x89PNG"
    # a panel for each case the database holds at that width (A and C): none for B or D
    svg = (tmp_path / "trajectories_straightway_1200.svg").read_text()
    assert "case A" in svg and "case C" in svg, svg[:200]
    assert "case B" not in svg and "case D" not in svg
    assert main(["plot", "--db", str(db), "--width", "999", "--out", str(tmp_path)]) == 2
    assert main(["plot", "--db", str(db), "--out", str(tmp_path)]) == 2


def test_request_types_are_stored(db):
    with Store(db) as st:
        r = next(r for r in st.runs() if r["case_name"] == "A")
    sent = sum(v["sent"] for v in r["request_types"].values())
    assert sent == r["requests_sent"] > 0
    json.dumps(r["request_types"])


def test_mp4_with_ffmpeg_or_a_clear_error(db, tmp_path, capsys):
    from matplotlib import animation

    out = tmp_path / "a.mp4"
    code = main(["animate", "--db", str(db), "--run", "1", "--trial", "3", "--out", str(out)])
    if animation.writers.is_available("ffmpeg"):
        assert code == 0 and out.stat().st_size > 0
        assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    else:
        assert code == 2 and "needs ffmpeg" in capsys.readouterr().err
        assert not out.exists()


@pytest.mark.slow
def test_reading_commands_never_write_the_database(db, tmp_path, capsys):
    before = db.read_bytes()
    argv = [
        ["runs", str(db)], ["runs", str(db), "--json", "--case", "A"],
        ["export", str(db), "--format", "csv", "--out", str(tmp_path / "e")],
        ["plot", "--db", str(db), "--run", "1", "--out", str(tmp_path / "p")],
        ["animate", "--db", str(db), "--run", "2", "--out", str(tmp_path / "a.gif")],
    ]  # fmt: skip
    for a in argv:
        assert main(a) == 0, a
    assert db.read_bytes() == before


def test_runs_lists_sweeps_and_runs_with_their_changed_settings(db, capsys):
    assert main(["runs", str(db), "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert listing["sweeps"] == [
        {"sweep": "views", "runs_per_point": 1, "points": 2, "stored": 2, "total": 2}]  # fmt: skip
    ids = {r["id"]: r for r in listing["runs"]}
    assert {r["case"] for r in ids.values()} == {"A", "C"}
    for r in ids.values():
        assert r["sweeps"] == ["views"] and r["changed"] == {"run.trials": 3000}
        assert r["world"] == "straightway" and r["width"] == 1200.0 and r["seed"] == 1
    assert main(["runs", str(db), "--case", "C"]) == 0
    out = capsys.readouterr().out
    assert "1 runs match" in out and "views" in out and "run.trials=3000" in out
    assert main(["export", str(db), "--format", "csv", "--out", str(db.parent / "x")]) == 0
    header = (db.parent / "x" / "runs.csv").read_text().splitlines()[0].split(",")
    assert "sweeps" in header


def test_paper_figures_mark_points_that_did_not_converge(tmp_path):
    from bodyexp.experiments.analysis.points import Point
    from bodyexp.views.figures import plot_paper_figures

    def point(case, width, converged, drawn):
        value = 500.0 if drawn else None
        return Point(case, case, width, 4, converged, value, value, None, None, drawn)

    points = [
        point("A", 700, 4, True),
        point("A", 900, 1, False),
        point("A", 1300, 4, True),
        point("C", 700, 4, True),
        point("C", 900, 4, True),
        point("C", 1300, 0, False),
    ]
    plot_paper_figures(points, tmp_path, "test")
    svg = (tmp_path / "fig7.svg").read_text()
    assert "fewer than" in svg and "converged (open, in the strip below: no value)" in svg
    for width in ("700", "900", "1300"):
        assert f"<!-- {width} -->" in svg
    plot_paper_figures([p for p in points if p.drawn], tmp_path, "all drawn")
    assert "fewer than" not in (tmp_path / "fig7.svg").read_text()


def test_names_with_dollar_signs_are_drawn_as_text_not_parsed_as_mathtext(tmp_path, capsys):
    """A name from a scenario (or a study, or a database) that matplotlib would parse as a
    broken formula is drawn as it is written."""
    from importlib.resources import files

    from bodyexp import Settings
    from bodyexp.interfaces.env import parallel_env

    text = (files("bodyexp.model.world") / "scenarios" / "doorway.toml").read_text()
    f = tmp_path / "m.toml"
    f.write_text(text.replace('name = "doorway"', 'name = "door $\\\\frac{1}{$ way"'))
    assert main(["scenario", "show", str(f), "--out", str(tmp_path / "m.png")]) == 0
    assert "door $\\frac{1}{$ way" in capsys.readouterr().out
    assert (tmp_path / "m.png").stat().st_size > 0
    env = parallel_env(Settings().replace(**{"world.name": str(f)}), render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().ndim == 3


@pytest.mark.parametrize("world", ["straightway", "crossroad"])
def test_the_report_s_animation_is_legible_at_the_page_s_scale(world):
    """Its legend's words at least 9 px high, and the frame no wider than the page shows
    it (so that it is not shrunk)."""
    from bodyexp import Settings
    from bodyexp.views.draw import figure_size
    from bodyexp.views.page import STYLE
    from bodyexp.views.report import ANIMATION_DPI

    page = int(STYLE.split("max-width:", 1)[1].split("px", 1)[0])
    width, _ = figure_size(Settings().replace(**{"world.name": world}).build_world())
    assert width * ANIMATION_DPI <= page
    assert 7 * ANIMATION_DPI / 72 >= 9
