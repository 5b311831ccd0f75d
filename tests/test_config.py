import dataclasses

import pytest

from bodyexp import Settings, SettingsError, from_dict, load_toml
from bodyexp.model.config import describe, parse_assignment
from bodyexp.model.loop.spaces import n_actions, n_states


def test_defaults_are_the_model_contract():
    s = Settings()
    assert (s.robot.diameter, s.robot.speed_min, s.robot.speed_max) == (300, 10, 40)
    assert (s.robot.speed_step, s.robot.turn_step, s.robot.dt) == (2, 45, 1.0)
    lr = s.learning
    assert (lr.alpha, lr.gamma, lr.temperature, lr.mu, lr.collision_reward) == (
        0.04, 0.9, 0.2, 0.1, -5)  # fmt: skip
    assert s.run.max_steps == 3000 and s.run.convergence_streak == 100
    assert s.sensing.near_distance == 1000 and s.sensing.wall_range == 500
    assert s.sensing.fast_speed == 25 and s.sensing.goal_tolerance == 150
    assert s.robot.initial_speed == 40 and s.adjustment.rule == "boltzmann"
    # distance in the reward measured in cm (docs/sensitivity.md): mu stays the paper's 0.1
    assert s.learning.distance_unit == 10.0


def test_state_and_action_counts_per_case():
    assert n_states(Settings()) == 4320 and n_actions(Settings()) == 10
    b = Settings().replace(**{"case.name": "B"})
    assert n_states(b) == 4320 and n_actions(b) == 5
    c = Settings().replace(**{"case.name": "C"})
    assert n_states(c) == 720 and n_actions(c) == 5


def test_settings_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Settings().learning.alpha = 0.5  # type: ignore[misc]


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [
        ("learning.temperature", 0, "learning.temperature"),
        ("learning.temperature", -1, "(0, "),
        ("learning.temperature", "nan", "a finite number"),
        ("learning.collision_reward", float("-inf"), "a finite number"),
        ("learning.q_init", float("nan"), "a finite number"),
        ("learning.mu", "inf", "a finite number"),
        ("robot.dt", "inf", "a finite number"),
        ("robot.turn_step", "inf", "a finite number"),
        ("robot.turn_step", 360, "heading 180"),
        ("robot.turn_step", 0.5, "[1, 360]"),
        ("world.width", "inf", "a finite number"),
        ("world.width", 1e300, "(0, 10000000] mm"),
        ("world.start_offset", 1450, "requires length - 2 * offset >= diameter"),
        ("run.max_steps", 99999999999999999999, "an integer of 64 bits"),
        ("run.max_steps", 10**9, "[1, 10000000]"),
        ("run.convergence_streak", 10**12, "[1, 1000000000]"),
        ("run.trials", 2.5, "an integer"),
        ("world.width", {}, "a number, not a table"),
        ("world.width", [1, 2], "a number, not a list"),
        ("case.name", {"x": 1}, "a string, not a table"),
        ("learning.alpha", 0, "(0, 1]"),
        ("learning.alpha", 1.5, "(0, 1]"),
        ("learning.gamma", 2, "[0, 1]"),
        ("world.name", "maze", "a shipped scenario (circle-6, corridor-3, crossroad"),
        ("case.name", "Z", "A, B, C, D, E, F, ORCA"),
        ("adjustment.rule", "sometimes", "boltzmann, greedy, always, never"),
        ("world.width", 299, "robot.diameter"),
        ("robot.turn_step", 50, "divisor of 360"),
        ("robot.initial_speed", 50, "[10, 40]"),
        ("run.trials", 0, "[1, "),
        ("run.trials", "many", "an integer"),
        ("learning.alpha", "fast", "a number"),
        ("run.stop_at_convergence", "perhaps", "true or false"),
        ("case.request_lifetime", -1, "[0, "),
    ],
)
def test_bad_values_name_the_key_and_what_is_allowed(key, value, words):
    with pytest.raises(SettingsError) as e:
        from_dict({key: value})
    assert key in str(e.value) and words in str(e.value)


def test_crossroad_wider_than_its_square_is_refused():
    with pytest.raises(SettingsError, match=r"world\.width"):
        from_dict({"world.name": "crossroad", "world.width": 3100})


@pytest.mark.parametrize("key", ["learning.alfa", "robots.diameter", "width"])
def test_unknown_keys_are_errors(key):
    with pytest.raises(SettingsError, match="unknown setting"):
        from_dict({key: 1})


