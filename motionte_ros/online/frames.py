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
Coordinate frames of the input: rigid transforms, their sources and the up-axis check.

The model needs gravity-aligned, Z-up input (REP 103); trackers publish in
camera frames.  A transform source answers "the transform of frame X into
the fixed frame at stamp t" (`lookup`); `StaticTransform` is the source
given as parameters (a fixed camera), motionte_ros/ros/tf2_source.py the
tf2 one.  `UpAxisMonitor` notices input whose up direction is not +Z.
Rotation maths: motionte_ros/body/kinematics.py, imported on first use (it
imports scipy, which the node does not load otherwise).
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Dict, Optional, Sequence

from motionte_ros.body import skeleton
import numpy as np

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class RigidTransform:
    """Maps points of `child` frame coordinates into `parent` frame: p = R q + t."""

    parent: str
    child: str
    rotation: np.ndarray     # (3, 3)
    translation_m: np.ndarray  # (3,)

    @classmethod
    def from_xyzw(cls, parent: str, child: str, translation_m: Sequence[float],
                  quaternion_xyzw: Sequence[float]) -> 'RigidTransform':
        """
        Build the transform from a translation and a ROS (x, y, z, w) quaternion.

        Raises ValueError on a wrong length or a quaternion far from unit
        norm (more than 1 % off: a typo rather than rounding).
        """
        t = np.asarray(translation_m, dtype=np.float64)
        q = np.asarray(quaternion_xyzw, dtype=np.float64)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise ValueError(f'translation must be 3 finite numbers (x, y, z), got {list(t)}')
        if q.shape != (4,) or not np.all(np.isfinite(q)):
            raise ValueError(f'rotation must be 4 finite numbers (x, y, z, w), got {list(q)}')
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > 0.01:
            raise ValueError(f'rotation quaternion (x, y, z, w) must have unit norm, got '
                             f'{norm:.4f}')
        from motionte_ros.body import kinematics  # imports scipy: only where a transform is used
        rotation = kinematics.quaternion_wxyz_to_matrix(q[[3, 0, 1, 2]] / norm)
        return cls(parent, child, rotation, t)

    @classmethod
    def identity(cls, frame: str) -> 'RigidTransform':
        """Return the transform of `frame` into itself."""
        return cls(frame, frame, np.eye(3), np.zeros(3))

    def inverse(self) -> 'RigidTransform':
        """Return the transform of `parent` coordinates into `child` coordinates."""
        rotation_t = self.rotation.T
        return RigidTransform(self.child, self.parent, rotation_t,
                              -rotation_t @ self.translation_m)

    def apply(self, positions_m: np.ndarray) -> np.ndarray:
        """Map points (..., 3) of the child frame into the parent frame (NaN stays NaN)."""
        from motionte_ros.body import kinematics
        return kinematics.change_frame(self.rotation, positions_m) + self.translation_m


class TransformSource:
    """Where transforms into the fixed frame come from (the interface)."""

    def lookup(self, target_frame: str, source_frame: str,
               stamp_ns: int) -> Optional[RigidTransform]:
        """Return the transform of `source_frame` into `target_frame` at `stamp_ns`, or None."""
        raise NotImplementedError

    def close(self) -> None:
        """Stop what the source runs (a tf2 listener's thread); nothing for the others."""


class StaticTransform(TransformSource):
    """One fixed transform given as parameters (a fixed camera); works without tf2."""

    def __init__(self, transform: RigidTransform):
        """Serve `transform` (parent <- child), its inverse and the identities."""
        self._by_pair = {(transform.parent, transform.child): transform,
                         (transform.child, transform.parent): transform.inverse()}

    def lookup(self, target_frame: str, source_frame: str,
               stamp_ns: int) -> Optional[RigidTransform]:
        """Return the transform at any stamp; None for frames it does not connect."""
        if target_frame == source_frame:
            return RigidTransform.identity(target_frame)
        return self._by_pair.get((target_frame, source_frame))


