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
The CMU exponential-map set of the 8-action CMU prediction benchmark.

Files `{train,test}/ACTION/ACTION_N.txt` (Li et al., CVPR 2018; used by LTD,
MSR-GCN, PGBIG): one frame a line, 117 comma-separated numbers: the root
position (values 0:3, CMU ASF length units, y up), then 38 exp-map triples
(radians), one per joint of the 38-joint tree; triple 0 is the root rotation.

The tree (parents, offsets, exp-map layout) is the one published with the
benchmark's reference code, LTD (wei-mao-2019/LearnTrajDep)
utils/forward_kinematics.py `_some_variables_cmu`: ASF-unit offsets times
70, which the benchmark calls millimetres (true metres are ASF units times
0.0564444, so its "mm" are 1.24 real mm).  The FK convention is that of
Human3.6M (see h36m.py), x the subject's left, y up, z forward (the CMU
frame).  The tree is the CMU ASF with the thorax bone of zero length (as in
the CMU BVH conversions) and zero-length joints where ASF bones carry no
length (hip joints' starts, lowerback, clavicles, wrists, thumbs).

Frame rate.  The files are CMU trials at 120 Hz, converted from the CMU BVH
files: test walking_1 is 35_01.bvh (a 120 Hz trial) frame for frame, with
the same root positions and, for every BVH joint, expmap_to_matrix(r)^T
equal to the BVH's ZYX Euler rotation (so the reference FK is the BVH's);
the triples of the tree's 7 leaves are the BVH End Sites (always zero).
Frame 0 of every file is thus the converter's T-pose (root position equal
to frame 1's, root rotation exactly zero).  Other lengths match too (train
walking_1 has 344 frames like 02_01.bvh), and the walking gait cycle is
about 130 frames, 1.1 s at 120 Hz.  The benchmark protocol (LTD
`load_data_cmu_3d`, also MSR-GCN `CMU_Motion3D`) runs `fkl_torch` on every
frame of the file and keeps every 2nd frame from frame 0 (`range(0, n, 2)`);
that FK skips the root's rotation and position (its loop only composes
joints whose parent index is > 0), which equals zeroing them.  Papers then
label output frame k as k * 40 ms, i.e. 25 Hz (80/160/320/400/560/1000 ms =
frames 2/4/8/10/14/25), although the kept frames are 60 Hz in real time.
`cmu_expmap_benchmark_positions_mm` reproduces those frames;
BENCHMARK_NOMINAL_FPS is the rate the published numbers assume and
BENCHMARK_TRUE_FPS the real one.

