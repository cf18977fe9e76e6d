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

"""Live evaluation: forecasts scored against later frames, checked against hand values."""

from motionte_ros.body import skeleton
from motionte_ros.online.live_eval import LiveEvalConfig, LiveEvaluator
import numpy as np
import pytest
import torch

torch.set_num_threads(1)

NAMES = skeleton.JOINT_NAMES
T0 = 10 ** 12
OBS_NS = 1_000_000_000 // 120       # observations at 120 Hz (8.333 ms)
PERIOD_NS = 16_666_667              # forecasts at 60 Hz
SPEED = 0.3                         # m/s of the left hip along x


def _truth(stamp_ns):
    """Return the true pose: static but the left hip, moving at SPEED along x; root at 0."""
    pose = np.array(skeleton.rest_pose_m(), dtype=np.float64)
    pose -= pose[0]
    pose[1, 0] += SPEED * (stamp_ns - T0) / 1e9
    return pose


def _forecast(stamp_ns, frames=60, shift_m=(0.01, 0.0, 0.0)):
    """Return the true future with every non-root joint shifted by shift_m."""
    out = np.stack([_truth(stamp_ns + (k + 1) * PERIOD_NS) for k in range(frames)])
    out[:, 1:] += np.asarray(shift_m)
    return out


def _feed(evaluator, start_ns, end_ns, body='0', names=NAMES, order=None):
    stamp = start_ns
    while stamp <= end_ns:
        pose = _truth(stamp)
        evaluator.add_frame(body, stamp, names, pose if order is None else pose[order])
        stamp += OBS_NS


def test_a_forecast_is_scored_per_horizon_only_when_its_frames_have_arrived():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0, 1000.0)))
    stamp = T0 + 12 * OBS_NS
    _feed(evaluator, T0, stamp)
    evaluator.add_forecast('0', 'h_te', stamp, PERIOD_NS, NAMES, _forecast(stamp))
    assert evaluator.summary('0', 'h_te').counts.tolist() == [0, 0]
    # 80 ms is forecast frame 5 at 60 Hz, 83.3 ms after the stamp.
    _feed(evaluator, stamp + OBS_NS, stamp + 10 * OBS_NS)           # 83.33333 ms
    assert evaluator.summary('0', 'h_te').counts.tolist() == [0, 0]
    _feed(evaluator, stamp + 11 * OBS_NS, stamp + 11 * OBS_NS)      # 91.7 ms
    s = evaluator.summary('0', 'h_te')
    assert s.counts.tolist() == [1, 0] and np.isnan(s.mean_error_mm[1])
    _feed(evaluator, stamp + 12 * OBS_NS, stamp + 130 * OBS_NS)     # past 1000 ms
    s = evaluator.summary('0', 'h_te')
    assert s.counts.tolist() == [1, 1] and s.completed == 1 and s.dropped == 0
    # Every non-root joint is 10 mm off: the root-relative MPJPE is 10 mm.
    np.testing.assert_allclose(s.mean_error_mm, [10.0, 10.0], atol=1e-6)
    # Zero velocity holds the pose: only the hip is off, by SPEED x (frame 5 = 83.3 ms,
    # frame 60 = 1000 ms), averaged over the 23 non-root joints.
    np.testing.assert_allclose(s.baseline_error_mm,
                               [SPEED * 83.33333 / 23, SPEED * 1000.0 / 23], rtol=1e-5)
    matched = evaluator.last_matched['0']
    np.testing.assert_allclose(matched.truth_m[-1], _truth(stamp + 60 * PERIOD_NS), atol=1e-9)


def test_the_global_error_sees_the_pelvis_that_the_root_relative_error_leaves_out():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0, 1000.0)))
    stamp = T0 + 12 * OBS_NS
    _feed(evaluator, T0, stamp)
    forecast = _forecast(stamp, shift_m=(0, 0, 0))
    forecast += np.array([0.0, 0.024, 0.0])  # the whole body, pelvis too, 24 mm off along y
    evaluator.add_forecast('0', 'h_te', stamp, PERIOD_NS, NAMES, forecast)
    _feed(evaluator, stamp + OBS_NS, stamp + 130 * OBS_NS)
    s = evaluator.summary('0', 'h_te')
    np.testing.assert_allclose(s.mean_error_mm, [0.0, 0.0], atol=1e-6)   # about the pelvis
    np.testing.assert_allclose(s.global_error_mm, [24.0, 24.0], atol=1e-6)  # in the room
    # Zero velocity in the fixed frame: only the hip moves, over all 24 joints.
    np.testing.assert_allclose(s.global_baseline_mm,
                               [SPEED * 83.33333 / 24, SPEED * 1000.0 / 24], rtol=1e-5)


def test_truth_between_observations_is_interpolated():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0,)))
    stamp = T0 + 3 * OBS_NS + OBS_NS // 2   # between two observations
    _feed(evaluator, T0, T0 + 60 * OBS_NS)
    evaluator.add_forecast('0', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp, frames=10,
                                                                        shift_m=(0, 0, 0)))
    s = evaluator.summary('0', 'm')
    assert s.counts.tolist() == [1]
    np.testing.assert_allclose(s.mean_error_mm, [0.0], atol=1e-6)


