"""The comparison tool itself: it sees a 1 mm change and refuses mismatched models."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.build import build_model, compare_models, random_poses


def test_a_moved_path_point_shows_up(source, models):
    moved = source.copy()
    points = moved.tables["path_points"]
    row = points.index[(points["muscle"] == "r_ic") & (points["point"] == 1)][0]
    points.loc[row, "x_m"] += 0.001
    report = compare_models(build_model("full", moved), models["full"], poses=100, seconds=0.05)
    assert 1e-5 < report.tendon_length_max_diff_m <= 0.001 + 1e-12
    assert report.moment_arm_max_diff_m > 0
    assert report.body_mass_max_diff_kg == 0


def test_identical_models_compare_exactly(models):
    report = compare_models(models["neck"], models["neck"], poses=20, seconds=0.1)
    assert report.tendon_length_max_diff_m == 0 and report.qpos_max_diff == 0
    assert report.qpos_motion > 0.01  # random excitation moves the neck


def test_models_with_different_joints_are_refused(models):
    with pytest.raises(ValueError, match="differ in their joints"):
        compare_models(models["neck"], models["full"], poses=1, seconds=0)


def test_random_poses_stay_within_limits(models):
    model = models["full"]
    poses = random_poses(model, 500, seed=3)
    limited = np.flatnonzero(model.jnt_limited)
    q = poses[:, model.jnt_qposadr[limited]]
    assert np.all(q >= model.jnt_range[limited, 0]) and np.all(q <= model.jnt_range[limited, 1])
    assert np.all(q.std(axis=0) > 0)
