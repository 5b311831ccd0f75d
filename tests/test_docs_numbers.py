"""The numbers docs/deep.md quotes from the learners study are the stored tables'."""

import csv
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CELL = re.compile(r"^(\d\.\d\d), (\d)(?: \((\d+\.\d)\))?$")


def _stored() -> dict[tuple[str, str, str], dict]:
    with open(ROOT / "docs" / "learners" / "learners.csv", newline="") as f:
        return {(r["scene"], r["learner"], r["case"]): r for r in csv.DictReader(f)}


def _tables(text: str):
    """(scene, learners, case, cell) of each case cell of the tables with columns A-D."""
    scene = None
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or cells[0] in ("scene", "---") or cells[2] in ("A", "---"):
            continue
        if cells[0]:
            scene = cells[0]
        for case, cell in zip("ABCD", cells[2:], strict=True):
            yield scene, cells[1], case, cell


def _p_against_c(path: Path) -> dict[tuple[str, str], str]:
    """The p-value against C of each (scene, case) of a study's ``-vs-c.md`` table, its
    columns found by their headings (older tables lack the difference's column)."""
    out, cols = {}, None
    for line in path.read_text().splitlines():
        cells = [x.strip() for x in line.strip().strip("|").split("|")]
        if cells[0] == "scene":
            cols = {name: i for i, name in enumerate(cells)}
        elif cols and len(cells) == len(cols) and cells[0] != "---":
            out[(cells[cols["scene"]], cells[cols["case"]])] = cells[cols["p (Fisher, vs C)"]]
    return out


#: The section of docs/deep.md whose table is the learners-narrow-100k study's.
COLLISION = "## The collision reward"


def _without(text: str, heading: str) -> str:
    """``text`` without the section under ``heading``."""
    head, _, rest = text.partition(heading)
    return head + ("\n## " + rest.split("\n## ", 1)[1] if "\n## " in rest else "")


def test_the_learners_tables_of_docs_deep_are_the_studys():
    stored = _stored()
    text = _without((ROOT / "docs" / "deep.md").read_text(), COLLISION)
    checked = 0
    for scene, learners, case, cell in _tables(text):
        label = re.sub(r" \([\d.,]+\)$", "", scene)
        if "robots" not in label and "robot " not in label and label not in (
                "doorway", "6-robot circle swap", "4-robot crossroad"):  # fmt: skip
            label += ", 2 robots"
        names = ["q-table", "dqn", "ppo"] if learners == "every learner" else [
            n.strip() for n in learners.split(",")]  # fmt: skip
        for learner in names:
            row = stored[(label, learner, case)]
            m = CELL.match(cell)
            if cell == "0":
                assert float(row["greedy"]) == 0.0, (label, learner, case)
            else:
                assert m, (scene, learner, case, cell)
                assert f"{float(row['greedy']):.2f}" == m.group(1), (label, learner, case)
                assert row["solved_runs"] == m.group(2), (label, learner, case)
                if m.group(3):
                    assert f"{float(row['greedy_steps']):.1f}" == m.group(3), (label, learner, case)
            checked += 1
    assert checked >= 4 * 3 * 9  # every scene, learner and case of the study


def test_the_three_robot_table_of_docs_deep_is_the_studys():
    with open(ROOT / "docs" / "three-robots" / "three-robots.csv", newline="") as f:
        stored = {(r["scene"], r["case"]): r for r in csv.DictReader(f)}
    text = (ROOT / "docs" / "deep.md").read_text()
    part = text.split("## Three robots, 64 seeds", 1)[1].split("\n## ", 1)[0]
    scene, checked = None, 0
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 7 or cells[0] in ("scene", "---"):
            continue
        scene = f"straightway 1200, {cells[0]}" if cells[0] else scene
        if not re.match(r"^\d\.\d\d \[", cells[2]):  # "A, B, D | 0.00": every one 0
            assert all(float(stored[(scene, c.strip())]["greedy"]) == 0
                       for c in cells[1].split(",")), (scene, cells[1])  # fmt: skip
            continue
        row = stored[(scene, cells[1])]
        g, lo, hi = (float(row[k]) for k in ("greedy", "greedy_low", "greedy_high"))
        assert cells[2] == f"{g:.2f} [{lo:.2f}, {hi:.2f}]", (scene, cells[1])
        assert cells[3] == row["solved_runs"] and cells[6] == row["converged"]
        assert cells[5] == f"{float(row['greedy_steps']):.1f}"
        checked += 1
    assert checked == 11  # 3 robots at both budgets, case by case, and C with 4 robots


def test_the_hearing_table_of_docs_deep_is_the_studys():
    with open(ROOT / "docs" / "hearing" / "hearing.csv", newline="") as f:
        stored = {(r["scene"], r["case"]): r for r in csv.DictReader(f)}
    p = _p_against_c(ROOT / "docs" / "hearing" / "hearing-vs-c.md")
    text = (ROOT / "docs" / "deep.md").read_text()
    part = text.split("## Who hears a request", 1)[1].split("\n## ", 1)[0]
    within, checked = None, 0
    scenes = {"500 mm": "heard within 500 mm", "1000 mm": "heard within 1000 mm",
              "every robot (3000 mm)": "heard by every robot"}  # fmt: skip
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 7 or cells[0] in ("heard within", "---"):
            continue
        within = cells[0] or within
        scene = f"straightway 1200, 3 robots, {scenes[within]}"
        row = stored[(scene, cells[1])]
        g, lo, hi = (float(row[k]) for k in ("greedy", "greedy_low", "greedy_high"))
        assert cells[2] == f"{g:.2f} [{lo:.2f}, {hi:.2f}]", (scene, cells[1])
        assert cells[3] == row["solved_runs"] and cells[6] == row["converged"]
        assert cells[5] == f"{float(row['greedy_steps']):.1f}"
        if cells[4]:
            assert cells[4] == p[(scene, cells[1])], (scene, cells[1])
        checked += 1
    assert checked == 5  # A and C at one range (the same at every range), E at each


