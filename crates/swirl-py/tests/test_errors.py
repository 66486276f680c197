"""Bad input raises a one-line ValueError carrying the Rust message; nothing panics."""
from __future__ import annotations

import numpy as np
import pytest

import swirl
from conftest import FIXTURES, read_demo_dir

GOOD = read_demo_dir(sorted((FIXTURES / "synthetic").iterdir())[0])[0]


def one_line_value_error(fn, *args, **kwargs) -> str:
    with pytest.raises(ValueError) as e:
        fn(*args, **kwargs)
    msg = str(e.value)
    assert "\n" not in msg and msg
    assert type(e.value) is ValueError  # not PanicException or a subclass
    return msg


def test_wrong_rank():
    msg = one_line_value_error(swirl.segment, [GOOD[0], GOOD[1][:, 0]])
    assert "demos[1]" in msg and "2-D" in msg and "1-D" in msg
    msg = one_line_value_error(swirl.segment, [GOOD[0][None]])
    assert "3-D" in msg


def test_nan_names_the_state_and_column():
    bad = [g.copy() for g in GOOD]
    bad[2][5, 1] = np.nan
    msg = one_line_value_error(swirl.segment, bad, columns=["a", "b"])
    assert msg.startswith("demos[2]: ") and "state 5" in msg and "`b`" in msg and "not finite" in msg
    bad[2][5, 1] = np.inf
    assert "not finite" in one_line_value_error(swirl.segment, bad)


def test_ragged_demo():
    rows = [[0.0, 1.0], [1.0], [2.0, 3.0]]
    msg = one_line_value_error(swirl.segment, [GOOD[0], rows])
    assert "demos[1]" in msg and "ragged" in msg


def test_demos_of_different_widths():
    msg = one_line_value_error(swirl.segment, [GOOD[0], np.hstack([GOOD[1], GOOD[1]])])
    assert "demos[1]" in msg and "columns" in msg


def test_empty_demo_and_no_demo():
    msg = one_line_value_error(swirl.segment, [GOOD[0], np.zeros((0, 2))])
    assert msg == "demos[1]: no states"
    assert "no demonstration" in one_line_value_error(swirl.segment, [])
    assert "single 2-D array" in one_line_value_error(swirl.segment, GOOD[0])


def test_non_numeric_values():
    msg = one_line_value_error(swirl.segment, [GOOD[0], [["a", "b"]]])
    assert "demos[1]" in msg


def test_bad_parameters_carry_the_crate_message():
    msg = one_line_value_error(swirl.segment, GOOD, window=0)
    assert "window" in msg
    msg = one_line_value_error(swirl.segment, GOOD, windw=3)
    assert "unknown field `windw`" in msg
    msg = one_line_value_error(swirl.segment, GOOD, gamma=0.5)
    assert "gamma needs" in msg
    assert "prune" in one_line_value_error(swirl.segment, GOOD, prune=2.0)
    assert "unknown preset" in one_line_value_error(swirl.segment, GOOD, preset="nope")


def test_column_names_must_match_width():
    msg = one_line_value_error(swirl.segment, GOOD, columns=["a"])
    assert "column names" in msg


def test_learn_rewards_and_train_errors():
    seg = swirl.segment(GOOD)
    # Demonstrations that are not the segmentation's.
    one_line_value_error(swirl.learn_rewards, GOOD[:2], seg)
    assert "unknown" in one_line_value_error(swirl.learn_rewards, GOOD, seg, model="nowhere").lower()
    assert "method" in one_line_value_error(swirl.train, "gridworld", method="sarsa", steps=10)
    assert "steps" in one_line_value_error(swirl.train, "gridworld", method="q", steps=0)
    assert "needs demos" in one_line_value_error(swirl.train, "gridworld", method="swirl", steps=10)
    assert "unknown field" in one_line_value_error(swirl.train, "gridworld", method="q", steps=10, epsilonn=0.1)
    assert "epsilon" in one_line_value_error(swirl.train, "gridworld", method="q", steps=10, epsilon=2.0)


def test_policy_and_rewards_inputs_checked():
    pol, _ = swirl.train("gridworld", method="q", steps=200, seed=0)
    assert "dimension" in one_line_value_error(pol.act, np.zeros(3))
    assert "not finite" in one_line_value_error(pol.act, np.array([np.nan, 0.0]))
    assert "<json>:1" in one_line_value_error(swirl.Segmentation.from_json, "{\"regions\": 3}")
    one_line_value_error(swirl.Segmentation.from_json, "not json")
    one_line_value_error(swirl.Rewards.from_json, "{}")
