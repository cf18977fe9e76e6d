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

"""Rigid transforms, the static transform source and the up-axis check (no ROS graph)."""

from pathlib import Path

from motionte_ros.body import skeleton
from motionte_ros.data.readers import read_recording
from motionte_ros.online.frames import (angle_from_z_deg, RigidTransform, StaticTransform,
                                        up_direction, UpAxisConfig, UpAxisMonitor)
import numpy as np
import pytest

FIXTURES = Path(__file__).parent / 'fixtures' / 'cmu'
# An optical camera frame (x right, y down, z forward) looking along +X of a Z-up
# world from 1.2 m up: the columns are the camera axes in world coordinates.
OPTICAL_IN_WORLD = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
OPTICAL_XYZW = (-0.5, 0.5, -0.5, 0.5)  # REP 103: rpy (-pi/2, 0, -pi/2)


def test_quaternion_and_translation_map_points_as_computed_by_hand():
    s = np.sqrt(0.5)
    yaw90 = RigidTransform.from_xyzw('world', 'cam', (1.0, 2.0, 3.0), (0.0, 0.0, s, s))
    np.testing.assert_allclose(yaw90.apply(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.5]])),
                               [[1.0, 3.0, 3.0], [0.0, 2.0, 3.5]], atol=1e-12)
    optical = RigidTransform.from_xyzw('world', 'cam', (0.0, 0.0, 1.2), OPTICAL_XYZW)
    np.testing.assert_allclose(optical.rotation, OPTICAL_IN_WORLD, atol=1e-12)
    # A point 2 m in front of the camera, 0.5 m below its centre.
    np.testing.assert_allclose(optical.apply(np.array([0.0, 0.5, 2.0])), [2.0, 0.0, 0.7],
                               atol=1e-12)


def test_inverse_undoes_the_transform_and_nan_stays_nan():
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    t = RigidTransform.from_xyzw('a', 'b', rng.normal(size=3), q / np.linalg.norm(q))
    points = rng.normal(size=(24, 3))
    np.testing.assert_allclose(t.inverse().apply(t.apply(points)), points, atol=1e-12)
    assert (t.inverse().parent, t.inverse().child) == ('b', 'a')
    points[3] = np.nan
    assert np.isnan(t.apply(points)[3]).all() and np.isfinite(t.apply(points)[4]).all()


@pytest.mark.parametrize('translation, rotation, match', [
    ((0.0, 0.0), (0, 0, 0, 1), 'translation must be 3'),
    ((0.0, 0.0, np.nan), (0, 0, 0, 1), 'translation must be 3 finite'),
    ((0.0, 0.0, 0.0), (0, 0, 1), 'rotation must be 4'),
    ((0.0, 0.0, 0.0), (0, 0, 0, 0), 'unit norm'),
    ((0.0, 0.0, 0.0), (0, 0, 0, 2), 'unit norm'),
])
def test_bad_static_transform_values_are_refused(translation, rotation, match):
    with pytest.raises(ValueError, match=match):
        RigidTransform.from_xyzw('world', 'cam', translation, rotation)


def test_static_source_serves_its_pair_both_ways_and_nothing_else():
    t = RigidTransform.from_xyzw('world', 'cam', (0.0, 0.0, 1.2), OPTICAL_XYZW)
    source = StaticTransform(t)
    assert source.lookup('world', 'cam', 5) is t
    back = source.lookup('cam', 'world', 5)
    np.testing.assert_allclose(back.apply(t.apply(np.ones(3))), np.ones(3), atol=1e-12)
    np.testing.assert_array_equal(source.lookup('world', 'world', 0).apply(np.ones(3)),
                                  np.ones(3))
    assert source.lookup('world', 'other_cam', 5) is None
    assert source.lookup('map', 'cam', 5) is None


def _upright(num=1):
    return np.repeat(skeleton.rest_pose_m()[None], num, axis=0)


def test_up_direction_of_the_rest_pose_is_z_and_a_camera_frame_is_90_degrees_off():
    up = up_direction(skeleton.rest_pose_m())
    assert angle_from_z_deg(up[None]) < 2.0
    in_camera = RigidTransform.from_xyzw('world', 'cam', (0, 0, 1.2),
                                         OPTICAL_XYZW).inverse().apply(skeleton.rest_pose_m())
    assert abs(angle_from_z_deg(up_direction(in_camera)[None]) - 90.0) < 2.0
    missing = skeleton.rest_pose_m()
    missing[skeleton.JOINT_INDEX['neck']] = np.nan
    assert up_direction(missing) is None


def test_up_axis_is_flagged_after_two_seconds_off_and_cleared_when_upright():
    monitor = UpAxisMonitor(UpAxisConfig(max_angle_deg=60.0, min_duration_s=2.0))
    lying = skeleton.rest_pose_m() @ RigidTransform.from_xyzw(
        'a', 'b', (0, 0, 0), (np.sin(np.pi / 4), 0, 0, np.cos(np.pi / 4))).rotation.T
    period_ns = 10 ** 9 // 30
    for i in range(60):  # 1.97 s off
        monitor.update('p', 10 ** 9 + i * period_ns, lying)
        monitor.update('q', 10 ** 9 + i * period_ns, skeleton.rest_pose_m())
    assert monitor.flagged() == {}
    for i in range(60, 62):
        monitor.update('p', 10 ** 9 + i * period_ns, lying)
    (angle, off_s), = monitor.flagged().values()
    assert list(monitor.flagged()) == ['p'] and abs(angle - 90) < 2 and off_s >= 2.0
    assert monitor.angles_deg()['q'] < 2.0
    for i in range(62, 80):  # upright again: the mean over 0.5 s swings back
        monitor.update('p', 10 ** 9 + i * period_ns, skeleton.rest_pose_m())
    assert monitor.flagged() == {}
    monitor.forget('p')
    assert 'p' not in monitor.angles_deg()


@pytest.mark.parametrize('path', ['asfamc/07/07_03.amc', 'bvh/35/35_17.bvh'])
def test_real_walking_and_running_stay_far_inside_the_threshold(path):
    """CMU walk (07_03) and jog (35_17): the torso stays within 30 deg of vertical."""
    positions = read_recording(FIXTURES / path).positions_m
    ups = np.array([up_direction(p) for p in positions])
    angles = [angle_from_z_deg(u[None]) for u in ups]
    assert max(angles) < 30.0 < UpAxisConfig().max_angle_deg


def test_the_up_axis_bench_runs_on_the_fixture_and_writes_json(tmp_path):
    """bench/up_axis_angles.py, as docs/studies/up_axis.md runs it, on the fixture walk."""
    import json
    import subprocess
    import sys
    bench = Path(__file__).resolve().parents[1] / 'bench' / 'up_axis_angles.py'
    out = tmp_path / 'up.json'
    done = subprocess.run([sys.executable, str(bench), '--data', str(FIXTURES.parent),
                           '--json', str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert '| 07_03.amc | walk |' in done.stdout
    (row,) = json.loads(out.read_text())['rows']
    assert row['max_angle_deg'] < 10.0 and not row['fired']
    missing = subprocess.run([sys.executable, str(bench), '--data', str(tmp_path)],
                             capture_output=True, text=True, timeout=120)
    assert missing.returncode == 1 and 'set --data' in missing.stderr