`read_cmu_expmap` drops the T-pose frame 0 and returns the trial at 120 Hz.
The files name no CMU subject; the recording's subject is the benchmark
split ('cmu_expmap_train' / 'cmu_expmap_test'), so subject-wise splits keep
the benchmark's own split.
"""

from pathlib import Path
from typing import Optional, Tuple

from motionte_ros.data import cmu_body
from motionte_ros.data import h36m
from motionte_ros.data import labels
from motionte_ros.data.recording import MotionFileError, Recording
import numpy as np

CMU_EXPMAP_FPS = 120.0
CMU_EXPMAP_VALUES_PER_FRAME = 117
CMU_EXPMAP_NUM_JOINTS = 38
# The benchmark keeps every 2nd frame (60 Hz) and reports it as 25 Hz.
BENCHMARK_STEP = 2
BENCHMARK_TRUE_FPS = CMU_EXPMAP_FPS / BENCHMARK_STEP
BENCHMARK_NOMINAL_FPS = 25.0
# The reference code's offset scale: ASF units -> the benchmark's "mm".
REFERENCE_MM_PER_UNIT = 70.0

# Parents of the 38 joints (published 1-based list minus one).
CMU_EXPMAP_PARENTS: Tuple[int, ...] = tuple(np.array([
    0, 1, 2, 3, 4, 5, 6, 1, 8, 9, 10, 11, 12, 1, 14, 15, 16, 17, 18, 19, 16,
    21, 22, 23, 24, 25, 26, 24, 28, 16, 30, 31, 32, 33, 34, 35, 33, 37]) - 1)

# Offsets of each joint from its parent, ASF length units, CMU frame (38, 3).
CMU_EXPMAP_OFFSETS_UNITS = np.array([
    0, 0, 0, 0, 0, 0, 1.65674, -1.80282, 0.62477, 2.59720, -7.13576, 0,
    2.49236, -6.84770, 0, 0.19704, -0.54136, 2.14581, 0, 0, 1.11249, 0, 0, 0,
    -1.61070, -1.80282, 0.62476, -2.59502, -7.12977, 0, -2.46780, -6.78024, 0,
    -0.23024, -0.63258, 2.13368, 0, 0, 1.11569, 0, 0, 0,
    0.01961, 2.05450, -0.14112, 0.01021, 2.06436, -0.05921, 0, 0, 0,
    0.00713, 1.56711, 0.14968, 0.03429, 1.56041, -0.10006, 0.01305, 1.62560, -0.05265,
    0, 0, 0, 3.54205, 0.90436, -0.17364, 4.86513, 0, 0, 3.35554, 0, 0, 0, 0, 0,
    0.66117, 0, 0, 0.53306, 0, 0, 0, 0, 0, 0.54120, 0, 0.54120, 0, 0, 0,
    -3.49802, 0.75994, -0.32616, -5.02649, 0, 0, -3.36431, 0, 0, 0, 0, 0,
    -0.73041, 0, 0, -0.58887, 0, 0, 0, 0, 0, -0.59786, 0, 0.59786,
], dtype=np.float64).reshape(CMU_EXPMAP_NUM_JOINTS, 3)
CMU_EXPMAP_OFFSETS_UNITS.setflags(write=False)
CMU_EXPMAP_OFFSETS_MM = CMU_EXPMAP_OFFSETS_UNITS * REFERENCE_MM_PER_UNIT
CMU_EXPMAP_OFFSETS_MM.setflags(write=False)

# Standard joint -> (tree joint whose rotation moves the segment, tree joint
# whose offset is its rest direction); as h36m.H36M_SEGMENTS.  Joints: 0 root,
# 1-6 left hip joint, hip, knee, ankle, toe base, toe end; 7-12 the right;
# 13 lowerback, 14 upperback, 15 thorax, 16 lowerneck, 17 upperneck, 18 head,
# 19 head end; 20-28 left clavicle start, shoulder, elbow, wrist, hand start,
# hand end, finger end, thumb start, thumb end; 29-37 the right.  spine3 is
# the zero-length thorax: it follows the thorax rotation along the upperback
# direction; collar and shoulder share the clavicle, as in cmu_body.
CMU_EXPMAP_SEGMENTS: Tuple[Optional[Tuple[int, int]], ...] = (
    None,                  # pelvis <- 0 (root)
    (1, 2), (7, 8),        # left_hip, right_hip
    (13, 14),              # spine1: lowerback
    (2, 3), (8, 9),        # left_knee, right_knee
    (14, 15),              # spine2: upperback
    (3, 4), (9, 10),       # left_ankle, right_ankle
    (15, 15),              # spine3: thorax (zero length in the tree)
    (4, 5), (10, 11),      # left_foot, right_foot (toe base)
    (16, 17),              # neck: lowerneck
    (20, 21), (29, 30),    # left_collar, right_collar
    (17, 18),              # head: upperneck
    (20, 21), (29, 30),    # left_shoulder, right_shoulder
    (21, 22), (30, 31),    # left_elbow, right_elbow
    (22, 23), (31, 32),    # left_wrist, right_wrist
    (24, 25), (33, 34),    # left_hand, right_hand
)


def read_cmu_expmap_frames(path) -> np.ndarray:
    """Read a CMU exp-map benchmark file into (F, 117) values (ASF units and radians)."""
    return h36m.read_expmap_csv(path, CMU_EXPMAP_VALUES_PER_FRAME)


def cmu_expmap_native_positions_mm(frames: np.ndarray) -> np.ndarray:
    """
    Return the 38-joint tree's positions (F, 38, 3) in the benchmark's mm, CMU frame.

    `frames` (F, 117) as in the files; the root position (ASF units) is
    scaled like the offsets and the root rotation applied.
    """
    frames = np.array(frames, dtype=np.float64)
    assert frames.ndim == 2 and frames.shape[1] == CMU_EXPMAP_VALUES_PER_FRAME, \
        f'expected (F, {CMU_EXPMAP_VALUES_PER_FRAME}) exp-map frames, got {frames.shape}'
    frames[:, :3] *= REFERENCE_MM_PER_UNIT
    positions, _ = h36m.expmap_tree_fk(CMU_EXPMAP_PARENTS, CMU_EXPMAP_OFFSETS_MM, frames)
    return positions


def cmu_expmap_benchmark_positions_mm(frames: np.ndarray) -> np.ndarray:
    """
    Return the benchmark's poses (ceil(F / 2), 38, 3) in its mm (labelled 25 Hz).

    As LTD `load_data_cmu_3d`: every 2nd frame of the whole file (T-pose
    frame 0 included), root position and rotation ignored.
    """
    frames = np.array(frames, dtype=np.float64)[::BENCHMARK_STEP]
    frames[:, 0:6] = 0.0
    return cmu_expmap_native_positions_mm(frames)


def _has_tpose_first(frames: np.ndarray) -> bool:
    return (frames.shape[0] > 1 and np.array_equal(frames[0, :3], frames[1, :3])
            and not np.any(frames[0, 3:6]))


def read_cmu_expmap(path, action: Optional[str] = None,
                    fps: float = CMU_EXPMAP_FPS) -> Recording:
    """
    Read a CMU exp-map benchmark file and retarget it onto the standard body.

    `action`, a class name, defaults to the one of the action folder.  The
    converter's T-pose frame 0 is dropped; root translation and rotation
    are kept.
    """
    path = Path(path)
    frames = read_cmu_expmap_frames(path)
    if _has_tpose_first(frames):
        frames = frames[1:]
    if action is None:
        try:
            action = labels.action_from_expmap_folder(path.parent.name)
        except ValueError as e:
            raise MotionFileError(path, None, f'expected a file in an action folder ({e})') \
                from None
    _, global_rotations = h36m.expmap_tree_fk(CMU_EXPMAP_PARENTS, CMU_EXPMAP_OFFSETS_UNITS,
                                              frames)
    positions_m = h36m.expmap_tree_to_standard(
        global_rotations, frames[:, :3] * cmu_body.CMU_UNIT_M, CMU_EXPMAP_OFFSETS_UNITS,
        CMU_EXPMAP_SEGMENTS, cmu_body.Q_CMU_TO_STANDARD)
    split = path.parent.parent.name
    return Recording(
        name=f'cmu_expmap/{split}/{path.stem}',
        positions_m=positions_m,
        fps=float(fps),
        subject=f'cmu_expmap_{split}',
        action=action,
        source=str(path),
        description=f'CMU exp-map benchmark, {split} split, {path.stem}',
    )


h36m.check_segments(CMU_EXPMAP_PARENTS, CMU_EXPMAP_OFFSETS_UNITS,
                    CMU_EXPMAP_SEGMENTS, 'CMU exp-map')
