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

"""
Joint-name mappings from common body trackers onto the standard 24-joint body.

A mapping gives, for each standard joint (skeleton.JOINT_NAMES order), the
tracker joints it is read from: one name, several names whose positions are
averaged (e.g. MediaPipe has no pelvis: the mean of its two hips), or none
when the tracker lacks that joint, which is then treated as missing (zero in
the normalised input, as in the paper's missing-limb experiment).  Names are
matched case-insensitively.

The trackers' joints are anatomically close to, but not the same points as,
the CMU-derived standard joints (a Kinect hip is not a CMU hip): a model
trained on CMU sees a slightly different body, which costs accuracy.
"""

from dataclasses import dataclass
from typing import Dict, Sequence, Tuple, Union

from motionte_ros.body import skeleton
import numpy as np

# Joint order of each tracker, as its SDK enumerates them.
TRACKER_JOINT_NAMES: Dict[str, Tuple[str, ...]] = {
    # Azure Kinect Body Tracking SDK, k4abt_joint_id_t (32 joints).
    'azure_kinect': (
        'PELVIS', 'SPINE_NAVEL', 'SPINE_CHEST', 'NECK', 'CLAVICLE_LEFT', 'SHOULDER_LEFT',
        'ELBOW_LEFT', 'WRIST_LEFT', 'HAND_LEFT', 'HANDTIP_LEFT', 'THUMB_LEFT',
        'CLAVICLE_RIGHT', 'SHOULDER_RIGHT', 'ELBOW_RIGHT', 'WRIST_RIGHT', 'HAND_RIGHT',
        'HANDTIP_RIGHT', 'THUMB_RIGHT', 'HIP_LEFT', 'KNEE_LEFT', 'ANKLE_LEFT', 'FOOT_LEFT',
        'HIP_RIGHT', 'KNEE_RIGHT', 'ANKLE_RIGHT', 'FOOT_RIGHT', 'HEAD', 'NOSE', 'EYE_LEFT',
        'EAR_LEFT', 'EYE_RIGHT', 'EAR_RIGHT'),
    # Kinect for Windows SDK 2.0, JointType (25 joints).
    'kinect_v2': (
        'SpineBase', 'SpineMid', 'Neck', 'Head', 'ShoulderLeft', 'ElbowLeft', 'WristLeft',
        'HandLeft', 'ShoulderRight', 'ElbowRight', 'WristRight', 'HandRight', 'HipLeft',
        'KneeLeft', 'AnkleLeft', 'FootLeft', 'HipRight', 'KneeRight', 'AnkleRight',
        'FootRight', 'SpineShoulder', 'HandTipLeft', 'ThumbLeft', 'HandTipRight',
        'ThumbRight'),
    # Stereolabs ZED SDK, BODY_34_PARTS.
    'zed_body_34': (
        'PELVIS', 'NAVAL_SPINE', 'CHEST_SPINE', 'NECK', 'LEFT_CLAVICLE', 'LEFT_SHOULDER',
        'LEFT_ELBOW', 'LEFT_WRIST', 'LEFT_HAND', 'LEFT_HANDTIP', 'LEFT_THUMB',
        'RIGHT_CLAVICLE', 'RIGHT_SHOULDER', 'RIGHT_ELBOW', 'RIGHT_WRIST', 'RIGHT_HAND',
        'RIGHT_HANDTIP', 'RIGHT_THUMB', 'LEFT_HIP', 'LEFT_KNEE', 'LEFT_ANKLE', 'LEFT_FOOT',
        'RIGHT_HIP', 'RIGHT_KNEE', 'RIGHT_ANKLE', 'RIGHT_FOOT', 'HEAD', 'NOSE', 'LEFT_EYE',
        'LEFT_EAR', 'RIGHT_EYE', 'RIGHT_EAR', 'LEFT_HEEL', 'RIGHT_HEEL'),
    # Stereolabs ZED SDK 4, BODY_38_PARTS.
    'zed_body_38': (
        'PELVIS', 'SPINE_1', 'SPINE_2', 'SPINE_3', 'NECK', 'NOSE', 'LEFT_EYE', 'RIGHT_EYE',
        'LEFT_EAR', 'RIGHT_EAR', 'LEFT_CLAVICLE', 'RIGHT_CLAVICLE', 'LEFT_SHOULDER',
        'RIGHT_SHOULDER', 'LEFT_ELBOW', 'RIGHT_ELBOW', 'LEFT_WRIST', 'RIGHT_WRIST',
        'LEFT_HIP', 'RIGHT_HIP', 'LEFT_KNEE', 'RIGHT_KNEE', 'LEFT_ANKLE', 'RIGHT_ANKLE',
        'LEFT_BIG_TOE', 'RIGHT_BIG_TOE', 'LEFT_SMALL_TOE', 'RIGHT_SMALL_TOE', 'LEFT_HEEL',
        'RIGHT_HEEL', 'LEFT_HAND_THUMB_4', 'RIGHT_HAND_THUMB_4', 'LEFT_HAND_INDEX_1',
        'RIGHT_HAND_INDEX_1', 'LEFT_HAND_MIDDLE_4', 'RIGHT_HAND_MIDDLE_4',
        'LEFT_HAND_PINKY_1', 'RIGHT_HAND_PINKY_1'),
    # MediaPipe Pose, PoseLandmark (33 landmarks).
    'mediapipe_33': (
        'NOSE', 'LEFT_EYE_INNER', 'LEFT_EYE', 'LEFT_EYE_OUTER', 'RIGHT_EYE_INNER',
        'RIGHT_EYE', 'RIGHT_EYE_OUTER', 'LEFT_EAR', 'RIGHT_EAR', 'MOUTH_LEFT', 'MOUTH_RIGHT',
        'LEFT_SHOULDER', 'RIGHT_SHOULDER', 'LEFT_ELBOW', 'RIGHT_ELBOW', 'LEFT_WRIST',
        'RIGHT_WRIST', 'LEFT_PINKY', 'RIGHT_PINKY', 'LEFT_INDEX', 'RIGHT_INDEX',
        'LEFT_THUMB', 'RIGHT_THUMB', 'LEFT_HIP', 'RIGHT_HIP', 'LEFT_KNEE', 'RIGHT_KNEE',
        'LEFT_ANKLE', 'RIGHT_ANKLE', 'LEFT_HEEL', 'RIGHT_HEEL', 'LEFT_FOOT_INDEX',
        'RIGHT_FOOT_INDEX'),
}
TRACKER_JOINT_NAMES['standard'] = skeleton.JOINT_NAMES

