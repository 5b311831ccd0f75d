"""bodyexp as users install it: an sdist and a wheel built from it, installed into a
fresh virtual environment outside the clone, used with an empty HOME from a folder
outside the clone."""

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "bodyexp"

pytestmark = pytest.mark.slow


def _run(cmd, **kw):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    assert proc.returncode == 0, f"{cmd}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _data_files() -> list[str]:
    """Every file of the package that is not Python source: what it reads at run time."""
    return sorted(
        str(p.relative_to(PACKAGE.parent))
        for p in PACKAGE.rglob("*")
        if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts
    )


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(the venv's bin folder, an empty HOME, a work folder), bodyexp installed from a
    wheel that was built from the sdist."""
    pytest.importorskip("build")
    base = tmp_path_factory.mktemp("install")
    dist = base / "dist"
    _run([sys.executable, "-m", "build", "--outdir", str(dist), str(ROOT)])
    (sdist,) = dist.glob("*.tar.gz")
    (wheel,) = dist.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [f for f in _data_files() if f not in names]
    assert not missing, f"the wheel lacks {missing}"
    venv = base / "venv"
    # as a user's shell runs them: none of this process's Python, numba or bodyexp settings
    clean = _env(Path.home(), Path(sys.executable).parent)
    _run([sys.executable, "-m", "venv", str(venv)], env=clean)
    _run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", f"{wheel}[report,env]"],
         env=clean)  # fmt: skip
    home, work = base / "home", base / "work"
    home.mkdir()
    work.mkdir()
    return venv / "bin", home, work, sdist


def _env(home: Path, bin_: Path) -> dict[str, str]:
    mine = ("BODYEXP_", "NUMBA_", "XDG_", "PYTHON", "VIRTUAL_ENV")
    env = {k: v for k, v in os.environ.items() if not k.startswith(mine)}
    env.update(HOME=str(home), PATH=f"{bin_}{os.pathsep}{env.get('PATH', '')}")
    return env


def test_the_sdist_carries_every_file_the_package_reads(installed):
    import tarfile

    *_, sdist = installed
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    missing = [f for f in _data_files() if f"src/{f}" not in names]
    assert not missing, f"the sdist lacks {missing}"


def test_every_command_works_from_the_installed_wheel(installed):
    bin_, home, work, _ = installed
    env = _env(home, bin_)
    exe = str(bin_ / "bodyexp")

    def bodyexp(*args):
        return _run([exe, *args], cwd=work, env=env)

    version = re.search(r"__version__ = \"(.+)\"", (PACKAGE / "version.py").read_text()).group(1)
    assert bodyexp("--version").stdout.strip() == f"bodyexp {version}"
    shipped = sorted(p.stem for p in (PACKAGE / "model" / "world" / "scenarios").glob("*.toml"))
    listing = bodyexp("scenario", "list").stdout
    for name in shipped:
        assert re.search(rf"^{re.escape(name)}\s", listing, re.M), name
    assert str(ROOT) not in listing  # the files come from the installed package
    assert bodyexp("scenario", "format").stdout.startswith("# Scenario files")
    compiles = []
    for name in shipped:
        proc = bodyexp("run", "--scenario", name, "--trials", "20")
        assert f"bodyexp run: {name} width" in proc.stdout
        compiles += re.findall(r"bodyexp: compiling the trial loop[^,]*", proc.stderr)
    # the first compile of each loop says so, once, with or without a terminal
    assert sorted(compiles) == [
        "bodyexp: compiling the trial loop",
        "bodyexp: compiling the trial loop for more than two robots",
    ]
    bodyexp("reproduce", "sim1", "--quick", "--no-progress")
    for f in ("fig7.png", "fig8.png", "points.csv"):
        assert (work / "results" / "sim1-quick" / f).stat().st_size > 0
    bodyexp("report", "results/bodyexp.db", "--out", "report")
    md = (work / "report" / "reproduction.md").read_text()
    assert "`sim1-quick`" in md and "the quick variant" in md
    assert (work / "report" / "reproduction.html").stat().st_size > 10_000
    assert any((home / ".cache" / "bodyexp").iterdir())  # the compiled code is cached there


def test_pettingzoo_api_test_from_the_installed_wheel(installed):
    bin_, home, work, _ = installed
    code = (
        "from pettingzoo.test import parallel_api_test\n"
        "from bodyexp import Settings\n"
        "from bodyexp.interfaces.env import parallel_env\n"
        "s = Settings().replace(**{'case.name': 'A', 'world.name': 'crossroad-4'})\n"
        "env = parallel_env(s)\n"
        "parallel_api_test(env, num_cycles=200)\n"
        "print('agents', len(env.possible_agents))\n"
    )
    proc = _run([str(bin_ / "python"), "-c", code], cwd=work, env=_env(home, bin_))
    assert "agents 4" in proc.stdout
