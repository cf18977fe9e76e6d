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
The standard 24-joint body: joint names, parents, limbs and rest offsets.

This module is the single source of truth for the body every model sees.

Coordinate convention (used everywhere in the package): positions are in
metres in a right-handed frame with Z up.  In the rest pose the body faces
+X and its left side is +Y (REP 103 body axes).  Every reader converts its
source into this frame exactly once, in its own module.

The rest offsets are the mean of the eight CMU subjects' ASF bones in
../shared/data (lengths in ASF units times 0.0564444 m), mirrored so the
left and right sides have equal lengths.
"""

from typing import Dict, Tuple

import numpy as np

JOINT_NAMES: Tuple[str, ...] = (
    'pelvis', 'left_hip', 'right_hip', 'spine1', 'left_knee', 'right_knee',
    'spine2', 'left_ankle', 'right_ankle', 'spine3', 'left_foot', 'right_foot',
    'neck', 'left_collar', 'right_collar', 'head', 'left_shoulder', 'right_shoulder',
    'left_elbow', 'right_elbow', 'left_wrist', 'right_wrist', 'left_hand', 'right_hand',
)
NUM_JOINTS = len(JOINT_NAMES)
JOINT_INDEX: Dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}

# Parent index of each joint; -1 for the root.  Parents precede children.
PARENTS: Tuple[int, ...] = (
    -1, 0, 0, 0, 1, 2,
    3, 4, 5, 6, 7, 8,
    9, 9, 9, 12, 13, 14,
    16, 17, 18, 19, 20, 21,
)

# Limb groups used by H-TE and the missing-limb experiments.  Every joint is
# in exactly one limb.
LIMBS: Dict[str, Tuple[str, ...]] = {
    'trunk': ('pelvis', 'spine1', 'spine2', 'spine3', 'neck', 'head'),
    'left_arm': ('left_collar', 'left_shoulder', 'left_elbow', 'left_wrist', 'left_hand'),
    'right_arm': ('right_collar', 'right_shoulder', 'right_elbow', 'right_wrist',
                  'right_hand'),
    'left_leg': ('left_hip', 'left_knee', 'left_ankle', 'left_foot'),
    'right_leg': ('right_hip', 'right_knee', 'right_ankle', 'right_foot'),
}
LIMB_NAMES: Tuple[str, ...] = tuple(LIMBS)
LIMB_JOINT_INDICES: Dict[str, Tuple[int, ...]] = {
    limb: tuple(JOINT_INDEX[j] for j in joints) for limb, joints in LIMBS.items()
}

# Offset of each joint from its parent in the rest pose, metres, body frame
# (X forward, Y left, Z up).  Left entries; right ones are mirrored in Y.
_LEFT_AND_CENTRE_OFFSETS_M = {
    'pelvis': (0.0, 0.0, 0.0),
    'left_hip': (0.0405, 0.0908, -0.0988),
    'spine1': (-0.0073, 0.0, 0.1155),
    'left_knee': (0.0, 0.1388, -0.3814),
    'spine2': (-0.0007, 0.0, 0.1154),
    'left_ankle': (0.0, 0.1468, -0.4033),
    'spine3': (0.0028, 0.0, 0.1164),
    'left_foot': (0.1199, 0.0106, -0.0292),
    'neck': (0.0070, 0.0, 0.0954),
    'left_collar': (-0.00225, 0.0907, 0.0309),
    'head': (-0.0129, 0.0, 0.0934),
    'left_shoulder': (-0.00225, 0.0907, 0.0309),
    'left_elbow': (0.0, 0.2934, 0.0),
    'left_wrist': (0.0, 0.1846, 0.0),
    'left_hand': (0.0, 0.0923, 0.0),
}


def _rest_offsets() -> np.ndarray:
    offsets = np.zeros((NUM_JOINTS, 3))
    for i, name in enumerate(JOINT_NAMES):
        if name.startswith('right_'):
            x, y, z = _LEFT_AND_CENTRE_OFFSETS_M['left_' + name[len('right_'):]]
            offsets[i] = (x, -y, z)
        else:
            offsets[i] = _LEFT_AND_CENTRE_OFFSETS_M[name]
    offsets.setflags(write=False)
    return offsets


REST_OFFSETS_M: np.ndarray = _rest_offsets()  # (24, 3)
BONE_LENGTHS_M: np.ndarray = np.linalg.norm(REST_OFFSETS_M, axis=1)  # (24,), 0 for root
BONE_LENGTHS_M.setflags(write=False)

# Left/right joint permutation, for mirroring augmentation and symmetry checks.
MIRROR_INDEX: Tuple[int, ...] = tuple(
    JOINT_INDEX[n.replace('left_', 'right_') if n.startswith('left_')
                else n.replace('right_', 'left_')]
    for n in JOINT_NAMES
)


def rest_pose_m() -> np.ndarray:
    """Return the standard body's rest-pose joint positions, (24, 3) metres."""
    positions = np.zeros((NUM_JOINTS, 3))
    for j in range(1, NUM_JOINTS):
        positions[j] = positions[PARENTS[j]] + REST_OFFSETS_M[j]
    return positions


def bone_lengths_of(positions_m: np.ndarray) -> np.ndarray:
    """Return the parent-child distances of poses, (..., 24) metres (0 for the root)."""
    if not (positions_m.shape[-2:] == (NUM_JOINTS, 3)):
        raise ValueError(f'expected (..., {NUM_JOINTS}, 3) positions, got {positions_m.shape}')
    parents = np.array([max(p, 0) for p in PARENTS])
    return np.linalg.norm(positions_m - positions_m[..., parents, :], axis=-1)
