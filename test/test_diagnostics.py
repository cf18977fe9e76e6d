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

"""Diagnostics semantics on synthetic event times (no ROS graph)."""

from motionte_ros.online.diagnostics import (ERROR, foreign_publishers, FrequencyStatus,
                                             HealthConfig, OK, PredictorHealth, RecentCounts,
                                             ResetRate, sim_clock_check, STALE,
                                             TimeStampStatus, WARN)
import pytest


def _ticks(status, rate_hz, start_s, end_s):
    """Tick `status` at `rate_hz` over [start_s, end_s)."""
    n = int(round((end_s - start_s) * rate_hz))
    status.tick(n)


def test_frequency_status_measures_over_the_last_window_size_runs():
    f = FrequencyStatus(min_hz=30.0, max_hz=30.0, tolerance=0.1, window_size=5, now_s=0.0)
    for second in range(1, 6):
        _ticks(f, 30, second - 1, second)
        s = f.run(float(second))
    assert s.level == OK and s.message == 'Desired frequency met'
    assert float(s.values['Actual frequency (Hz)']) == pytest.approx(30.0)
    assert s.values['Events in window'] == '150' and s.values['Target frequency (Hz)']
    assert float(s.values['Minimum acceptable frequency (Hz)']) == pytest.approx(27.0)
    assert float(s.values['Maximum acceptable frequency (Hz)']) == pytest.approx(33.0)
    # 25 Hz for one second: the 5-s window still averages 29 Hz (within tolerance) ...
    _ticks(f, 25, 5, 6)
    assert f.run(6.0).level == OK
    # ... sustained, it falls below 27 Hz.
    for second in range(7, 10):
        _ticks(f, 25, second - 1, second)
        s = f.run(float(second))
    assert s.level == WARN and s.message == 'Frequency too low.'
    for second in range(10, 16):
        _ticks(f, 40, second - 1, second)
        s = f.run(float(second))
    assert s.level == WARN and s.message == 'Frequency too high.'
    for second in range(16, 21):
        s = f.run(float(second))
    assert s.level == ERROR and s.message == 'No events recorded.'
    assert s.values['Events since startup'] == str(150 + 25 * 4 + 40 * 6)


def test_frequency_status_without_an_upper_bound_reports_no_maximum():
    f = FrequencyStatus(min_hz=10.0, now_s=0.0)
    f.tick(1000)
    s = f.run(1.0)
    assert s.level == OK and 'Maximum acceptable frequency (Hz)' not in s.values


def test_timestamp_status_judges_the_delays_since_the_last_run():
    t = TimeStampStatus(min_acceptable_s=-0.5, max_acceptable_s=0.5)
    s = t.run()
    assert s.level == WARN and s.message == 'No data since last update.'
    t.tick(9.9, 10.0)
    t.tick(9.8, 10.1)
    s = t.run()
    assert s.level == OK and float(s.values['Latest timestamp delay:']) == pytest.approx(0.3)
    assert float(s.values['Earliest timestamp delay:']) == pytest.approx(0.1)
    t.tick(9.0, 10.0)   # 1 s old
    t.tick(11.0, 10.0)  # 1 s in the future
    s = t.run()
    assert s.level == ERROR and 'too far in past' in s.message and 'future' in s.message
    t.tick(0.0, 10.0)
    assert t.run().level == WARN  # as in diagnostic_updater: a zero stamp is no delay
    t.tick(0.0, 10.0)
    t.tick(9.95, 10.0)
    s = t.run()
    assert s.level == ERROR and s.message == 'Zero timestamp seen.'
    assert s.values['Late diagnostic update count:'] == '1'
    assert s.values['Zero seen diagnostic update count:'] == '1'
    t.tick(9.95, 10.0)
    assert t.run().level == OK  # an interval's problem does not outlive it


def test_recent_counts_forget_what_is_older_than_the_window():
    r = RecentCounts(window_s=10.0, now_s=0.0)
    assert r.update(1.0, {'drop/root_missing': 3, 'accepted': 60}) == {
        'drop/root_missing': 3, 'accepted': 60}
    for second in range(2, 11):
        recent = r.update(float(second), {'drop/root_missing': 3, 'accepted': 60 * second})
    assert recent['drop/root_missing'] == 3
    recent = r.update(11.0, {'drop/root_missing': 3, 'accepted': 660})
    assert 'drop/root_missing' not in recent and recent['accepted'] == 600


def _feed(health, body_ids, rate_hz, start_s, end_s, stamp_delay_s=0.05):
    """Input frames and forecasts of every body at rate_hz over [start_s, end_s)."""
    n = int(round((end_s - start_s) * rate_hz))
    for i in range(n):
        now = start_s + i / rate_hz
        health.input_message(now)
        for body_id in body_ids:
            health.frame_accepted(body_id, now)
            health.forecast_published(body_id, now, now - stamp_delay_s, now)


