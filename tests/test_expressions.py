"""The scenario expression language from files of anyone: every expression is a finite
number or a clean refusal, in bounded time."""

import contextlib
import gc
import math
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodyexp.model.errors import SettingsError
from bodyexp.model.world.scenario import MAX_DEPTH, MAX_EXPRESSION, MAX_VALUE, evaluate

NAMES = {"width": 1500.0, "length": 3000.0, "offset": 500.0, "robots": 2.0, "k": 1.0,
         "count": 4.0, "diameter": 300.0, "radius": 150.0, "pi": math.pi}  # fmt: skip
#: Seconds of CPU one evaluation may take, parse included, on a slow machine: the CPU of
#: the thread that evaluates, with the garbage collector paused (as timeit does), so that
#: neither other processes, nor other threads of this one, nor collecting what earlier
#: tests left count against it.
BOUND = 0.5


@contextlib.contextmanager
def _cpu_within(seconds: float, what: str):
    """Assert that the block takes less than ``seconds`` of this thread's CPU."""
    was = gc.isenabled()
    gc.disable()
    t0 = time.thread_time()
    try:
        yield
    finally:
        spent = time.thread_time() - t0
        if was:
            gc.enable()
    assert spent < seconds, (what, spent)


def _check(expr: str) -> None:
    with _cpu_within(BOUND, expr):
        try:
            value = evaluate(expr, NAMES, "walls[0].segment[1]")
        except SettingsError as e:
            assert str(e).startswith("walls[0].segment[1] = "), str(e)
        else:
            assert isinstance(value, float) and math.isfinite(value) and abs(value) <= MAX_VALUE


numbers = st.one_of(
    st.integers(-(10**30), 10**30).map(str),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(["0", "1", "-1", "1e308", "1e-308", "9" * 400, "0.5", "64", "65", "-65"]),
)
atoms = st.one_of(numbers, st.sampled_from([*NAMES, "unknown", "__import__", "x"]))


def _grow(children):
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/", "//", "%", "**", "<",
                                                  "<=", "==", "!=", ">"]), children)  # fmt: skip
    call = st.tuples(st.sampled_from(["cos", "sin", "tan", "sqrt", "abs", "min", "max", "floor",
                                      "ceil", "round", "exec", "open"]),
                     st.lists(children, max_size=4))  # fmt: skip
    return st.one_of(
        binary.map(lambda t: f"{t[0]} {t[1]} {t[2]}"),
        binary.map(lambda t: f"({t[0]}) {t[1]} ({t[2]})"),
        children.map(lambda c: f"-({c})"),
        call.map(lambda t: f"{t[0]}({', '.join(t[1])})"),
    )


expressions = st.recursive(atoms, _grow, max_leaves=40)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(expressions)
def test_generated_expressions_are_a_number_or_a_clean_refusal(expr):
    _check(expr)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=120))
def test_any_text_is_a_number_or_a_clean_refusal(expr):
    _check(expr)


@pytest.mark.parametrize(
    ("expr", "reason"),
    [
        ("round(1, -10**18)", "exceeds"),
        ("round(1, -10**9)", "round's digits"),
        ("round(1, 0.5)", "round's digits"),
        ("(10 ** 60) ** 60", "exceeds"),
        ("(10 ** 2) ** 65", "too large"),
        ("2 ** 2 ** 2 ** 2 ** 2 ** 2", "too large"),
        ("9 ** 9 ** 9", "too large"),
        ("(-8) ** 0.5", "not a real number"),
        ("-" * 200 + "1", "nested too deeply"),
        ("abs(" * 40 + "1" + ")" * 40, "nested too deeply"),
        ("+".join(["1"] * 300), "too long|nested too deeply"),
        ("1" + " + 1" * 200, "too long"),
        ("sqrt(-1)", "cannot be computed"),
        ("1 / 0", "cannot be computed"),
        ("tan(90)", "cannot be computed"),
        ("1e308 * 10", "not a finite number|exceeds"),
        ("1e13", "exceeds"),
        ("min()", "takes 1 to 16 arguments"),
        ("cos(1, 2)", "takes 1 arguments"),
        ("max(*[1])", "not allowed|arguments"),
        ("width.real", "only numbers"),
        ("'a' * 10", "only numbers"),
        ("[1] * 10**9", "only numbers"),
        ("1 < 2 < 3", "only numbers"),
        ("x" * (MAX_EXPRESSION + 1), "too long"),
        ("\x00", "not a valid expression"),
    ],
)
def test_hostile_expressions_are_refused_naming_why(expr, reason):
    import re

    with _cpu_within(BOUND, expr), pytest.raises(SettingsError, match=reason) as e:
        evaluate(expr, NAMES, "walls[0].segment[1]")
    assert str(e.value).startswith("walls[0].segment[1] = ")
    assert re.search(reason, str(e.value))


def test_the_language_still_computes():
    assert evaluate("length / 2 + width / 2", NAMES, "w") == 2250.0
    assert evaluate("round(2.567, 2)", NAMES, "w") == 2.57
    assert evaluate("2 ** 10", NAMES, "w") == 1024.0
    assert evaluate("(-2) ** 3", NAMES, "w") == -8.0
    assert evaluate("cos(90)", NAMES, "w") == 0.0
    assert evaluate("max(1, 2, 3) - min(4, 5)", NAMES, "w") == -1.0
    assert evaluate("width >= diameter", NAMES, "w") == 1.0
    assert evaluate("k % 2 * 180", NAMES, "w") == 180.0
    depth = "(" * (MAX_DEPTH // 2) + "1" + ")" * (MAX_DEPTH // 2)
    assert evaluate(depth, NAMES, "w") == 1.0
    assert evaluate("(" * 150 + "1" + ")" * 150, NAMES, "w") == 1.0  # parentheses add no depth


def test_a_scenario_file_with_a_hostile_expression_is_exit_2_naming_file_and_key(tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    f = tmp_path / "bad.toml"
    f.write_text('[scenario]\nsize = [3000, "round(1, -10**9)"]\n[[robots]]\n'
                 'start = [500, 100]\ngoal = [2500, 100]\n[[robots]]\nstart = [2500, 100]\n'
                 'goal = [500, 100]\n')  # fmt: skip
    with _cpu_within(5, "the run"):
        assert main(["run", "--scenario", str(f), "--trials", "5"]) == 2
    err = capsys.readouterr().err
    assert f"scenario {f}: scenario.size[1]" in err and "round's digits" in err
