"""Specification of brachio.trajectory: the run record and its .npz file."""

import numpy as np
import pytest

from brachio import BrachioError, Robot, Trajectory, simulate
from brachio.controllers import Controller


class Reporting(Controller):
    def __init__(self):
        self.n = 0

    def __call__(self, t, x):
        self.n += 1
        return np.array([0.5, -0.5])

    def step_info(self):
        return {"cost": 1.0 / self.n, "qp_status": "solved", "fallback": self.n == 2}


@pytest.fixture(scope="module")
def trajectory():
    x0 = np.array([-np.pi, 0.0, np.pi / 2, 0.0, 0.0, 0.0])
    return simulate(Robot(), x0, Reporting(), 0.3)


def test_save_load_round_trip(trajectory, tmp_path):
    """A saved trajectory loads back with the same arrays, stats, status and settings."""
    path = trajectory.save(tmp_path / "run.npz")
    loaded = Trajectory.load(path)
    for name in ("t", "q", "v", "u", "ee", "ee_vel", "control_t"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(trajectory, name))
    assert sorted(loaded.stats) == sorted(trajectory.stats)
    for name, values in trajectory.stats.items():
        np.testing.assert_array_equal(loaded.stats[name], values)
    assert loaded.status == trajectory.status and loaded.meta == trajectory.meta


def test_npz_has_named_arrays_without_pickles(trajectory, tmp_path):
    """The .npz holds t, q, v, u, ee, ee_vel and each stat by name, readable without pickle."""
    path = trajectory.save(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as data:
        for name in ("t", "q", "v", "u", "ee", "ee_vel", "cost", "solve_time", "qp_status"):
            assert name in data
        assert data["q"].shape == (31, 3) and data["u"].shape == (30, 2)


def test_failed_steps_and_views(trajectory):
    """failed_steps lists the fallback calls; x stacks q and v."""
    np.testing.assert_array_equal(trajectory.failed_steps, [1])
    assert trajectory.x.shape == (31, 6)
    assert trajectory.duration == pytest.approx(0.3)


def test_loading_a_foreign_npz_is_a_clear_error(tmp_path):
    """An .npz that brachio did not write is refused with its path."""
    path = tmp_path / "other.npz"
    np.savez(path, a=np.zeros(3))
    with pytest.raises(BrachioError, match="other.npz"):
        Trajectory.load(path)


def test_a_file_without_the_travel_fields_loads_with_none_and_no_events(trajectory, tmp_path):
    """A run of simulate (no grip, grasp, hand or events, as every file before travel) loads back so."""
    path = trajectory.save(tmp_path / "old.npz")
    with np.load(path) as data:
        assert not {"grip", "grasp", "hand"} & set(data.files)
    loaded = Trajectory.load(path)
    assert loaded.grip is None and loaded.grasp is None and loaded.hand is None and loaded.events == []
