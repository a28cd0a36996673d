"""Gait events, stride segmentation and phase normalisation on hand-made signals."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.gait import (
    contact_events,
    contact_from_force,
    contact_from_kinematics,
    normalise,
    segment_strides,
)

SAMPLES = np.arange(4000)
TIME = SAMPLES / 1000.0  # 1 kHz, integer sample arithmetic keeps the edges exact


def _contact(period: int = 1000, stance: int = 400, first_strike: int = 200) -> np.ndarray:
    return ((SAMPLES - first_strike) % period < stance) & (SAMPLES >= first_strike)


def test_events_from_force_and_kinematics():
    force = np.where(_contact(), 800.0, 0.0)
    strikes, toe_offs = contact_events(TIME, contact_from_force(force))
    assert np.allclose(strikes, [0.2, 1.2, 2.2, 3.2], atol=1e-9)
    assert np.allclose(toe_offs, [0.6, 1.6, 2.6, 3.6], atol=1e-9)
    height = np.where(_contact(), 0.01, 0.2)
    speed = np.where(_contact(), 0.1, 3.0)
    assert np.array_equal(contact_from_kinematics(height, speed), _contact())


def test_strides_and_duty_factor():
    strikes, toe_offs = contact_events(TIME, _contact())
    strides = segment_strides(strikes, toe_offs)
    assert len(strides.strikes) == 3 and strides.dropped == []
    assert strides.duty_factor == pytest.approx(0.4, abs=1e-6)


def test_an_outlier_stride_is_dropped_and_reported():
    strikes = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 10.0])
    toe_offs = strikes[:-1] + 0.4
    strides = segment_strides(strikes, toe_offs)
    assert strides.dropped == [(7.0, 10.0)] and len(strides.strikes) == 7


def test_no_stride_is_a_clear_error():
    with pytest.raises(ValueError, match="no complete stride"):
        segment_strides(np.array([0.5]), np.array([]))


def test_stance_and_swing_are_resampled_separately():
    strikes, toe_offs = contact_events(TIME, _contact())
    strides = segment_strides(strikes, toe_offs)
    cycle, normalised = normalise(TIME, TIME, strides, stance_pct=50.0, points=101)
    first = normalised[0]
    assert first[0] == pytest.approx(0.2) and first[50] == pytest.approx(0.6)  # toe-off at 50 %
    assert first[100] == pytest.approx(1.2) and first[25] == pytest.approx(0.4)
    assert first[75] == pytest.approx(0.9)  # halfway through swing
    _, observed = normalise(TIME, TIME, strides, stance_pct=None, points=101)
    assert observed[0][40] == pytest.approx(0.6)  # duty factor 0.4: toe-off at 40 %
    _, columns = normalise(TIME, np.stack([TIME, 2 * TIME], axis=1), strides)
    assert columns.shape == (3, 101, 2) and columns[0, 50, 1] == pytest.approx(1.2)


def test_contact_flicker_is_no_stride():
    from workbench.gait import NoStrideError, segment_strides

    # a foot bouncing every 0.1 s: six "strides", none plausible
    strikes, toe_offs = np.arange(0, 0.7, 0.1), np.arange(0.05, 0.7, 0.1)
    with pytest.raises(NoStrideError, match="at least 0.25 s"):
        segment_strides(strikes, toe_offs)
    kept = segment_strides(np.array([0.0, 0.1, 0.9, 1.7]), np.array([0.05, 0.4, 1.2]))
    assert list(kept.strikes) == [0.1, 0.9] and list(kept.ends) == [0.9, 1.7]


def test_otsu_threshold_splits_two_groups_by_hand():
    from workbench.gait import otsu_threshold, stance_thresholds

    values = np.concatenate([np.full(60, 0.02), np.full(40, 0.30)])
    threshold = otsu_threshold(values)
    assert 0.02 < threshold < 0.30
    assert (values < threshold).sum() == 60
    heights, speeds = stance_thresholds(np.column_stack([values, values + 1.0]),
                                        np.column_stack([values * 10, values * 10]))
    assert 1.02 < heights[1] < 1.30 and 0.2 < speeds[0] < 3.0
    assert otsu_threshold(np.full(5, 0.1)) == 0.1  # one group: everything below or at it