def test_a_transient_drop_warns_for_one_window_then_the_level_is_ok_again():
    health = PredictorHealth(HealthConfig(window_s=3.0, stale_timeout_s=1.0), now_s=0.0)
    counters = {'accepted': 0}
    for second in range(1, 4):
        _feed(health, ['a'], 30, second - 1, second)
        s = health.statuses(float(second), counters)
    assert s['predictor'].level == OK and s['input rate'].level == OK
    counters = {'accepted': 90, 'drop/root_missing': 4}  # an occlusion of the pelvis
    _feed(health, ['a'], 30, 3, 4)
    s = health.statuses(4.0, counters)['predictor']
    assert s.level == WARN and '4 frames dropped in the last 3 s' in s.message
    assert 'root_missing' in s.message and s.values['recent/drop/root_missing'] == '4'
    for second in range(5, 8):
        _feed(health, ['a'], 30, second - 1, second)
        s = health.statuses(float(second), counters)['predictor']
        assert s.level == (WARN if second < 7 else OK), second
    assert s.values['frames_dropped_recent'] == '0'


def test_replaced_or_refused_bodies_warn_for_one_window():
    health = PredictorHealth(HealthConfig(window_s=2.0), now_s=0.0)
    _feed(health, ['a'], 30, 0, 1)
    s = health.statuses(1.0, {'evicted': 3, 'drop/too_many_bodies': 5})['predictor']
    assert s.level == WARN
    assert 'max_bodies reached: 5 new bodies refused, 3 replaced in the last 2 s' in s.message
    _feed(health, ['a'], 30, 1, 4)
    health.statuses(2.0, {'evicted': 3, 'drop/too_many_bodies': 5})
    assert health.statuses(3.0, {'evicted': 3, 'drop/too_many_bodies': 5})[
        'predictor'].level == OK


def test_stale_without_input_and_at_start():
    health = PredictorHealth(HealthConfig(stale_timeout_s=1.0), now_s=0.0)
    s = health.statuses(2.0, {})
    assert s['predictor'].level == STALE and s['predictor'].message == 'no input yet'
    assert s['input rate'].level == STALE
    _feed(health, ['a'], 30, 2.0, 3.0)
    assert health.statuses(3.0, {})['predictor'].level == OK
    s = health.statuses(4.5, {})['predictor']
    assert s.level == STALE and 'no input for 1.5 s' in s.message


def test_an_inactive_node_is_not_stale_and_staleness_counts_from_activation():
    health = PredictorHealth(HealthConfig(stale_timeout_s=1.0), now_s=0.0)
    s = health.statuses(5.0, {}, active=False)
    assert {k: v.level for k, v in s.items()} == dict.fromkeys(s, OK)
    health.activated(5.0)
    assert health.statuses(5.5, {})['predictor'].level == OK
    assert health.statuses(6.5, {})['predictor'].level == STALE


def test_input_and_forecast_rates_are_judged_per_body_by_the_worst():
    health = PredictorHealth(HealthConfig(min_input_hz=25.0, max_input_hz=35.0,
                                          min_forecast_hz=20.0), now_s=0.0)
    for second in range(1, 7):
        _feed(health, ['fast', 'ok'], 30, second - 1, second)
        _feed(health, ['slow'], 12, second - 1, second)
        s = health.statuses(float(second), {})
    rate = s['input rate']
    assert rate.level == WARN and "'slow'" in rate.message and 'too low' in rate.message
    assert rate.values['Bodies measured'] == '3'
    assert float(rate.values['ok (Hz)']) == pytest.approx(30.0, rel=0.05)
    assert s['forecast rate'].level == WARN and "'slow'" in s['forecast rate'].message
    health.forget('slow')
    _feed(health, ['fast', 'ok'], 30, 6, 7)
    s = health.statuses(7.0, {})
    assert s['input rate'].level == OK and 'Desired frequency met' in s['input rate'].message
    assert s['forecast stamps'].level == OK


def test_old_forecast_stamps_are_an_error_for_that_update_only():
    health = PredictorHealth(HealthConfig(max_stamp_delay_s=0.5), now_s=0.0)
    _feed(health, ['a'], 30, 0, 1, stamp_delay_s=0.8)
    assert health.statuses(1.0, {})['forecast stamps'].level == ERROR
    _feed(health, ['a'], 30, 1, 2, stamp_delay_s=0.05)
    assert health.statuses(2.0, {})['forecast stamps'].level == OK


