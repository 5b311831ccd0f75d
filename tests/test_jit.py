"""The compile notice: said whenever a process compiles, that is once per installation
(numba keeps each source location's machine code apart), not once per machine."""

import numba

from bodyexp.model import jit


def test_the_compile_notice_is_said_once_per_installation(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(jit, "_announced", set())
    jit.announce_compile("loop", "the loop", 70)
    assert "compiling the loop" in capsys.readouterr().err  # nothing compiled yet
    jit.compiled("loop")
    monkeypatch.setattr(jit, "_announced", set())
    jit.announce_compile("loop", "the loop", 70)
    assert capsys.readouterr().err == ""  # this installation has it
    # another installation of the same version (another venv, a wheel): its own code
    monkeypatch.setattr(jit, "LOCATION", "another-venv")
    monkeypatch.setattr(jit, "_announced", set())
    (tmp_path / "loop-another-venv.compiling").unlink(missing_ok=True)
    jit.announce_compile("loop", "the loop", 70)
    assert "compiling the loop" in capsys.readouterr().err
