"""Exploration schedules: values at the breakpoints and between them."""

import pytest
from phalanx.collectors import ExplorationConfig, LinearSchedule, PiecewiseLinearSchedule


def test_piecewise_linear_values_at_and_between_breakpoints():
    schedule = PiecewiseLinearSchedule(frames=[0, 100, 300], values=[1.0, 0.5, 0.01])
    assert schedule(-5) == 1.0
    assert schedule(0) == 1.0
    assert schedule(50) == pytest.approx(0.75)
    assert schedule(100) == pytest.approx(0.5)
    assert schedule(200) == pytest.approx(0.255)
    assert schedule(300) == pytest.approx(0.01)
    assert schedule(10_000) == pytest.approx(0.01)


def test_linear_schedule_chapter_5():
    schedule = LinearSchedule(start=0.5, end=0.01, frames=1000)
    assert schedule(0) == 0.5
    assert schedule(500) == pytest.approx(0.255)
    assert schedule(1000) == pytest.approx(0.01)
    assert schedule(5000) == pytest.approx(0.01)


def test_exploration_config_builds_each_kind():
    piecewise = ExplorationConfig(anneal_frames=1000).build()
    assert piecewise(0) == 1.0 and piecewise(100) == pytest.approx(0.5)
    assert piecewise(1000) == pytest.approx(0.01)
    linear = ExplorationConfig(kind="linear", anneal_frames=10, values=[0.5, 0.01]).build()
    assert linear(5) == pytest.approx(0.255)
    assert ExplorationConfig(kind="constant", values=[0.1]).build()(10**9) == pytest.approx(0.1)


def test_bad_schedules_are_clear_errors():
    with pytest.raises(ValueError, match="'cosine'"):
        ExplorationConfig(kind="cosine").build()
    with pytest.raises(ValueError, match="non-decreasing"):
        PiecewiseLinearSchedule(frames=[0, 10, 5], values=[1, 0.5, 0.1])
    with pytest.raises(ValueError, match="same positive length"):
        PiecewiseLinearSchedule(frames=[0, 10], values=[1.0])