def test_a_foreign_publisher_and_a_tilted_body_are_reported_with_their_fix():
    expected = 'motionte_ros/msg/Skeleton'
    foreign = foreign_publishers(expected, [('tracker', 'visualization_msgs/msg/MarkerArray'),
                                            ('replay', expected)])
    assert foreign == [('tracker', 'visualization_msgs/msg/MarkerArray')]
    health = PredictorHealth(now_s=0.0)
    _feed(health, ['a'], 30, 0, 1)
    s = health.statuses(1.0, {}, foreign=foreign, matching_publishers=1)['predictor']
    assert s.level == WARN and 'tracker (visualization_msgs/msg/MarkerArray)' in s.message
    s = health.statuses(1.0, {}, foreign=foreign, matching_publishers=0)['predictor']
    assert s.level == ERROR and s.values['input_publishers_of_other_types'] == '1'
    # With no input at all, the wrong type is the cause: ERROR rather than STALE.
    s = health.statuses(5.0, {}, foreign=foreign, matching_publishers=0)['predictor']
    assert s.level == ERROR and 'no input for' in s.message
    assert health.statuses(6.0, {})['predictor'].level == STALE
    s = health.statuses(1.0, {}, up_axis={'a': (91.0, 2.5)},
                        fix_hint='set fixed_frame')['predictor']
    assert s.level == WARN and '91 deg from +Z for 2.5 s; set fixed_frame' in s.message


def test_a_body_whose_uncertainty_scale_reached_the_bound_warns():
    health = PredictorHealth(now_s=0.0)
    _feed(health, ['a', 'b'], 30, 0, 1)
    s = health.statuses(1.0, {}, uncertainty_scales={'a': 1.3, 'b': 2.0},
                        max_uncertainty_scale=4.0)['predictor']
    assert s.level == OK and s.values['uncertainty_scale_max'] == '2.00'
    s = health.statuses(1.0, {}, uncertainty_scales={'a': 1.3, 'b': 4.0},
                        max_uncertainty_scale=4.0)['predictor']
    assert s.level == WARN and "body 'b' has its uncertainty scaled by the bound, 4x" in s.message
    assert health.statuses(1.0, {})['predictor'].values['uncertainty_scale_max'] == 'nan'


def test_bad_health_config_is_refused():
    with pytest.raises(ValueError, match='input_rate_min_hz must be >= 0 and <= input_rate_max'):
        HealthConfig(min_input_hz=50.0, max_input_hz=30.0)
    with pytest.raises(ValueError, match='diagnostics_window_s'):
        HealthConfig(window_s=0.0)


def test_a_body_reset_more_than_a_few_times_a_second_warns_by_id():
    rate = ResetRate(max_resets=6, window_s=2.0)
    for i in range(6):  # 3 a second: a jittery tracker, not flagged
        rate.reset('a', 'reset_gap', i / 3)
    assert rate.flagged(2.0) == {}
    for i in range(60):  # a second publisher with another frame_id: 30 a second
        rate.reset('b', 'reset_frame_id', 2.0 + i / 30)
    assert rate.flagged(4.0) == {'b': (7, 'reset_frame_id')}  # at most max_resets + 1 kept
    assert rate.flagged(6.1) == {}  # over once the other publisher stops
    health = PredictorHealth(HealthConfig(window_s=3.0), now_s=0.0)
    for i in range(20):
        health.body_reset('real', 'reset_backwards', 1.0 + i / 20)
    _feed(health, ['real'], 30, 0, 2)
    s = health.statuses(2.0, {'accepted': 60, 'reset_backwards': 20})['predictor']
    assert s.level == WARN and "body 'real' 7 times in 2 s (last: reset_backwards)" in s.message
    assert s.values['bodies_reset_too_often'] == '1'
    health.forget('real')
    assert health.statuses(2.5, {'accepted': 60})['predictor'].values[
        'bodies_reset_too_often'] == '0'


def test_simulated_time_without_a_clock_is_an_error_and_a_stopped_clock_warns():
    assert sim_clock_check(10.0, None, 1.0).level == ERROR
    assert 'no /clock received' in sim_clock_check(10.0, None, 1.0).message
    assert '3 /clock messages refused' in sim_clock_check(10.0, None, 1.0, refused=3).message
    assert sim_clock_check(10.0, 9.5, 1.0) is None
    stopped = sim_clock_check(10.0, 7.0, 1.0)
    assert stopped.level == WARN and 'no /clock for 3.0 s' in stopped.message
    health = PredictorHealth(HealthConfig(window_s=3.0), now_s=0.0)
    _feed(health, ['a'], 30, 0, 1)
    s = health.statuses(1.0, {'accepted': 30}, clock=sim_clock_check(1.0, None, 1.0))
    assert s['predictor'].level == ERROR and 'use_sim_time' in s['predictor'].message


def test_a_forecast_that_was_not_finite_is_an_error_for_one_window():
    health = PredictorHealth(HealthConfig(window_s=3.0), now_s=0.0)
    _feed(health, ['a'], 30, 0, 1)
    s = health.statuses(1.0, {'accepted': 30, 'drop/non_finite_forecast': 30})['predictor']
    assert s.level == ERROR and '30 forecasts not finite (dropped)' in s.message
    for second in range(2, 6):
        _feed(health, ['a'], 30, second - 1, second)
        s = health.statuses(float(second), {'accepted': 30 * second,
                                            'drop/non_finite_forecast': 30})['predictor']
    assert s.level == OK, s.message
