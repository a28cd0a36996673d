"""EMG timing and metrics against hand-computed cases; the vendored reference data."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.build import load_source
from workbench.emg import (
    best_shift_correlation,
    circular_difference,
    emg_envelope,
    envelope_intervals,
    intervals_of,
    jaccard,
    load_muscle_map,
    load_reference_timing,
    on_intervals,
    timing_errors,
    unmapped,
)

CYCLE = np.arange(0, 100, 0.5)  # 200 samples, 0.5 % apart


def _signal(*bursts):
    values = np.zeros_like(CYCLE)
    for onset, offset, height in bursts:
        values[(CYCLE >= onset) & (CYCLE < offset)] = height
    return values


def test_on_off_by_hysteresis():
    signal = _signal((20, 40, 0.5))
    signal[(CYCLE >= 40) & (CYCLE < 45)] = 0.07  # between the thresholds: still on
    assert on_intervals(CYCLE, signal) == [(20.0, 45.0)]
    assert on_intervals(CYCLE, _signal((60, 70, 0.08))) == []  # never above 0.1


def test_a_burst_through_the_cycle_end_is_one_wrapping_interval():
    signal = _signal((85, 100, 0.6), (0, 10, 0.6), (40, 50, 0.3))
    assert on_intervals(CYCLE, signal) == [(85.0, 10.0), (40.0, 50.0)]
    assert on_intervals(CYCLE, np.full_like(CYCLE, 0.5)) == [(0.0, 99.5)]


def test_circular_errors_and_matching():
    assert circular_difference(2.0, 98.0) == pytest.approx(4.0)
    assert circular_difference(98.0, 2.0) == pytest.approx(-4.0)
    errors = timing_errors([(5.0, 40.0), (70.0, 90.0)], [(95.0, 38.0)])
    assert errors == [{"burst": 1, "onset_error_pct": pytest.approx(10.0),
                       "offset_error_pct": pytest.approx(2.0)}]
    assert np.isnan(timing_errors([], [(10.0, 20.0)])[0]["onset_error_pct"])


def test_jaccard_hand_computed():
    assert jaccard([(0, 50)], [(25, 75)]) == pytest.approx(25 / 75, abs=2e-3)
    assert jaccard([(90, 10)], [(0, 10)]) == pytest.approx(10 / 20, abs=2e-3)  # wrap
    assert jaccard([], []) == 1.0 and jaccard([(0, 10)], []) == 0.0


def test_best_shift_correlation_finds_a_known_delay():
    first = np.exp(-((CYCLE - 30) / 8) ** 2)
    second = np.exp(-((CYCLE - 42) / 8) ** 2)  # 12 % later
    r, shift = best_shift_correlation(first, second)
    assert r == pytest.approx(1.0, abs=1e-9) and shift == pytest.approx(-12.0)
    assert np.isnan(best_shift_correlation(first, np.ones_like(first))[0])  # a flat envelope


def test_raw_emg_envelope_timing():
    rate = 2000.0
    time = np.arange(0, 1.0, 1 / rate)  # one 1 s cycle
    noise = np.random.default_rng(0).normal(0, 1, time.size)
    raw = noise * np.where((time >= 0.3) & (time < 0.6), 1.0, 0.02)
    envelope = emg_envelope(raw, rate)
    intervals = envelope_intervals(time * 100, envelope, fraction=0.3)
    assert len(intervals) == 1
    onset, offset = intervals[0]
    assert abs(onset - 30) < 5 and abs(offset - 60) < 5


def test_reference_data_is_vendored_and_joined():
    timing = load_reference_timing()
    assert set(timing.muscle) >= {"FPD4", "GL", "TC", "ILFBa", "CFP"} and len(set(timing.muscle)) == 16
    # FPD4 in Marsh 2004: 80.8 -> 100 and 0 -> 36.9 in the table; one burst here.
    assert intervals_of(timing, "FPD4", "EMG_Marsh2004_guineafowl_1.5ms") == [(80.8, 36.9)]
    assert len(timing) == 76


def test_every_reference_muscle_maps_to_model_muscles():
    mapping = load_muscle_map()
    assert mapping["TC"] == ["r_tcf", "r_tct"] and len(mapping) == 16
    assert unmapped(mapping, set(load_source().tables["muscles"]["name"])) == {}
    assert unmapped({"XYZ": ["r_xyz"]}, {"r_ic"}) == {"XYZ": ["r_xyz"]}