# standard joint -> tracker joints averaged into it ('a+b'); '' = the tracker lacks it.
_SOURCES: Dict[str, Dict[str, str]] = {
    'azure_kinect': {
        'pelvis': 'PELVIS', 'left_hip': 'HIP_LEFT', 'right_hip': 'HIP_RIGHT',
        'spine1': 'SPINE_NAVEL', 'left_knee': 'KNEE_LEFT', 'right_knee': 'KNEE_RIGHT',
        'spine2': 'SPINE_NAVEL+SPINE_CHEST', 'left_ankle': 'ANKLE_LEFT',
        'right_ankle': 'ANKLE_RIGHT', 'spine3': 'SPINE_CHEST', 'left_foot': 'FOOT_LEFT',
        'right_foot': 'FOOT_RIGHT', 'neck': 'NECK', 'left_collar': 'CLAVICLE_LEFT',
        'right_collar': 'CLAVICLE_RIGHT', 'head': 'HEAD', 'left_shoulder': 'SHOULDER_LEFT',
        'right_shoulder': 'SHOULDER_RIGHT', 'left_elbow': 'ELBOW_LEFT',
        'right_elbow': 'ELBOW_RIGHT', 'left_wrist': 'WRIST_LEFT', 'right_wrist': 'WRIST_RIGHT',
        'left_hand': 'HAND_LEFT', 'right_hand': 'HAND_RIGHT',
    },
    # Kinect v2 has three spine points and no clavicles.  SpineBase (between the
    # hips) is the pelvis; the standard spine's three joints sit at about 1/4,
    # 1/2 and 3/4 of pelvis-to-neck, so they are SpineBase+SpineMid, SpineMid and
    # SpineMid+SpineShoulder; SpineShoulder (the base of the neck, between the
    # shoulders, like the Azure NECK) is the neck; a collar is the midpoint of
    # SpineShoulder and its shoulder (the standard collar is mid-clavicle).
    # Hand tips and thumbs are not used.
    'kinect_v2': {
        'pelvis': 'SpineBase', 'left_hip': 'HipLeft', 'right_hip': 'HipRight',
        'spine1': 'SpineBase+SpineMid', 'left_knee': 'KneeLeft', 'right_knee': 'KneeRight',
        'spine2': 'SpineMid', 'left_ankle': 'AnkleLeft', 'right_ankle': 'AnkleRight',
        'spine3': 'SpineMid+SpineShoulder', 'left_foot': 'FootLeft',
        'right_foot': 'FootRight', 'neck': 'SpineShoulder',
        'left_collar': 'SpineShoulder+ShoulderLeft',
        'right_collar': 'SpineShoulder+ShoulderRight', 'head': 'Head',
        'left_shoulder': 'ShoulderLeft', 'right_shoulder': 'ShoulderRight',
        'left_elbow': 'ElbowLeft', 'right_elbow': 'ElbowRight', 'left_wrist': 'WristLeft',
        'right_wrist': 'WristRight', 'left_hand': 'HandLeft', 'right_hand': 'HandRight',
    },
    'zed_body_34': {
        'pelvis': 'PELVIS', 'left_hip': 'LEFT_HIP', 'right_hip': 'RIGHT_HIP',
        'spine1': 'NAVAL_SPINE', 'left_knee': 'LEFT_KNEE', 'right_knee': 'RIGHT_KNEE',
        'spine2': 'NAVAL_SPINE+CHEST_SPINE', 'left_ankle': 'LEFT_ANKLE',
        'right_ankle': 'RIGHT_ANKLE', 'spine3': 'CHEST_SPINE', 'left_foot': 'LEFT_FOOT',
        'right_foot': 'RIGHT_FOOT', 'neck': 'NECK', 'left_collar': 'LEFT_CLAVICLE',
        'right_collar': 'RIGHT_CLAVICLE', 'head': 'HEAD', 'left_shoulder': 'LEFT_SHOULDER',
        'right_shoulder': 'RIGHT_SHOULDER', 'left_elbow': 'LEFT_ELBOW',
        'right_elbow': 'RIGHT_ELBOW', 'left_wrist': 'LEFT_WRIST', 'right_wrist': 'RIGHT_WRIST',
        'left_hand': 'LEFT_HAND', 'right_hand': 'RIGHT_HAND',
    },
    'zed_body_38': {
        'pelvis': 'PELVIS', 'left_hip': 'LEFT_HIP', 'right_hip': 'RIGHT_HIP',
        'spine1': 'SPINE_1', 'left_knee': 'LEFT_KNEE', 'right_knee': 'RIGHT_KNEE',
        'spine2': 'SPINE_2', 'left_ankle': 'LEFT_ANKLE', 'right_ankle': 'RIGHT_ANKLE',
        'spine3': 'SPINE_3', 'left_foot': 'LEFT_BIG_TOE+LEFT_SMALL_TOE',
        'right_foot': 'RIGHT_BIG_TOE+RIGHT_SMALL_TOE', 'neck': 'NECK',
        'left_collar': 'LEFT_CLAVICLE', 'right_collar': 'RIGHT_CLAVICLE',
        'head': 'LEFT_EAR+RIGHT_EAR', 'left_shoulder': 'LEFT_SHOULDER',
        'right_shoulder': 'RIGHT_SHOULDER', 'left_elbow': 'LEFT_ELBOW',
        'right_elbow': 'RIGHT_ELBOW', 'left_wrist': 'LEFT_WRIST', 'right_wrist': 'RIGHT_WRIST',
        'left_hand': 'LEFT_HAND_INDEX_1+LEFT_HAND_PINKY_1',
        'right_hand': 'RIGHT_HAND_INDEX_1+RIGHT_HAND_PINKY_1',
    },
    # MediaPipe has no spine, collar or pelvis landmarks: the pelvis is the
    # mid-hip point, the neck the mid-shoulder point, the spine is missing.
    'mediapipe_33': {
        'pelvis': 'LEFT_HIP+RIGHT_HIP', 'left_hip': 'LEFT_HIP', 'right_hip': 'RIGHT_HIP',
        'spine1': '', 'left_knee': 'LEFT_KNEE', 'right_knee': 'RIGHT_KNEE', 'spine2': '',
        'left_ankle': 'LEFT_ANKLE', 'right_ankle': 'RIGHT_ANKLE', 'spine3': '',
        'left_foot': 'LEFT_FOOT_INDEX', 'right_foot': 'RIGHT_FOOT_INDEX',
        'neck': 'LEFT_SHOULDER+RIGHT_SHOULDER', 'left_collar': '', 'right_collar': '',
        'head': 'LEFT_EAR+RIGHT_EAR', 'left_shoulder': 'LEFT_SHOULDER',
        'right_shoulder': 'RIGHT_SHOULDER', 'left_elbow': 'LEFT_ELBOW',
        'right_elbow': 'RIGHT_ELBOW', 'left_wrist': 'LEFT_WRIST', 'right_wrist': 'RIGHT_WRIST',
        'left_hand': 'LEFT_INDEX+LEFT_PINKY', 'right_hand': 'RIGHT_INDEX+RIGHT_PINKY',
    },
    'standard': {name: name for name in skeleton.JOINT_NAMES},
}
PRESETS: Tuple[str, ...] = ('standard', 'azure_kinect', 'kinect_v2', 'zed_body_34',
                            'zed_body_38', 'mediapipe_33')


