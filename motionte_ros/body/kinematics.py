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
Forward kinematics, retargeting onto the standard body, rotation conversions.

The one implementation of forward kinematics in the package.  Rotations are
(..., 3, 3) matrices acting on column vectors; conversions go through scipy.
"""

from typing import Sequence, Tuple

from motionte_ros.body import skeleton
import numpy as np
from scipy.spatial.transform import Rotation


def euler_to_matrix(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """
    Convert intrinsic Euler angles in degrees, (..., 3), to (..., 3, 3) matrices.

    `order` names the axes in the order the rotations are composed, e.g. 'ZYX'
    means R = Rz @ Ry @ Rx (upper case: intrinsic, as in BVH and ASF files).
    """
    angles_deg = np.asarray(angles_deg, dtype=np.float64)
    flat = angles_deg.reshape(-1, 3)
    mats = Rotation.from_euler(order, flat, degrees=True).as_matrix()
    return mats.reshape(angles_deg.shape[:-1] + (3, 3))


def expmap_to_matrix(rotvec: np.ndarray) -> np.ndarray:
    """Convert exponential-map (axis times angle in radians) vectors (..., 3) to matrices."""
    rotvec = np.asarray(rotvec, dtype=np.float64)
    mats = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix()
    return mats.reshape(rotvec.shape[:-1] + (3, 3))


def quaternion_wxyz_to_matrix(quat_wxyz: np.ndarray) -> np.ndarray:
    """Convert (..., 4) quaternions stored w first to (..., 3, 3) matrices."""
    quat_wxyz = np.asarray(quat_wxyz, dtype=np.float64)
    flat = quat_wxyz.reshape(-1, 4)
    mats = Rotation.from_quat(flat[:, [1, 2, 3, 0]]).as_matrix()
    return mats.reshape(quat_wxyz.shape[:-1] + (3, 3))


def local_to_global(parents: Sequence[int], local_rotations: np.ndarray) -> np.ndarray:
    """
    Compose local joint rotations (F, J, 3, 3) down a tree into global ones.

    `parents[j]` is the parent index of joint j (-1 for a root) and parents
    precede children.
    """
    assert local_rotations.ndim == 4 and local_rotations.shape[-2:] == (3, 3), \
        f'expected (F, J, 3, 3) rotations, got {local_rotations.shape}'
    assert local_rotations.shape[1] == len(parents), \
        f'{len(parents)} parents for {local_rotations.shape[1]} joints'
    global_rotations = np.empty_like(local_rotations)
    for j, parent in enumerate(parents):
        if parent < 0:
            global_rotations[:, j] = local_rotations[:, j]
        else:
            global_rotations[:, j] = global_rotations[:, parent] @ local_rotations[:, j]
    return global_rotations


def forward_kinematics(parents: Sequence[int], offsets: np.ndarray,
                       local_rotations: np.ndarray,
                       root_positions: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Joint positions (F, J, 3) and global rotations (F, J, 3, 3) of a tree.

    Joint j sits at its parent's position plus the parent's global rotation
    applied to `offsets[j]` (BVH convention: a joint's rotation moves its
    children).  `root_positions` is (F, 3); units are those of `offsets`.
    """
    offsets = np.asarray(offsets, dtype=np.float64)
    num_frames, num_joints = local_rotations.shape[:2]
    assert offsets.shape == (num_joints, 3), \
        f'expected ({num_joints}, 3) offsets, got {offsets.shape}'
    assert root_positions.shape == (num_frames, 3), \
        f'expected ({num_frames}, 3) root positions, got {root_positions.shape}'
    global_rotations = local_to_global(parents, local_rotations)
    positions = np.empty((num_frames, num_joints, 3))
    for j, parent in enumerate(parents):
        if parent < 0:
            positions[:, j] = root_positions + offsets[j]
        else:
            positions[:, j] = positions[:, parent] + global_rotations[:, parent] @ offsets[j]
    return positions, global_rotations


def retarget_to_standard(segment_rotations: np.ndarray, root_positions_m: np.ndarray,
                         rest_directions: np.ndarray) -> np.ndarray:
    """
    Place the standard body with a source's segment orientations, (F, 24, 3) metres.

    For each standard joint j > 0, `segment_rotations[:, j]` (F, 24, 3, 3) is
    the global rotation of the source segment that runs from the parent of j
    to j, and `rest_directions[j]` (24, 3) is that segment's direction in the
    source's rest pose.  Both are already in the standard frame (Z up).  The
    standard joint sits at its parent plus the standard bone length along the
    rotated rest direction, so every bone keeps the standard body's length
    whatever the subject's size.  Entry 0 of both inputs is ignored; the
    pelvis is placed at `root_positions_m` (F, 3).
    """
    num_frames = segment_rotations.shape[0]
    assert segment_rotations.shape == (num_frames, skeleton.NUM_JOINTS, 3, 3), \
        f'expected (F, 24, 3, 3) segment rotations, got {segment_rotations.shape}'
    assert root_positions_m.shape == (num_frames, 3), \
        f'expected ({num_frames}, 3) root positions, got {root_positions_m.shape}'
    directions = np.asarray(rest_directions, dtype=np.float64)
    norms = np.linalg.norm(directions, axis=1, keepdims=True)
    assert np.all(norms[1:] > 1e-9), 'every non-root segment needs a rest direction'
    bones = skeleton.BONE_LENGTHS_M[:, None] * directions / np.maximum(norms, 1e-12)
    positions = np.empty((num_frames, skeleton.NUM_JOINTS, 3))
    positions[:, 0] = root_positions_m
    for j in range(1, skeleton.NUM_JOINTS):
        parent = skeleton.PARENTS[j]
        positions[:, j] = positions[:, parent] + segment_rotations[:, j] @ bones[j]
    return positions


def change_frame(rotation: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Apply a fixed frame change (3, 3) to points (..., 3)."""
    return np.asarray(positions) @ np.asarray(rotation).T


def conjugate_rotations(rotation: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    """Express rotations (..., 3, 3) of one frame in another: Q @ R @ Q^T."""
    return rotation @ matrices @ rotation.T