@dataclass(frozen=True)
class UpAxisConfig:
    """When a body's up direction counts as not +Z."""

    # 60 deg: an upright person's pelvis -> neck direction stays within about 30 deg
    # of the vertical while walking, running or leaning, and a swapped or
    # camera frame (y down, z forward) puts it at 90 deg or more: half-way between.
    max_angle_deg: float = 60.0
    min_duration_s: float = 2.0   # flagged once off for this long (stamp time)
    window_s: float = 0.5         # the up direction is the mean over this much of a body

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if not 0.0 < self.max_angle_deg < 180.0:
            raise ValueError('UpAxisConfig: max_angle_deg must be in (0, 180)')
        if self.min_duration_s < 0 or self.window_s <= 0:
            raise ValueError('UpAxisConfig: min_duration_s must be >= 0 and window_s > 0')


_PELVIS = skeleton.JOINT_INDEX['pelvis']
_NECK = skeleton.JOINT_INDEX['neck']


def up_direction(pose_m: np.ndarray) -> Optional[np.ndarray]:
    """Return the unit pelvis -> neck vector of a pose (24, 3); None if either is missing."""
    up = pose_m[_NECK] - pose_m[_PELVIS]
    norm = float(np.linalg.norm(up))
    if not math.isfinite(norm) or norm < 1e-6:
        return None
    return up / norm


def angle_from_z_deg(directions: np.ndarray) -> float:
    """Return the angle between the mean of unit vectors (F, 3) and +Z, degrees (NaN: none)."""
    return _angle_deg(*np.sum(directions, axis=0))


def _angle_deg(x: float, y: float, z: float) -> float:
    """Return the angle between (x, y, z) and +Z, degrees; NaN for a (near) zero vector."""
    length = math.sqrt(x * x + y * y + z * z)
    if not length > 1e-9:
        return math.nan
    return math.degrees(math.acos(max(-1.0, min(1.0, z / length))))


class UpAxisMonitor:
    """Per body: whether the up direction (pelvis -> neck) is far from +Z for long."""

    def __init__(self, config: UpAxisConfig = UpAxisConfig()):
        """Start with no bodies."""
        self.config = config
        self._ups: Dict[str, deque] = {}         # body -> (stamp_ns, unit up vector (3,))
        self._sums: Dict[str, np.ndarray] = {}   # body -> sum of the vectors in its window
        self._off_since_ns: Dict[str, int] = {}  # body -> stamp when it went off
        self._angle_deg: Dict[str, float] = {}   # body -> newest angle

    def update(self, body_id: str, stamp_ns: int, pose_m: np.ndarray) -> None:
        """Add a body's observed pose (24, 3) at `stamp_ns` (NaN where missing)."""
        up = up_direction(pose_m)
        if up is None:
            return
        ups = self._ups.setdefault(body_id, deque())
        if ups and stamp_ns < ups[-1][0]:  # a replay looped: start again
            ups.clear()
            self._off_since_ns.pop(body_id, None)
        ups.append((stamp_ns, up))
        # A running sum: about 18 us an update, against 68 for the mean of the window.
        total = self._sums[body_id] = (up.copy() if len(ups) == 1
                                       else self._sums[body_id] + up)
        while stamp_ns - ups[0][0] > self.config.window_s * NS_PER_S:
            total -= ups.popleft()[1]
        angle = _angle_deg(*total.tolist())
        self._angle_deg[body_id] = angle
        if angle > self.config.max_angle_deg:
            self._off_since_ns.setdefault(body_id, stamp_ns)
        else:
            self._off_since_ns.pop(body_id, None)

    def flagged(self) -> Dict[str, tuple]:
        """Return body -> (angle_deg, seconds off) for bodies off for min_duration_s."""
        out = {}
        for body_id, since_ns in self._off_since_ns.items():
            off_s = (self._ups[body_id][-1][0] - since_ns) / NS_PER_S
            if off_s >= self.config.min_duration_s:
                out[body_id] = (self._angle_deg[body_id], off_s)
        return out

    def angles_deg(self) -> Dict[str, float]:
        """Return each body's newest up angle from +Z, degrees."""
        return dict(self._angle_deg)

    def forget(self, body_id: str) -> None:
        """Drop a body (stale or evicted)."""
        self._ups.pop(body_id, None)
        self._sums.pop(body_id, None)
        self._off_since_ns.pop(body_id, None)
        self._angle_deg.pop(body_id, None)