def test_a_jump_back_in_time_resets_the_body_and_drops_its_pending_forecasts():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0,)))
    stamp = T0 + 12 * OBS_NS
    _feed(evaluator, T0, stamp)
    evaluator.add_forecast('0', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp))
    _feed(evaluator, T0, T0 + 20 * OBS_NS)       # the loop wrapped: stamps start again
    s = evaluator.summary('0', 'm')
    assert (s.counts.tolist(), s.dropped, s.resets) == ([0], 1, 1)
    # A gap longer than max_gap_s resets too.
    _feed(evaluator, T0 + 10 ** 9, T0 + 10 ** 9)
    assert evaluator.summary('0', 'm').resets == 2


def test_root_relative_ignores_a_shifted_body_and_global_does_not():
    for root_relative, expected in ((True, 0.0), (False, 20.0)):
        evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(160.0,),
                                                 root_relative=root_relative))
        stamp = T0 + 12 * OBS_NS
        _feed(evaluator, T0, stamp)
        forecast = _forecast(stamp, frames=20, shift_m=(0, 0, 0))
        forecast[:, :, 2] += 0.02                 # the whole body 20 mm up
        evaluator.add_forecast('0', 'm', stamp, PERIOD_NS, NAMES, forecast)
        _feed(evaluator, stamp + OBS_NS, stamp + 40 * OBS_NS)
        np.testing.assert_allclose(evaluator.summary('0', 'm').mean_error_mm, [expected],
                                   atol=1e-6)


def test_joints_are_matched_by_name_and_bodies_are_kept_apart():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0,)))
    order = np.arange(len(NAMES))[::-1]
    stamp = T0 + 12 * OBS_NS
    _feed(evaluator, T0, stamp + 20 * OBS_NS, body='r', names=tuple(np.array(NAMES)[order]),
          order=order)
    _feed(evaluator, T0, stamp + 20 * OBS_NS, body='s')
    evaluator.add_forecast('r', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp, frames=10))
    evaluator.add_forecast('s', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp, frames=10,
                                                                        shift_m=(0, 0.02, 0)))
    assert evaluator.bodies() == ('r', 's')
    np.testing.assert_allclose(evaluator.summary('r', 'm').mean_error_mm, [10.0], atol=1e-6)
    np.testing.assert_allclose(evaluator.summary('s', 'm').mean_error_mm, [20.0], atol=1e-6)


def test_forecasts_that_cannot_be_scored_are_counted_as_dropped():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0,)))
    _feed(evaluator, T0, T0 + 5 * OBS_NS)
    stale = T0 - 10 ** 9   # older than every kept frame
    evaluator.add_forecast('0', 'm', stale, PERIOD_NS, NAMES, _forecast(stale))
    evaluator.add_forecast('0', 'm', T0, PERIOD_NS, ('nose',) * 24, _forecast(T0))
    assert evaluator.summary('0', 'm').dropped == 2


def test_horizons_past_the_forecast_and_bad_configs_raise():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(1000.0,)))
    _feed(evaluator, T0, T0 + 5 * OBS_NS)
    evaluator.add_forecast('0', 'm', T0, PERIOD_NS, NAMES, _forecast(T0, frames=10))
    with pytest.raises(ValueError, match='reach past'):
        evaluator.summary('0', 'm')
    with pytest.raises(ValueError, match='horizons_ms'):
        LiveEvalConfig(horizons_ms=(0.0,))
    with pytest.raises(ValueError, match='forecast'):
        evaluator.add_forecast('0', 'm', T0, PERIOD_NS, NAMES, np.zeros((10, 3, 3)))


def test_a_forecast_arriving_before_its_frames_waits_for_them():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0,)))
    stamp = T0 + 12 * OBS_NS
    evaluator.add_forecast('0', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp, frames=10))
    _feed(evaluator, T0, stamp + 20 * OBS_NS)
    s = evaluator.summary('0', 'm')
    assert (s.counts.tolist(), s.dropped) == ([1], 0)
    np.testing.assert_allclose(s.mean_error_mm, [10.0], atol=1e-6)


def test_a_new_forecast_layout_restarts_the_statistics():
    evaluator = LiveEvaluator(LiveEvalConfig(horizons_ms=(80.0,)))
    stamp = T0 + 12 * OBS_NS
    _feed(evaluator, T0, stamp)
    evaluator.add_forecast('0', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp, frames=10))
    evaluator.add_forecast('0', 'm', stamp, PERIOD_NS, NAMES, _forecast(stamp, frames=20))
    _feed(evaluator, stamp + OBS_NS, stamp + 60 * OBS_NS)
    s = evaluator.summary('0', 'm')
    assert (len(s.frame_counts), s.counts.tolist(), s.dropped) == (20, [1], 1)