def test_the_collision_reward_table_of_docs_deep_is_the_studys():
    """The table of the narrow scenes at 100,000 trials, with the paper's collision
    reward and with -20, is the stored learners-narrow-100k table, cell by cell."""
    path = ROOT / "docs" / "learners-narrow-100k" / "learners-narrow-100k.csv"
    with open(path, newline="") as f:
        stored = {(r["scene"], r["learner"], r["case"]): r for r in csv.DictReader(f)}
    text = (ROOT / "docs" / "deep.md").read_text()
    part = text.split(COLLISION, 1)[1].split("\n## ", 1)[0]
    checked = 0
    for scene, learner, case, cell in _tables(part):
        row = stored[(scene, learner, case)]
        m = CELL.match(cell)
        assert m, (scene, case, cell)
        assert f"{float(row['greedy']):.2f}" == m.group(1), (scene, case)
        assert row["solved_runs"] == m.group(2), (scene, case)
        if m.group(3):
            assert f"{float(row['greedy_steps']):.1f}" == m.group(3), (scene, case)
        checked += 1
    assert checked == len(stored) == 6 * 4  # every scene and case of the study


def _check_study_table(study: str, heading: str, scenes: dict[str, str]) -> int:
    """docs/deep.md's table under ``heading`` of a learners study's runs (scene, case,
    greedy success with its interval, runs solving, p against C, greedy steps, runs
    converged), each cell against the study's stored CSV and its table against C; the
    first column names the scene by ``scenes``' keys. Returns the rows checked."""
    path = ROOT / "docs" / study / f"{study}.csv"
    with open(path, newline="") as f:
        stored = {(r["scene"], r["case"]): r for r in csv.DictReader(f)
                  if r["case"] != "ORCA"}  # fmt: skip
    p = _p_against_c(path.with_name(f"{study}-vs-c.md"))
    text = (ROOT / "docs" / "deep.md").read_text()
    part = text.split(heading, 1)[1].split("\n## ", 1)[0]
    scene, checked = None, 0
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 7 or cells[0] in ("scene", "---"):
            continue
        scene = scenes[cells[0]] if cells[0] else scene
        row = stored[(scene, cells[1])]
        g, lo, hi = (float(row[k]) for k in ("greedy", "greedy_low", "greedy_high"))
        assert cells[2] == f"{g:.2f} [{lo:.2f}, {hi:.2f}]", (scene, cells[1])
        assert cells[3] == row["solved_runs"] and cells[6] == row["converged"]
        steps = f"{float(row['greedy_steps']):.1f}" if row["greedy_steps"] else "–"
        assert cells[5] == steps, (scene, cells[1])
        assert cells[4] == p.get((scene, cells[1]), ""), (scene, cells[1])
        checked += 1
    assert checked == len(stored), (checked, len(stored))  # every scene and case
    return checked


def test_the_collision_reward_table_of_three_and_four_robots_is_the_studys():
    scenes = {"3 robots, 10,000 trials": "straightway 1200, 3 robots, collision -20",
              "4 robots, 10,000 trials": "straightway 1200, 4 robots, collision -20",
              "4 robots, 30,000 trials":
                  "straightway 1200, 4 robots, 30,000 trials, collision -20"}  # fmt: skip
    heading = "## Three and four robots with a collision reward of -20"
    assert _check_study_table("three-robots-collision", heading, scenes) == 15


def test_the_four_robot_temperature_table_is_the_studys():
    scenes = {"T = 0.2 (the paper's)": "straightway 1200, 4 robots, T = 0.2",
              "T = 0.05": "straightway 1200, 4 robots, T = 0.05"}  # fmt: skip
    heading = "## Four robots: the budget and the temperature"
    assert _check_study_table("four-robots-temperature", heading, scenes) == 8


def test_the_temperature_table_is_the_studys():
    """docs/deep.md's table of the learners-temperature study: every scene and
    temperature, each case's runs solving, its p against C, its greedy steps and ORCA's,
    as the study stored them."""
    path = ROOT / "docs" / "learners-temperature" / "learners-temperature.csv"
    with open(path, newline="") as f:
        stored = {(r["scene"], r["case"]): r for r in csv.DictReader(f)}
    p = _p_against_c(path.with_name("learners-temperature-vs-c.md"))
    text = (ROOT / "docs" / "deep.md").read_text()
    part = text.split("## The temperature: how greedily the tables explore", 1)[1]
    part = part.split("\n## ", 1)[0]
    checked = 0
    for line in part.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 8 or cells[0] in ("scene", "---"):
            continue
        scene = f"{cells[0]}, T = {cells[1]}"
        steps = []
        for case, cell in zip("ABCD", cells[2:6], strict=True):
            row = stored[(scene, case)]
            want = row["solved_runs"] if case == "C" else (
                f"{row['solved_runs']} (p = {p[(scene, case)]})")  # fmt: skip
            assert cell == want, (scene, case)
            g = row["greedy_steps"]
            steps.append(f"{float(g):.1f}" if g else "–")
        assert cells[6] == ", ".join(steps), scene
        assert cells[7] == f"{float(stored[(scene, 'ORCA')]['steps']):.1f}", scene
        checked += 1
    assert checked == 15  # five scenes, three temperatures
