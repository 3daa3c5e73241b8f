"""The shared validation helpers: unknown keys and unknown choices name the field and a fix."""

import pytest

from cachetraj.errors import InputError, check_choice, check_keys


def test_unknown_key_names_field_and_closest_key():
    with pytest.raises(InputError) as raised:
        check_keys({"budget_mni": 3}, ("budget_min", "speed_kmh"), source="s.toml", prefix="uav.")
    assert raised.value.field == "uav.budget_mni"
    assert str(raised.value) == (
        "s.toml: uav.budget_mni: unknown key; did you mean 'budget_min'? "
        "expected one of budget_min, speed_kmh"
    )


def test_known_keys_pass():
    check_keys({"a": 1, "b": 2}, ("a", "b", "c"))


def test_unknown_choice_suggests_the_closest():
    with pytest.raises(InputError, match="--engine: unknown engine 'higs-loop'; did you mean"):
        check_choice("higs-loop", ("highs-loop", "scip"), what="engine", field="--engine")
    with pytest.raises(InputError, match="unknown method 'zzz'; choose one of a, b"):
        check_choice("zzz", ("a", "b"), what="method", field="--method")