class MappingError(ValueError):
    """A joint-name tuple that cannot be mapped; `reason` is a short drop-counter key."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


@dataclass(frozen=True)
class JointMapping:
    """For each standard joint, the tracker joint names averaged into it (empty: lacking)."""

    name: str
    sources: Tuple[Tuple[str, ...], ...]  # 24 entries, lower-case names

    def __post_init__(self):
        """Check there is one entry per standard joint."""
        assert len(self.sources) == skeleton.NUM_JOINTS, \
            f'mapping {self.name!r} has {len(self.sources)} entries, ' \
            f'expected {skeleton.NUM_JOINTS}'


def _parse_entry(entry: str) -> Tuple[str, ...]:
    names = tuple(n.strip().lower() for n in str(entry).split('+') if n.strip())
    if len(set(names)) != len(names):
        raise ValueError(f'joint mapping entry {entry!r} repeats a name')
    return names


def mapping_from_entries(entries: Sequence[str], name: str = 'explicit') -> JointMapping:
    """
    Build a mapping from 24 entries in standard-joint order.

    Each entry is the tracker's joint name for that standard joint, 'a+b' for
    the mean of several, or '' when the tracker lacks it.
    """
    entries = list(entries)
    if len(entries) != skeleton.NUM_JOINTS:
        raise ValueError(f'an explicit joint mapping needs {skeleton.NUM_JOINTS} entries '
                         f'(one per standard joint: {", ".join(skeleton.JOINT_NAMES)}), '
                         f'got {len(entries)}')
    sources = tuple(_parse_entry(e) for e in entries)
    if not sources[0]:
        raise ValueError('the joint mapping must give a source for the pelvis (the root)')
    return JointMapping(name=name, sources=sources)


def mapping_for(preset_or_entries: Union[str, Sequence[str]]) -> JointMapping:
    """Return the mapping of a tracker preset name, or of 24 explicit entries."""
    if isinstance(preset_or_entries, str):
        if preset_or_entries not in _SOURCES:
            raise ValueError(f'unknown tracker preset {preset_or_entries!r}; expected one of '
                             f'{list(PRESETS)} or {skeleton.NUM_JOINTS} explicit entries')
        table = _SOURCES[preset_or_entries]
        return mapping_from_entries([table[j] for j in skeleton.JOINT_NAMES],
                                    name=preset_or_entries)
    return mapping_from_entries(preset_or_entries)


@dataclass(frozen=True)
class CompiledMapping:
    """A mapping resolved for one tracker joint-name tuple: a (24, N) averaging matrix."""

    weights: np.ndarray   # (24, N) float64, rows sum to 1 or 0
    uses: np.ndarray      # (24, N) bool, weights > 0
    available: np.ndarray  # (24,) bool, standard joints with a source in the tuple

    def apply(self, positions_m: np.ndarray, valid: np.ndarray
              ) -> Tuple[np.ndarray, np.ndarray]:
        """Map tracker positions (N, 3) and validity (N,) to standard (24, 3), (24,)."""
        clean = np.where(valid[:, None], positions_m, 0.0)  # (N, 3), NaN-free
        mapped = self.weights @ clean  # (24, 3)
        mapped_valid = self.available & ~(self.uses @ ~valid)  # every source valid
        return mapped, mapped_valid


def compile_mapping(mapping: JointMapping, joint_names: Sequence[str]) -> CompiledMapping:
    """Resolve `mapping` for one tuple of tracker joint names; raise MappingError if unusable."""
    if not all(isinstance(n, str) for n in joint_names):
        raise MappingError('unknown_joint_names', 'joint names must be strings')
    lowered = [n.strip().lower() for n in joint_names]
    index = {}
    for i, name in enumerate(lowered):
        if name in index:
            raise MappingError('duplicate_joint_names', f'joint {joint_names[i]!r} repeats')
        index[name] = i
    num = len(lowered)
    weights = np.zeros((skeleton.NUM_JOINTS, num))
    available = np.zeros(skeleton.NUM_JOINTS, dtype=bool)
    for j, sources in enumerate(mapping.sources):
        if sources and all(s in index for s in sources):
            weights[j, [index[s] for s in sources]] = 1.0 / len(sources)
            available[j] = True
    if not available.any():
        raise MappingError('unknown_joint_names', f'none of the {num} joint names maps onto '
                           f'the standard body with mapping {mapping.name!r}')
    return CompiledMapping(weights=weights, uses=weights > 0, available=available)