def test_toml_nested_sections_and_dotted_overrides(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[world]\nname = "crossroad"\nwidth = 1200\n[learning]\nalpha = 0.1\n')
    s = load_toml(f)
    assert s.world.name == "crossroad" and s.world.width == 1200.0 and s.learning.alpha == 0.1
    s2 = s.replace(**{"learning.alpha": "0.2"})
    assert s2.learning.alpha == 0.2 and s2.world.width == 1200.0


def test_toml_errors(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[world\nwidth = 1")
    with pytest.raises(SettingsError, match="not valid TOML"):
        load_toml(f)
    f.write_text("[world]\nlength_mm = 1")
    with pytest.raises(SettingsError, match=r"world\.length_mm"):
        load_toml(f)
    with pytest.raises(SettingsError, match="does not exist"):
        load_toml(tmp_path / "missing.toml")


def test_hash_is_stable_and_sensitive():
    a = Settings()
    assert a.hash == Settings().hash == from_dict({}).hash
    assert len(a.hash) == 16
    assert a.replace(**{"learning.alpha": 0.05}).hash != a.hash
    # known value: changing it means every stored run's identity changes
    assert a.to_json().startswith('{"adjustment":{"rule":"boltzmann"}')


def test_parse_assignment():
    assert parse_assignment("learning.alpha=0.3") == ("learning.alpha", "0.3")
    with pytest.raises(SettingsError, match=r"SECTION\.KEY=VALUE"):
        parse_assignment("alpha")


def test_every_setting_is_documented_with_its_source():
    rows = describe()
    assert len(rows) == sum(len(dataclasses.fields(type(getattr(Settings(), f.name))))
                            for f in dataclasses.fields(Settings))  # fmt: skip
    for key, _typ, _default, doc in rows:
        assert doc, key
        assert "(P" in doc or "(D" in doc or "D)" in doc or "P)" in doc, key


#: Numeric settings whose range depends on other settings: checked by their section's
#: ``validate`` rather than by a declared range.
CROSS_CHECKED = {"world.start_offset", "world.robots", "robot.speed_max", "robot.initial_speed"}


def test_every_numeric_setting_declares_its_range_and_every_text_its_choices():
    for sec in dataclasses.fields(Settings):
        for f in dataclasses.fields(sec.default_factory):
            key, m = f"{sec.name}.{f.name}", f.metadata
            if f.type in ("int", "float") and key not in CROSS_CHECKED:
                assert m.get("lo") is not None and m.get("hi") is not None, key
            if f.type == "str" and key != "world.name":  # a name or a file
                assert m.get("choices"), key


def test_the_parameter_vector_holds_every_setting_the_kernel_reads():
    from bodyexp.model.config import kernel_settings
    from bodyexp.model.loop.layout import SLOT, pack

    s = Settings().replace(**{"learning.temperature": 0.37, "robot.decide": "every-cycle",
                              "sensing.sectors_centred": False,
                              "case.hearing_range": 777.0})  # fmt: skip
    p = pack(s)
    declared = dict(kernel_settings())
    assert p[SLOT["learning.temperature"]] == 0.37 and p[SLOT["case.hearing_range"]] == 777.0
    assert p[SLOT["robot.decide"]] == 1.0 and p[SLOT["sensing.sectors_centred"]] == 0.0
    for key, value in declared.items():
        assert p[SLOT[key]] == value(s), key
    assert sorted(SLOT.values()) == list(range(len(SLOT)))  # one slot each, none shared


def test_a_new_setting_is_one_declaration():
    """A setting added to a section as one ``setting(...)`` line is range-checked with its
    unit and, declared for the kernel, has a slot of p in its declaration's place."""
    from bodyexp.model import config

    @dataclasses.dataclass(frozen=True)
    class Robot(config.RobotSettings):
        wobble: float = config.setting(0.5, lo=0, hi=2, unit="mm/s", kernel=True)

    @dataclasses.dataclass(frozen=True)
    class WithWobble(Settings):
        robot: Robot = dataclasses.field(default_factory=Robot)

    keys = [k for k, _ in config.kernel_settings(WithWobble)]
    assert "robot.wobble" in keys and keys.index("robot.wobble") < keys.index(
        "sensing.near_distance"
    )
    value = dict(config.kernel_settings(WithWobble))["robot.wobble"]
    assert value(WithWobble(robot=Robot(wobble=1.25))) == 1.25
    config._declared("robot", Robot(wobble=2.0))  # within its range
    with pytest.raises(SettingsError, match=r"robot\.wobble = 2\.5 is not allowed: a number in "
                                            r"\[0, 2\] mm/s"):  # fmt: skip
        config._declared("robot", Robot(wobble=2.5))
