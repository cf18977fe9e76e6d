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
The one implementation of the prediction error: MPJPE per horizon, in millimetres.

MPJPE is the Euclidean distance between predicted and true joint positions,
averaged over joints and windows.  Poses are root-relative, so the root
(pelvis) is identically zero in both and is left out by default
(`SCORED_JOINTS`); including it would only scale every number by 23/24.

Global error (`global_mpjpe_at_horizons_mm`) is the error a planner sees: the
same distance between positions in one fixed frame (root translation
restored), averaged over all 24 joints, pelvis included (`ALL_JOINTS`).  The
pelvis's own horizontal error (`pelvis_horizontal_at_horizons_mm`) is its
distance in the ground plane (X, Y; Z is up).  Name the two apart from the
root-relative error: `pose_mm` (about the pelvis), `global_mm`, `pelvis_mm`.

A horizon of `ms` milliseconds is predicted frame round(ms * fps / 1000),
counted from 1 (frame 1 is the first frame after the input window); at 60 Hz
80 ms is frame 5 (index 4) and 1000 ms is frame 60 (index 59).
"""

from typing import Dict, Sequence, Tuple

from motionte_ros.body import skeleton
import torch

HORIZONS_MS: Tuple[int, ...] = (80, 160, 320, 400, 560, 1000)
SCORED_JOINTS: Tuple[int, ...] = tuple(range(1, skeleton.NUM_JOINTS))  # all but the root
ALL_JOINTS: Tuple[int, ...] = tuple(range(skeleton.NUM_JOINTS))  # global error: pelvis too


def horizon_frame(horizon_ms: float, fps: float) -> int:
    """Return the 1-based frame number of a horizon: round(ms * fps / 1000), at least 1."""
    if not (horizon_ms > 0 and fps > 0):
        raise ValueError(f'horizon {horizon_ms} ms and fps {fps} must be > 0')
    return max(1, int(round(horizon_ms * fps / 1000.0)))


def per_joint_error_mm(pred_m, target_m) -> torch.Tensor:
    """Return Euclidean errors (..., J) in mm between (..., J, 3) positions in metres."""
    pred = torch.as_tensor(pred_m, dtype=torch.float64)
    target = torch.as_tensor(target_m, dtype=torch.float64)
    if not (pred.shape == target.shape and pred.shape[-1] == 3):
        raise ValueError(f'prediction {tuple(pred.shape)} and target {tuple(target.shape)} '
                         f'must match, (..., 3)')
    return 1000.0 * torch.linalg.vector_norm(pred - target, dim=-1)


def mpjpe_per_frame_mm(pred_m, target_m, joints: Sequence[int] = SCORED_JOINTS
                       ) -> torch.Tensor:
    """Return MPJPE per predicted frame (T,) in mm, averaged over windows and `joints`."""
    errors = per_joint_error_mm(pred_m, target_m)  # (B, T, J)
    if not (errors.dim() == 3):
        raise ValueError(f'expected (B, T, J, 3) positions, got {tuple(errors.shape)}+3')
    return errors[..., list(joints)].mean(dim=(0, 2))


def mpjpe_at_horizons_mm(pred_m, target_m, fps: float,
                         horizons_ms: Sequence[float] = HORIZONS_MS,
                         joints: Sequence[int] = SCORED_JOINTS) -> Dict[float, float]:
    """Return {horizon_ms: MPJPE in mm} for (B, T, J, 3) predictions and targets."""
    return at_horizons(mpjpe_per_frame_mm(pred_m, target_m, joints), fps, horizons_ms)


def at_horizons(per_frame, fps: float, horizons_ms: Sequence[float] = HORIZONS_MS
                ) -> Dict[float, float]:
    """Return {horizon_ms: value} read from a per-predicted-frame curve (T,)."""
    out = {}
    for ms in horizons_ms:
        frame = horizon_frame(ms, fps)
        if frame > per_frame.shape[0]:
            raise ValueError(f'horizon {ms} ms is frame {frame} at {fps} Hz, but only '
                             f'{per_frame.shape[0]} frames are predicted')
        out[ms] = float(per_frame[frame - 1])
    return out


def mean_error_mm(pred_m, target_m, joints: Sequence[int] = SCORED_JOINTS) -> float:
    """Return MPJPE in mm averaged over all predicted frames (the validation score)."""
    return float(mpjpe_per_frame_mm(pred_m, target_m, joints).mean())


def global_mpjpe_at_horizons_mm(pred_m, target_m, fps: float,
                                horizons_ms: Sequence[float] = HORIZONS_MS) -> Dict[float, float]:
    """Return {horizon_ms: global MPJPE in mm}: (B, T, J, 3) in one fixed frame, pelvis in."""
    return mpjpe_at_horizons_mm(pred_m, target_m, fps, horizons_ms, ALL_JOINTS)


def pelvis_horizontal_per_frame_mm(pred_root_m, target_root_m) -> torch.Tensor:
    """Return the pelvis's ground-plane (X, Y) error per frame (T,) in mm of (B, T, 3) roots."""
    pred = torch.as_tensor(pred_root_m, dtype=torch.float64)
    target = torch.as_tensor(target_root_m, dtype=torch.float64)
    if not (pred.shape == target.shape and pred.dim() == 3 and pred.shape[-1] == 3):
        raise ValueError(f'expected (B, T, 3) roots, got {tuple(pred.shape)} and '
                         f'{tuple(target.shape)}')
    return 1000.0 * torch.linalg.vector_norm(pred[..., :2] - target[..., :2], dim=-1).mean(0)


def pelvis_horizontal_at_horizons_mm(pred_root_m, target_root_m, fps: float,
                                     horizons_ms: Sequence[float] = HORIZONS_MS
                                     ) -> Dict[float, float]:
    """Return {horizon_ms: mean pelvis ground-plane error in mm} of (B, T, 3) roots."""
    return at_horizons(pelvis_horizontal_per_frame_mm(pred_root_m, target_root_m), fps,
                       horizons_ms)
