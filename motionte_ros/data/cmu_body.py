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
The CMU 30-bone body and its mapping onto the standard 24-joint body.

Shared by the ASF/AMC and the BVH readers, so both retarget in exactly the
same way.  A CMU pose is described by the GLOBAL rotation of each ASF bone
(a BVH joint carries the rotation of the ASF bone that starts at it); the
standard joint j is placed along the rotated standard rest offset of j,
using the rotation of the ASF bone that ends at j.

CMU frame: x is the subject's left, y up, z forward.  Standard frame: X
forward, Y left, Z up.  Hence p_std = Q @ p_cmu and R_std = Q @ R @ Q^T.
"""

from typing import Dict, Mapping, Tuple

from motionte_ros.body import kinematics
from motionte_ros.body import skeleton
import numpy as np

# Metres per ASF length unit for the CMU `:units length 0.45` (inches / 0.45).
INCH_M = 2.54 / 100.0
CMU_LENGTH_UNIT = 0.45
CMU_UNIT_M = INCH_M / CMU_LENGTH_UNIT  # 0.0564444 m

# CMU (x left, y up, z forward) -> standard (X forward, Y left, Z up).
Q_CMU_TO_STANDARD = np.array([[0.0, 0.0, 1.0],
                              [1.0, 0.0, 0.0],
                              [0.0, 1.0, 0.0]])
Q_CMU_TO_STANDARD.setflags(write=False)

# The 30 bones of every CMU ASF, parents before children.
ASF_BONE_NAMES: Tuple[str, ...] = (
    'lhipjoint', 'lfemur', 'ltibia', 'lfoot', 'ltoes',
    'rhipjoint', 'rfemur', 'rtibia', 'rfoot', 'rtoes',
    'lowerback', 'upperback', 'thorax', 'lowerneck', 'upperneck', 'head',
    'lclavicle', 'lhumerus', 'lradius', 'lwrist', 'lhand', 'lfingers', 'lthumb',
    'rclavicle', 'rhumerus', 'rradius', 'rwrist', 'rhand', 'rfingers', 'rthumb',
)

# Points of a subject's own skeleton: the root, then the END of each ASF bone.
OWN_POINT_NAMES: Tuple[str, ...] = ('root',) + ASF_BONE_NAMES

# BVH joint (CMU conversions) -> the ASF bone whose rotation it carries, i.e.
# the bone that starts at it.  'root' is the ASF root segment.
BVH_JOINT_TO_ASF_BONE: Dict[str, str] = {
    'Hips': 'root',
    'LowerBack': 'lowerback', 'Spine': 'upperback', 'Spine1': 'thorax',
    'Neck': 'lowerneck', 'Neck1': 'upperneck', 'Head': 'head',
}
for _bvh_side, _asf_side in (('Left', 'l'), ('Right', 'r')):
    _short = _bvh_side[0]
    BVH_JOINT_TO_ASF_BONE.update({
        f'{_short}HipJoint': f'{_asf_side}hipjoint',
        f'{_bvh_side}UpLeg': f'{_asf_side}femur',
        f'{_bvh_side}Leg': f'{_asf_side}tibia',
        f'{_bvh_side}Foot': f'{_asf_side}foot',
        f'{_bvh_side}ToeBase': f'{_asf_side}toes',
        f'{_bvh_side}Shoulder': f'{_asf_side}clavicle',
        f'{_bvh_side}Arm': f'{_asf_side}humerus',
        f'{_bvh_side}ForeArm': f'{_asf_side}radius',
        f'{_bvh_side}Hand': f'{_asf_side}wrist',
        f'{_bvh_side}FingerBase': f'{_asf_side}hand',
        f'{_bvh_side}HandIndex1': f'{_asf_side}fingers',
        f'{_short}Thumb': f'{_asf_side}thumb',
    })

# Standard joint -> the ASF bone that ends at it (the collar sits at the
# clavicle's midpoint, so collar and shoulder both follow the clavicle).
STANDARD_JOINT_TO_ASF_BONE: Dict[str, str] = {
    'spine1': 'lowerback', 'spine2': 'upperback', 'spine3': 'thorax',
    'neck': 'lowerneck', 'head': 'upperneck',
}
for _std_side, _asf_side in (('left', 'l'), ('right', 'r')):
    STANDARD_JOINT_TO_ASF_BONE.update({
        f'{_std_side}_hip': f'{_asf_side}hipjoint',
        f'{_std_side}_knee': f'{_asf_side}femur',
        f'{_std_side}_ankle': f'{_asf_side}tibia',
        f'{_std_side}_foot': f'{_asf_side}foot',
        f'{_std_side}_collar': f'{_asf_side}clavicle',
        f'{_std_side}_shoulder': f'{_asf_side}clavicle',
        f'{_std_side}_elbow': f'{_asf_side}humerus',
        f'{_std_side}_wrist': f'{_asf_side}radius',
        f'{_std_side}_hand': f'{_asf_side}wrist',
    })
assert set(STANDARD_JOINT_TO_ASF_BONE) == set(skeleton.JOINT_NAMES[1:]), \
    'every standard joint but the pelvis needs an ASF bone'


def retarget_cmu(bone_rotations: Mapping[str, np.ndarray],
                 root_positions_m: np.ndarray) -> np.ndarray:
    """
    Place the standard body with CMU bone orientations, (F, 24, 3) metres, standard frame.

    `bone_rotations[bone]` is the (F, 3, 3) global rotation of an ASF bone in
    the CMU frame; `root_positions_m` (F, 3) is the root in the CMU frame in
    metres.  The standard rest offsets are the mean CMU bones, so they are
    also the rest directions of the CMU segments.
    """
    root_positions_m = np.asarray(root_positions_m, dtype=np.float64)
    num_frames = root_positions_m.shape[0]
    assert root_positions_m.shape == (num_frames, 3), \
        f'expected (F, 3) root positions, got {root_positions_m.shape}'
    segments = np.tile(np.eye(3), (num_frames, skeleton.NUM_JOINTS, 1, 1))  # (F, 24, 3, 3)
    for j, name in enumerate(skeleton.JOINT_NAMES[1:], start=1):
        rotation = bone_rotations[STANDARD_JOINT_TO_ASF_BONE[name]]
        assert rotation.shape == (num_frames, 3, 3), \
            f'expected ({num_frames}, 3, 3) rotations for {name}, got {rotation.shape}'
        segments[:, j] = kinematics.conjugate_rotations(Q_CMU_TO_STANDARD, rotation)
    root_std_m = kinematics.change_frame(Q_CMU_TO_STANDARD, root_positions_m)
    return kinematics.retarget_to_standard(segments, root_std_m, skeleton.REST_OFFSETS_M)


def cmu_points_to_standard(points_m: np.ndarray) -> np.ndarray:
    """Express points (..., 3) in metres from the CMU frame in the standard frame."""
    return kinematics.change_frame(Q_CMU_TO_STANDARD, points_m)
