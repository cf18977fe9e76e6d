# Copyright 2026 motionte_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Resampling, interpolation, root removal and mean-pose normalisation."""

from motionte_ros.data import preprocess
import numpy as np
import pytest


def _sine(fps, seconds, hz, shape=()):
    t_s = np.arange(int(round(fps * seconds))) / fps
    return t_s, np.sin(2 * np.pi * hz * t_s).reshape((-1,) + (1,) * len(shape)) * np.ones(shape)


def test_120_to_60_keeps_a_slow_sinusoid():
    t_s, x = _sine(120, 5.0, 2.0, shape=(24, 3))
    y = preprocess.resample(x, 120.0, 60.0)
    assert y.shape == (300, 24, 3)
    expected = np.sin(2 * np.pi * 2.0 * np.arange(300) / 60.0)[:, None, None]
    np.testing.assert_allclose(y, np.broadcast_to(expected, y.shape), atol=2e-3)


def test_120_to_60_attenuates_above_the_new_nyquist_rate():
    _, x = _sine(120, 5.0, 40.0)  # would alias to 20 Hz if merely decimated
    y = preprocess.resample(x, 120.0, 60.0)
    assert np.abs(x[::2]).max() > 0.8  # plain decimation keeps an alias
    assert np.abs(y[20:-20]).max() < 0.01


def test_resampling_keeps_a_linear_trend_to_the_edges():
    t_s = np.arange(240) / 120.0
    walk = np.stack([1.3 * t_s, -0.2 * t_s, 0.9 + 0 * t_s], axis=1)  # (F, 3) root walking
    y = preprocess.resample(walk, 120.0, 60.0)
    np.testing.assert_allclose(y, walk[::2], atol=1e-6)


def test_25_to_60_interpolation_hits_the_original_samples():
    t_s, x = _sine(25, 4.0, 1.5, shape=(2,))
    y = preprocess.resample(x, 25.0, 60.0)
    assert y.shape[0] == int((len(x) - 1) * 60 / 25) + 1
    # Every 5th input (0.2 s) coincides with every 12th output sample.
    np.testing.assert_allclose(y[::12], x[::5], atol=1e-12)
    # Between samples it is the straight line: output 6 (0.1 s) is halfway from input 2 to 3.
    np.testing.assert_allclose(y[6], 0.5 * (x[2] + x[3]), atol=1e-12)


def test_30_and_50_to_60_and_same_rate():
    for fps in (30.0, 50.0):
        t_s = np.arange(int(fps * 2)) / fps
        y = preprocess.resample(3.0 * t_s[:, None], fps, 60.0)
        np.testing.assert_allclose(y[:, 0], 3.0 * np.arange(y.shape[0]) / 60.0, atol=1e-12)
    x = np.random.default_rng(0).normal(size=(10, 24, 3))
    np.testing.assert_array_equal(preprocess.resample(x, 60.0, 60.0), x)


def test_interpolate_at_irregular_times():
    times_s = np.array([0.0, 0.1, 0.35, 0.4])
    values = np.array([[0.0], [1.0], [2.0], [-2.0]])
    out = preprocess.interpolate_at(times_s, values, np.array([0.0, 0.05, 0.225, 0.375, 0.4]))
    np.testing.assert_allclose(out[:, 0], [0.0, 0.5, 1.5, 0.0, -2.0])
    with pytest.raises(ValueError, match='outside'):
        preprocess.interpolate_at(times_s, values, np.array([0.5]))
    with pytest.raises(ValueError, match='increasing'):
        preprocess.interpolate_at(np.array([0.0, 0.0]), values[:2], np.array([0.0]))


def test_remove_root_and_normalize_round_trip():
    rng = np.random.default_rng(1)
    positions = rng.normal(size=(50, 24, 3))
    centred, root_m = preprocess.remove_root(positions)
    np.testing.assert_array_equal(root_m, positions[:, 0])
    np.testing.assert_allclose(centred[:, 0], 0.0)
    np.testing.assert_allclose(centred[:, 5], positions[:, 5] - positions[:, 0])
    normalized, root_m, mean_pose_m = preprocess.normalize(positions)
    np.testing.assert_allclose(normalized.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(mean_pose_m, centred.mean(axis=0))
    np.testing.assert_allclose(preprocess.denormalize(normalized, root_m, mean_pose_m),
                               positions, atol=1e-12)
    np.testing.assert_allclose(preprocess.denormalize(normalized, None, mean_pose_m), centred,
                               atol=1e-12)
