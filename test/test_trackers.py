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

"""Tracker joint-name mappings onto the standard body."""

from motionte_ros.body import skeleton
from motionte_ros.online import trackers
import numpy as np
import pytest

# Standard joints each tracker lacks (treated as missing).
LACKING = {
    'standard': set(), 'azure_kinect': set(), 'kinect_v2': set(), 'zed_body_34': set(),
    'zed_body_38': set(),
    'mediapipe_33': {'spine1', 'spine2', 'spine3', 'left_collar', 'right_collar'},
}
SIZES = {'standard': 24, 'azure_kinect': 32, 'kinect_v2': 25, 'zed_body_34': 34,
         'zed_body_38': 38, 'mediapipe_33': 33}


@pytest.mark.parametrize('preset', trackers.PRESETS)
def test_each_preset_maps_its_own_joints(preset):
    names = trackers.TRACKER_JOINT_NAMES[preset]
    assert len(names) == SIZES[preset] == len(set(names))
    compiled = trackers.compile_mapping(trackers.mapping_for(preset), names)
    lacking = {skeleton.JOINT_NAMES[j] for j in np.flatnonzero(~compiled.available)}
    assert lacking == LACKING[preset]
    np.testing.assert_allclose(compiled.weights.sum(axis=1), compiled.available.astype(float))


def test_the_standard_preset_is_the_identity():
    compiled = trackers.compile_mapping(trackers.mapping_for('standard'),
                                        skeleton.JOINT_NAMES)
    positions = np.random.default_rng(0).normal(size=(24, 3))
    mapped, valid = compiled.apply(positions, np.ones(24, dtype=bool))
    np.testing.assert_array_equal(mapped, positions)
    assert valid.all()


def test_averaged_joints_and_their_validity():
    names = trackers.TRACKER_JOINT_NAMES['mediapipe_33']
    compiled = trackers.compile_mapping(trackers.mapping_for('mediapipe_33'), names)
    positions = np.zeros((33, 3))
    positions[names.index('LEFT_HIP')] = (0.0, 0.1, 1.0)
    positions[names.index('RIGHT_HIP')] = (0.2, -0.1, 0.9)
    valid = np.ones(33, dtype=bool)
    mapped, mapped_valid = compiled.apply(positions, valid)
    np.testing.assert_allclose(mapped[0], (0.1, 0.0, 0.95))  # pelvis: mid-hip
    assert mapped_valid[0] and not mapped_valid[skeleton.JOINT_INDEX['spine1']]
    valid[names.index('RIGHT_HIP')] = False
    positions[names.index('RIGHT_HIP')] = np.nan  # an invalid source never leaks NaN
    mapped, mapped_valid = compiled.apply(positions, valid)
    assert not mapped_valid[0] and not mapped_valid[skeleton.JOINT_INDEX['right_hip']]
    assert mapped_valid[skeleton.JOINT_INDEX['left_hip']] and np.isfinite(mapped).all()


def test_names_match_case_insensitively_and_extra_names_are_ignored():
    names = [n.lower() for n in trackers.TRACKER_JOINT_NAMES['azure_kinect']] + ['wing']
    compiled = trackers.compile_mapping(trackers.mapping_for('azure_kinect'), names)
    assert compiled.available.all() and compiled.weights.shape == (24, 33)


def test_unusable_name_tuples_raise_with_a_reason():
    mapping = trackers.mapping_for('standard')
    with pytest.raises(trackers.MappingError) as e:
        trackers.compile_mapping(mapping, ['pelvis', 'left_hip', 'PELVIS'])
    assert e.value.reason == 'duplicate_joint_names'
    with pytest.raises(trackers.MappingError) as e:
        trackers.compile_mapping(mapping, ['wing', 'tail'])
    assert e.value.reason == 'unknown_joint_names'


def test_explicit_mappings():
    entries = ['hips'] + [''] * 23
    entries[skeleton.JOINT_INDEX['head']] = 'ear_l + ear_r'
    mapping = trackers.mapping_for(entries)
    assert mapping.sources[0] == ('hips',)
    assert mapping.sources[skeleton.JOINT_INDEX['head']] == ('ear_l', 'ear_r')
    with pytest.raises(ValueError, match='needs 24 entries'):
        trackers.mapping_for(['hips'])
    with pytest.raises(ValueError, match='pelvis'):
        trackers.mapping_for([''] * 24)
    with pytest.raises(ValueError, match='unknown tracker preset'):
        trackers.mapping_for('kinect_v1')


def test_kinect_v2_mapping_places_the_spine_and_collars_between_kinect_joints():
    names = trackers.TRACKER_JOINT_NAMES['kinect_v2']
    assert names[0] == 'SpineBase' and names[20] == 'SpineShoulder' and names[24] == 'ThumbRight'
    compiled = trackers.compile_mapping(trackers.mapping_for('kinect_v2'), names)
    positions = np.random.default_rng(1).normal(size=(25, 3))
    mapped, valid = compiled.apply(positions, np.ones(25, dtype=bool))
    k = {n: positions[i] for i, n in enumerate(names)}
    s = skeleton.JOINT_INDEX
    np.testing.assert_allclose(mapped[s['pelvis']], k['SpineBase'])
    np.testing.assert_allclose(mapped[s['spine1']], (k['SpineBase'] + k['SpineMid']) / 2)
    np.testing.assert_allclose(mapped[s['spine2']], k['SpineMid'])
    np.testing.assert_allclose(mapped[s['spine3']], (k['SpineMid'] + k['SpineShoulder']) / 2)
    np.testing.assert_allclose(mapped[s['neck']], k['SpineShoulder'])
    np.testing.assert_allclose(mapped[s['head']], k['Head'])
    np.testing.assert_allclose(mapped[s['left_collar']],
                               (k['SpineShoulder'] + k['ShoulderLeft']) / 2)
    np.testing.assert_allclose(mapped[s['right_hand']], k['HandRight'])
    np.testing.assert_allclose(mapped[s['left_foot']], k['FootLeft'])
    assert valid.all()
    # Hand tips and thumbs feed nothing; an untracked ShoulderLeft takes the collar too.
    unused = [names.index(n) for n in ('HandTipLeft', 'ThumbLeft', 'HandTipRight',
                                       'ThumbRight', 'Neck')]
    assert not compiled.uses[:, unused].any()
    tracked = np.ones(25, dtype=bool)
    tracked[names.index('ShoulderLeft')] = False
    _, valid = compiled.apply(positions, tracked)
    assert set(np.flatnonzero(~valid)) == {s['left_collar'], s['left_shoulder']}
