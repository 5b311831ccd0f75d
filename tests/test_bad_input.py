"""Every bad input gets a clear answer: exit 2, one line naming what is wrong and what is
allowed, no traceback, nothing written. Driven as a user would: through the CLI."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from bodyexp import Settings, SettingsError, from_dict, run
from bodyexp.interfaces.cli import main

TINY = """
[sweep]
name = "tiny"
world = "straightway"
widths = [1500]
cases = ["C"]
runs = 1
trials = 60
"""


def one_line_error(capsys, *words: str) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.strip().splitlines() if line]
    assert lines and lines[-1].startswith("bodyexp"), err
    assert "Traceback" not in err, err
    for w in words:
        assert w in lines[-1], (w, err)
    return lines[-1]


@pytest.fixture(scope="module")
def paths(tmp_path_factory, sweep_db):
    import shutil

    d = tmp_path_factory.mktemp("bad")
    (d / "folder").mkdir()
    (d / "text.txt").write_text("not toml [")
    (d / "binary.bin").write_bytes(bytes(range(256)) * 4)
    (d / "empty.db").write_bytes(b"")
    (d / "tiny.toml").write_text(TINY)
    (d / "file").write_text("a file")
    shutil.copy(sweep_db(TINY), d / "good.db")
    return d


# --- numbers ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "--width", "inf"], ("world.width", "finite")),
        (["run", "--width", "nan"], ("world.width", "finite")),
        (["run", "--width", "1e300"], ("world.width", "10000000")),
        (["run", "--set", "learning.collision_reward=nan"], ("learning.collision_reward",)),
        (["run", "--set", "learning.q_init=nan"], ("learning.q_init", "finite")),
        (["run", "--set", "learning.mu=inf"], ("learning.mu", "finite")),
        (["run", "--set", "robot.dt=inf"], ("robot.dt", "finite")),
        (["run", "--set", "robot.turn_step=inf"], ("robot.turn_step",)),
        (["run", "--set", "robot.turn_step=360"], ("robot.turn_step", "180")),
        (["run", "--width", "inf", "--set", "run.max_steps=1000000000"], ("world.width",)),
        (["run", "--set", "run.max_steps=99999999999999999999"], ("run.max_steps", "64 bits")),
        (["run", "--set", "run.convergence_streak=99999999999999"], ("run.convergence_streak",)),
        (["run", "--seed", str(2**64)], ("seed", "2**63")),
        (["run", "--seed", "-1"], ("seed",)),
        (["run", "--trials", "1000000000"], ("run.trials", "GiB")),
        (["run", "--set", "run.evaluation_trials=1000000000"], ("run.evaluation_trials", "GiB")),
        (["run", "--set", "run.evaluation_trials=-3"], ("run.evaluation_trials", "0 =")),
        (["run", "--set", "run.evaluation_temperature=-1"], ("run.evaluation_temperature",)),
        (["run", "--set", "deep.observation=pixels"], ("deep.observation", "table-2, rich")),
        (
            [
                "run",
                "--set",
                "sensing.other_sectors=360",
                "--set",
                "sensing.goal_sectors=360",
                "--set",
                "sensing.wall_sectors=360",
            ],
            ("state space", "GiB"),
        ),
        (["run", "--set", "world.width={}"], ("world.width", "a number")),
        (["bench", "--python-trials", "-1"], ("--python-trials",)),
        (["bench", "--python-trials", "0"], ("--python-trials",)),
        (["sweep", "x.toml", "--workers", "0"], ("--workers",)),
        (["sweep", "x.toml", "--runs", "0"], ("--runs",)),
    ],
)
def test_bad_numbers_exit_2_naming_the_setting(capsys, tmp_path, argv, words):
    os.chdir(tmp_path)
    assert main(argv) == 2
    one_line_error(capsys, *words)
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.slow
def test_bad_view_options_are_refused_before_any_work(capsys, paths, tmp_path):
    db = str(paths / "good.db")
    for argv, word in (
        (["animate", "--db", db, "--run", "1", "--out", str(tmp_path / "a.gif"), "--fps", "0"],
         "--fps"),
        (["animate", "--db", db, "--run", "1", "--out", str(tmp_path / "a.gif"), "--fps", "-5"],
         "--fps"),
        (["animate", "--db", db, "--run", "1", "--out", str(tmp_path / "a.gif"), "--every", "-3"],
         "--every"),
        (["animate", "--db", db, "--run", "1", "--out", str(tmp_path / "a.png")], ".gif or .mp4"),
        (["plot", "--db", db, "--out", str(tmp_path / "p")], "--run ID"),
        (["runs", db, "--sweep", "nope"], "no such sweep"),
    ):  # fmt: skip
        assert main(argv) == 2
        one_line_error(capsys, word)
    assert list(tmp_path.iterdir()) == []


def test_bad_values_in_toml_files(capsys, tmp_path):
    for text, word in (
        ("[learning]\nq_init = nan\n", "learning.q_init"),
        ("[world]\nwidth = inf\n", "world.width"),
        ("[world]\nwidth = {}\n", "a number, not a table"),
        ("[world]\nwidth = [1, 2]\n", "not a list"),
        ("world = 3\n", "world"),
    ):
        f = tmp_path / "s.toml"
        f.write_text(text)
        assert main(["run", "--config", str(f)]) == 2
        one_line_error(capsys, word)
    sweep = tmp_path / "w.toml"
    for extra, word in (
        (TINY.replace("trials = 60", "trials = 1e400"), "sweep.trials = inf"),
        (TINY.replace("[1500]", "[nan]"), "sweep.widths"),
        (TINY.replace("[1500]", "{ start = 0, stop = 1e12, step = 0.001 }"), "at most"),
        (TINY.replace("runs = 1", "runs = 2") + "seed = 9223372036854775807\n", "2**63"),
        (TINY.replace("runs = 1", "runs = 1\naxes = 3"), "sweep.axes"),
        ("sweep = 5\n", "[sweep]"),
    ):
        sweep.write_text(extra)
        assert main(["sweep", str(sweep), "--db", str(tmp_path / "x.db")]) == 2
        one_line_error(capsys, word)
    assert not (tmp_path / "x.db").exists()


# --- paths -----------------------------------------------------------------------------
def test_every_path_option_refuses_what_it_cannot_use(capsys, paths, tmp_path):
    d = paths
    good = str(d / "good.db")
    cases = [
        (["run", "--config", str(d / "folder")], "is a folder"),
        (["run", "--config", str(d / "binary.bin")], "not a text file"),
        (["run", "--config", str(d / "missing.toml")], "does not exist"),
        (["run", "--trials", "3", "--out", str(d / "file")], "not a folder"),
        (["run", "--trials", "3", "--out", str(d / "file" / "sub")], "is a file"),
        (["sweep", str(d / "folder"), "--db", str(tmp_path / "a.db")], "is a folder"),
        (["sweep", str(d / "binary.bin"), "--db", str(tmp_path / "a.db")], "not a text file"),
        (["sweep", str(d / "tiny.toml"), "--db", str(d / "folder")], "is a folder"),
        (["sweep", str(d / "tiny.toml"), "--db", str(d / "file" / "x.db")], "is a file"),
        (["sweep", str(d / "tiny.toml"), "--db", str(d / "binary.bin")], "not an SQLite"),
        (["runs", str(d / "empty.db")], "is empty"),
        (["runs", str(d / "missing.db")], "does not exist"),
        (["runs", str(d / "folder")], "is a folder"),
        (["export", str(d / "empty.db"), "--format", "csv", "--out", str(tmp_path / "e")],
         "is empty"),
        (["export", good, "--format", "csv", "--out", str(d / "file")], "not a folder"),
        (["report", good, "--out", str(d / "file")], "not a folder"),
        (["report", good, "--notes", str(d / "folder"), "--out", str(tmp_path / "r")],
         "is a folder"),
        (["animate", "--db", good, "--run", "1", "--out", str(d / "file" / "x.gif")], "is a file"),
        (["animate", "--db", good, "--run", "1", "--out", str(d / "folder")], ".gif or .mp4"),
        (["animate", "--db", str(d / "missing.db"), "--run", "1", "--out",
          str(tmp_path / "a.gif")], "does not exist"),
        (["plot", "--db", good, "--run", "1", "--out", str(d / "file")], "not a folder"),
        (["reproduce", str(d / "missing.toml"), "--db", str(tmp_path / "a.db")], "is not found"),
    ]  # fmt: skip
    before = {p.name: p.read_bytes() for p in d.iterdir() if p.is_file()}
    for argv, word in cases:
        assert main(argv) == 2, argv
        one_line_error(capsys, word)
    after = {p.name: p.read_bytes() for p in d.iterdir() if p.is_file()}
    assert after == before  # refused files untouched, nothing beside them
    assert list(tmp_path.iterdir()) == []


def _as_nobody(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, HOME="/nonexistent")
    return subprocess.run(
        ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--",
         sys.executable, "-m", "bodyexp", *argv],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=120,
    )  # fmt: skip


NOBODY = shutil.which("setpriv") is not None and os.geteuid() == 0


@pytest.mark.slow
@pytest.mark.skipif(not NOBODY, reason="needs root and setpriv to run as a user who may not write")
def test_read_only_files_and_folders(paths):
    """As a user who may not write: a database in a read-only folder is read (runs,
    export), and refused for a sweep with the reason; unreadable files are named."""
    import tempfile

    with tempfile.TemporaryDirectory() as top:
        _read_only_checks(paths, Path(top))


def _read_only_checks(paths: Path, tmp_path: Path) -> None:
    tmp_path.chmod(0o755)  # the other user must reach inside
    shutil.copy(paths / "tiny.toml", tmp_path / "tiny.toml")
    ro = tmp_path / "ro"
    ro.mkdir()
    shutil.copy(paths / "good.db", ro / "r.db")
    secret = tmp_path / "secret.toml"
    secret.write_text("[world]\nwidth = 900\n")
    secret.chmod(0o600)
    out = tmp_path / "out"
    out.mkdir(mode=0o777)
    out.chmod(0o777)
    for p in (tmp_path, ro):
        p.chmod(0o755)
    ok = _as_nobody(["runs", str(ro / "r.db")], tmp_path)
    assert ok.returncode == 0 and "tiny" in ok.stdout, ok.stderr
    ok = _as_nobody(["export", str(ro / "r.db"), "--format", "csv", "--out", str(out / "e")],
                    tmp_path)  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    for argv, word in (
        (["sweep", str(tmp_path / "tiny.toml"), "--db", str(ro / "r.db")], "read-only"),
        (["sweep", str(tmp_path / "tiny.toml"), "--db", str(ro / "new.db")], "read-only folder"),
        (["run", "--config", str(secret)], "permission denied"),
        (["run", "--trials", "3", "--out", str(ro / "o")], "read-only"),
    ):
        bad = _as_nobody(argv, tmp_path)
        assert bad.returncode == 2 and word in bad.stderr, (argv, bad.stderr)
        assert "Traceback" not in bad.stderr
    assert sorted(p.name for p in ro.iterdir()) == ["r.db"]


# --- extras, pipes, Python API ---------------------------------------------------------
def test_a_missing_extra_is_named_before_any_work(capsys, monkeypatch, tmp_path):
    real = importlib.util.find_spec

    def find_spec(name, *args):
        return None if name == "matplotlib" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    db = tmp_path / "r.db"
    assert main(["reproduce", "sim1", "--quick", "--db", str(db)]) == 2
    one_line_error(capsys, "pip install 'bodyexp[figures]'")
    assert not db.exists()  # nothing was computed


def test_a_closed_pipe_ends_quietly():
    proc = subprocess.run(f"{sys.executable} -m bodyexp settings | head -n 1", shell=True,
                          capture_output=True, text=True)  # fmt: skip
    assert proc.stdout.count("\n") == 1 and proc.stderr == ""


def test_python_api_types_and_numpy_scalars():
    with pytest.raises(TypeError, match=r"bodyexp\.Settings"):
        run({"world.width": 1200}, 0)
    with pytest.raises(TypeError, match="seed must be an integer"):
        run(Settings(), 1.5)
    with pytest.raises(SettingsError, match="seed"):
        run(Settings(), 2**64)
    s = from_dict({"world.width": np.float32(1200.0), "run.trials": np.int64(3),
                   "run.stop_at_convergence": np.bool_(False)})  # fmt: skip
    assert s.world.width == 1200.0 and s.run.trials == 3 and s.run.stop_at_convergence is False
    assert run(s, np.int64(2)).trials_run == 3


# --- anything at all -------------------------------------------------------------------
NUMBERS = ["0", "-1", "1", "3", "40", "1200", "2.5", "1e309", "inf", "-inf", "nan", "abc", "",
           "99999999999999999999", "{}"]  # fmt: skip
KEYS = ["world.width", "world.name", "robot.dt", "robot.turn_step", "learning.alpha",
        "learning.q_init", "run.trials", "run.max_steps", "sensing.wall_sectors",
        "case.request_lifetime", "adjustment.rule", "nope.key", "world", ""]  # fmt: skip


def _paths(d: Path) -> list[str]:
    return [str(d / n) for n in ("folder", "text.txt", "binary.bin", "empty.db", "tiny.toml",
                                 "good.db", "missing.x", "file/below", "out")]  # fmt: skip


@st.composite
def command_lines(draw, d: Path):
    path = st.sampled_from(_paths(d))
    num = st.sampled_from(NUMBERS)
    cmd = draw(st.sampled_from(["run", "settings", "bench", "sweep", "runs", "export",
                                "animate", "plot", "report", "reproduce", "baseline", "study",
                                "scenario", "nope"]))  # fmt: skip
    opts = {
        "run": {"--width": num, "--trials": st.sampled_from(["0", "3", "40", "x", "-2"]),
                "--seed": num, "--case": st.sampled_from(["A", "B", "C", "Z"]),
                "--world": st.sampled_from(["crossroad", "maze"]), "--config": path,
                "--out": path, "--set": st.builds(lambda k, v: f"{k}={v}",
                                                  st.sampled_from(KEYS), num)},
        "settings": {"--set": st.builds(lambda k, v: f"{k}={v}", st.sampled_from(KEYS), num),
                     "--config": path},
        "bench": {"--trials": st.sampled_from(["0", "20", "x"]),
                  "--python-trials": st.sampled_from(["-1", "0", "2", "x"])},
        "sweep": {"--db": path, "--workers": num, "--runs": num},
        "runs": {"--sweep": st.sampled_from(["tiny", "x"]), "--width": num, "--limit": num,
                 "--converged": st.sampled_from(["yes", "maybe"])},
        "export": {"--format": st.sampled_from(["csv", "xls"]), "--out": path},
        "animate": {"--db": path, "--run": num, "--out": path, "--fps": num, "--every": num,
                    "--trial": st.sampled_from(["last", "0", "first-converged", "x"])},
        "plot": {"--db": path, "--run": num, "--width": num, "--out": path},
        "report": {"--out": path, "--notes": path, "--sim1": st.sampled_from(["tiny", "x"]),
                   "--sim2": st.sampled_from(["none", "x"])},
        "reproduce": {"--db": path, "--workers": st.sampled_from(["0", "-3"]), "--runs": num},
        "baseline": {"--scenario": st.sampled_from(["doorway", "nowhere"]), "--width": num,
                     "--robots": num, "--runs": num, "--seed": num, "--db": path},
        "study": {"--db": path, "--runs": num, "--out": path},
        "scenario": {"--width": num, "--robots": num, "--out": path},
        "nope": {},
    }[cmd]  # fmt: skip
    argv = [cmd]
    if cmd in ("sweep", "runs", "export", "report", "reproduce"):
        argv.append(draw(path))
    if cmd == "baseline":
        argv += [draw(st.sampled_from(["orca", "rvo"]))]
        argv += draw(st.sampled_from([[], ["sim1"], ["sim3"]]))
    if cmd == "study":
        argv.append(draw(st.sampled_from(["readings", "beyond", "sensitivity", "nothing"])))
    if cmd == "scenario":
        argv += draw(st.sampled_from([["list"], ["show", "doorway"], ["show", "nowhere"],
                                      ["show"]]))  # fmt: skip
    if cmd == "sweep":
        argv.append("--dry-run")  # never a long computation
    chosen = draw(st.lists(st.sampled_from(sorted(opts)), max_size=4, unique=True)) if opts else []
    for opt in chosen:
        argv += [opt, draw(opts[opt])]
    if cmd in ("reproduce", "baseline", "study") and "--workers" not in argv:
        argv += ["--workers", "0"]  # refused before any work: never a long computation
    if cmd in ("animate", "plot", "report"):
        argv.append("--no-animations" if cmd == "report" else "")
        argv = [a for a in argv if a]
    return argv


@pytest.fixture(scope="module")
def fuzz_dir(paths):
    return paths


def test_any_command_line_exits_0_or_2_without_a_traceback(fuzz_dir, tmp_path_factory):
    d = fuzz_dir
    cwd = tmp_path_factory.mktemp("fuzz-cwd")

    @hsettings(
        max_examples=int(os.environ.get("BODYEXP_FUZZ_EXAMPLES", 80)),
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(argv=command_lines(d))
    def check(argv):
        os.chdir(cwd)
        import contextlib
        import io

        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
        assert code in (0, 2), (argv, code, err.getvalue())
        assert "Traceback" not in err.getvalue(), (argv, err.getvalue())
        if code == 2:
            assert err.getvalue().strip(), argv

    check()


def test_the_memory_check_respects_the_process_limits():
    import resource
    import subprocess
    import sys

    limit = 3 * 2**30

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))

    # 30 million trials of records need about 4 GiB: within this machine, not within 3
    proc = subprocess.run([sys.executable, "-m", "bodyexp", "run", "--trials", "30000000"],
                          capture_output=True, text=True, preexec_fn=cap, timeout=120)  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "run.trials = 30000000: the per-trial records need" in proc.stderr
    assert "Traceback" not in proc.stderr and "MemoryError" not in proc.stderr


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_inputs_that_are_not_regular_files_are_refused_without_reading(tmp_path, kind, capsys):
    import os
    import threading

    from bodyexp.interfaces.cli import main

    if kind == "fifo":
        path = tmp_path / "in.toml"
        os.mkfifo(path)
    else:
        path = "/dev/zero"
    runs = [
        ["run", "--config", str(path)],
        ["run", "--scenario", str(path)],
        ["sweep", str(path)],
        ["runs", str(path)],
        ["report", str(tmp_path / "x.db"), "--notes", str(path)],
        ["study", str(path)],
    ]
    for argv in runs:
        done = []
        t = threading.Thread(target=lambda a=argv, d=done: d.append(main(a)), daemon=True)
        t.start()
        t.join(20)
        assert done, f"{argv} blocked on {kind}"
        err = capsys.readouterr().err
        assert done[0] == 2 and "Traceback" not in err, (argv, err)
        assert str(path) in err, (argv, err)


@pytest.mark.parametrize("where", ["dangling", "loop", "under-dangling", "proc"])
@pytest.mark.parametrize("command", ["run", "scenario", "reproduce"])
def test_an_output_path_that_cannot_be_made_is_refused_on_one_line(tmp_path, capsys, where,
                                                                   command):  # fmt: skip
    """A dangling symbolic link, a link loop, a folder under either, or a place where
    nothing can be made (/proc): exit 2 before any work, one line naming the path."""
    import os

    from bodyexp.interfaces.cli import main

    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    out = {"dangling": tmp_path / "dangling", "loop": tmp_path / "loop",
           "under-dangling": tmp_path / "dangling" / "sub",
           "proc": "/proc/bodyexp-out"}[where]  # fmt: skip
    if where == "proc" and not os.path.isdir("/proc"):
        pytest.skip("no /proc here")
    argv = {
        "run": ["run", "--trials", "3", "--out", str(out)],
        "scenario": ["scenario", "show", "straightway", "--out", f"{out}/s.png"],
        "reproduce": [
            "reproduce",
            "sim1",
            "--quick",
            "--db",
            str(tmp_path / "r.db"),
            "--out",
            str(out),
        ],
    }[command]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert str(out) in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dangling", "loop"]
