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

"""The pure replay schedule: which frame is due when, with which stamp."""

from motionte_ros.body import skeleton
from motionte_ros.data.recording import Recording
from motionte_ros.tools.replay import ReplaySchedule, ReplaySettings, ReplaySource, SkeletonSample
from motionte_ros.tools.replay import source_from_recording, sources_from_samples
import numpy as np
import pytest

MS = 1_000_000
START = 1_000 * 1_000 * MS   # 1000 s


def _source(body_id='a', frames=4, step_ms=100, joints=('p', 'q')):
    positions = np.arange(frames * len(joints) * 3, dtype=np.float64).reshape(
        frames, len(joints), 3)
    return ReplaySource(body_id=body_id, frame_id='world', joint_names=joints,
                        times_ns=np.arange(frames, dtype=np.int64) * step_ms * MS,
                        positions_m=positions, period_ns=frames * step_ms * MS)


def _indices(samples, source):
    return [int(s.positions_m[0, 0] // (len(source.joint_names) * 3)) for s in samples]


def test_frames_are_due_at_their_recording_time_and_stamped_from_the_start():
    source = _source()
    schedule = ReplaySchedule([source], ReplaySettings(loop=False), start_stamp_ns=START)
    first = schedule.due(0)
    assert _indices(first, source) == [0] and first[0].stamp_ns == START
    assert schedule.due(99 * MS) == []
    second = schedule.due(150 * MS)
    assert _indices(second, source) == [1] and second[0].stamp_ns == START + 100 * MS
    assert schedule.next_due_ns() == 200 * MS
    rest = schedule.due(10_000 * MS)
    assert _indices(rest, source) == [2, 3] and schedule.finished
    assert schedule.next_due_ns() is None and schedule.due(20_000 * MS) == []


def test_rate_scale_plays_faster_but_stamps_keep_the_recording_times():
    source = _source()
    schedule = ReplaySchedule([source], ReplaySettings(rate_scale=2.0), START)
    samples = schedule.due(100 * MS)   # 200 ms of recording
    assert _indices(samples, source) == [0, 1, 2]
    assert [s.stamp_ns - START for s in samples] == [0, 100 * MS, 200 * MS]


def test_a_loop_wrap_is_a_gap_in_time_and_starts_again_at_frame_zero():
    source = _source()
    schedule = ReplaySchedule([source], ReplaySettings(loop=True, loop_gap_s=0.5), START)
    assert _indices(schedule.due(300 * MS), source) == [0, 1, 2, 3]
    assert schedule.loops(0) == 1 and not schedule.finished
    assert schedule.due(899 * MS) == []        # the gap: 400 ms period + 500 ms silence
    wrapped = schedule.due(900 * MS)
    assert _indices(wrapped, source) == [0] and wrapped[0].stamp_ns == START + 900 * MS
    np.testing.assert_array_equal(wrapped[0].positions_m, source.positions_m[0])


def test_a_seamless_loop_without_gap_keeps_one_frame_period():
    source = _source()
    schedule = ReplaySchedule([source], ReplaySettings(loop=True, loop_gap_s=0.0), START)
    stamps = [s.stamp_ns for s in schedule.due(1_000 * MS)]
    assert np.all(np.diff(stamps) == 100 * MS) and len(stamps) == 11


def test_start_offset_skips_the_beginning_and_stamps_from_the_first_played_frame():
    source = _source()
    schedule = ReplaySchedule([source], ReplaySettings(start_offset_s=0.2), START)
    samples = schedule.due(100 * MS)
    assert _indices(samples, source) == [2, 3]
    assert [s.stamp_ns for s in samples] == [START, START + 100 * MS]
    with pytest.raises(ValueError, match='past the end'):
        ReplaySchedule([source], ReplaySettings(start_offset_s=0.5), START)


def test_several_bodies_are_merged_in_time_order_with_their_own_rates():
    slow, fast = _source('slow', frames=2, step_ms=100), _source('fast', frames=4, step_ms=50)
    schedule = ReplaySchedule([slow, fast], ReplaySettings(), START)
    samples = schedule.due(150 * MS)
    assert [(s.body_id, s.stamp_ns - START) for s in samples] == [
        ('slow', 0), ('fast', 0), ('fast', 50 * MS), ('slow', 100 * MS), ('fast', 100 * MS),
        ('fast', 150 * MS)]


def test_recorded_stamps_and_bag_samples_become_one_source_per_body():
    joints = ('p',)
    samples = [SkeletonSample(stamp_ns=5_000 * MS + k * 20 * MS, frame_id='map', body_id=b,
                              joint_names=joints, positions_m=np.full((1, 3), float(k)),
                              confidence=None)
               for k in range(3) for b in ('x', 'y')]
    sources = sources_from_samples(samples, offset_m=(1.0, 0.0, 0.0))
    assert [s.body_id for s in sources] == ['x', 'y']
    assert sources[0].period_ns == 60 * MS and sources[0].origin_ns == 5_000 * MS
    np.testing.assert_array_equal(sources[0].positions_m[:, 0, 0], [1.0, 2.0, 3.0])
    schedule = ReplaySchedule(sources, ReplaySettings(keep_recorded_stamps=True), START)
    replayed = schedule.due(40 * MS)
    assert sorted(s.stamp_ns for s in replayed) == sorted(s.stamp_ns for s in samples)
    assert all(s.frame_id == 'map' for s in replayed)


def test_a_recording_becomes_a_placed_source_optionally_resampled():
    rng = np.random.default_rng(0)
    positions = rng.normal(size=(12, skeleton.NUM_JOINTS, 3))
    recording = Recording(name='t', positions_m=positions, fps=120.0, subject='s', action='',
                          source='t')
    source = source_from_recording(recording, 'b', 'world', offset_m=(0.0, 2.0, 0.0))
    assert source.period_ns == 100 * MS and source.times_ns[1] == 8_333_333
    np.testing.assert_allclose(source.positions_m - positions, np.broadcast_to(
        [0.0, 2.0, 0.0], positions.shape))
    half = source_from_recording(recording, 'b', 'world', publish_fps=60.0)
    assert half.positions_m.shape[0] == 6 and half.times_ns[1] == 16_666_667


def test_bad_settings_and_inconsistent_sources_raise():
    with pytest.raises(ValueError, match='rate_scale'):
        ReplaySettings(rate_scale=0.0)
    with pytest.raises(ValueError, match='loop_gap_s'):
        ReplaySettings(loop_gap_s=-1.0)
    with pytest.raises(ValueError, match='period'):
        ReplaySource(body_id='a', frame_id='w', joint_names=('p',),
                     times_ns=np.array([0, 10]), positions_m=np.zeros((2, 1, 3)), period_ns=10)
    with pytest.raises(ValueError, match='share a stamp'):
        sources_from_samples([SkeletonSample(1, 'w', 'a', ('p',), np.zeros((1, 3)), None)] * 2)
