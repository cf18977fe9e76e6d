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
Conversions between the package's messages and numpy arrays.

The only module that reads or writes message fields.  Times are integer
nanoseconds in the pure core (`stamp_ns`); float32[] fields are filled from
numpy through `array.array('f')`, which the generated setters accept without
a per-element check (about 2 us for 7,200 values instead of about 0.5 ms).
"""

import array
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from motionte_ros.msg import ActionEstimate, ForecastError, MotionFeatures
from motionte_ros.msg import MotionForecast, Skeleton
import numpy as np
from std_msgs.msg import Header

NS_PER_S = 1_000_000_000


def time_to_ns(stamp: Time) -> int:
    """Return a builtin_interfaces Time (or Duration) as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_time(stamp_ns: int) -> Time:
    """Return integer nanoseconds (>= 0) as a builtin_interfaces Time."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def ns_to_duration(duration_ns: int) -> Duration:
    """Return integer nanoseconds (>= 0) as a builtin_interfaces Duration."""
    sec, nanosec = divmod(int(duration_ns), NS_PER_S)
    return Duration(sec=sec, nanosec=nanosec)


def _header(stamp_ns: int, frame_id: str) -> Header:
    return Header(stamp=ns_to_time(stamp_ns), frame_id=frame_id)


def _float32_field(values: np.ndarray) -> array.array:
    field = array.array('f')
    field.frombytes(np.ascontiguousarray(values, dtype=np.float32).tobytes())
    return field


@dataclass(frozen=True)
class SkeletonFrame:
    """One Skeleton message as arrays."""

    stamp_ns: int
    frame_id: str
    body_id: str
    joint_names: Tuple[str, ...]
    positions_m: np.ndarray            # (J, 3) float64
    confidence: Optional[np.ndarray]   # (J,) float32, or None when the message had none


def skeleton_from_msg(msg: Skeleton) -> SkeletonFrame:
    """
    Read a Skeleton message into arrays.

    Lengths are not checked here; the predictor validates them and counts drops.
    """
    positions = np.array([(p.x, p.y, p.z) for p in msg.positions], dtype=np.float64)
    confidence = np.frombuffer(msg.confidence, dtype=np.float32).copy() \
        if len(msg.confidence) else None
    return SkeletonFrame(
        stamp_ns=time_to_ns(msg.header.stamp), frame_id=msg.header.frame_id,
        body_id=msg.body_id, joint_names=tuple(msg.joint_names),
        positions_m=positions.reshape(-1, 3), confidence=confidence)


def skeleton_to_msg(stamp_ns: int, frame_id: str, body_id: str, joint_names: Sequence[str],
                    positions_m: np.ndarray,
                    confidence: Optional[np.ndarray] = None) -> Skeleton:
    """Build a Skeleton message from (J, 3) positions in metres."""
    positions_m = np.asarray(positions_m, dtype=np.float64)
    assert positions_m.shape == (len(joint_names), 3), \
        f'expected ({len(joint_names)}, 3) positions, got {positions_m.shape}'
    msg = Skeleton(header=_header(stamp_ns, frame_id), body_id=body_id,
                   joint_names=list(joint_names),
                   positions=[Point(x=x, y=y, z=z) for x, y, z in positions_m.tolist()])
    if confidence is not None:
        msg.confidence = _float32_field(confidence)
    return msg


@dataclass(frozen=True)
class ForecastData:
    """One MotionForecast message as arrays."""

    stamp_ns: int
    frame_id: str
    body_id: str
    model_name: str
    joint_names: Tuple[str, ...]
    frame_period_ns: int
    positions_m: np.ndarray              # (K, J, 3) float32
    uncertainty_m: Optional[np.ndarray]  # (K, J, 3) float32, or None

    def frame_stamps_ns(self) -> np.ndarray:
        """Return the time each forecast frame is predicted for, (K,) ns."""
        k = np.arange(1, self.positions_m.shape[0] + 1, dtype=np.int64)
        return self.stamp_ns + k * self.frame_period_ns


def forecast_to_msg(data: ForecastData) -> MotionForecast:
    """Build a MotionForecast message; positions are flattened frames x joints x 3."""
    num_frames, num_joints = data.positions_m.shape[:2]
    assert data.positions_m.shape == (num_frames, len(data.joint_names), 3), \
        f'expected (K, {len(data.joint_names)}, 3) positions, got {data.positions_m.shape}'
    msg = MotionForecast(header=_header(data.stamp_ns, data.frame_id), body_id=data.body_id,
                         model_name=data.model_name, joint_names=list(data.joint_names),
                         frame_period=ns_to_duration(data.frame_period_ns),
                         num_frames=num_frames, positions=_float32_field(data.positions_m))
    if data.uncertainty_m is not None:
        assert data.uncertainty_m.shape == data.positions_m.shape, \
            'uncertainty must have the layout of positions'
        msg.uncertainty = _float32_field(data.uncertainty_m)
    return msg


def forecast_from_msg(msg: MotionForecast) -> ForecastData:
    """Read a MotionForecast message; raises ValueError if its sizes disagree."""
    num_joints = len(msg.joint_names)
    expected = int(msg.num_frames) * num_joints * 3
    if len(msg.positions) != expected:
        raise ValueError(f'MotionForecast has {len(msg.positions)} position values, '
                         f'expected num_frames x joints x 3 = {expected}')
    shape = (int(msg.num_frames), num_joints, 3)
    positions = np.frombuffer(msg.positions, dtype=np.float32).reshape(shape).copy()
    uncertainty = None
    if len(msg.uncertainty):
        if len(msg.uncertainty) != expected:
            raise ValueError(f'MotionForecast has {len(msg.uncertainty)} uncertainty '
                             f'values, expected {expected}')
        uncertainty = np.frombuffer(msg.uncertainty, dtype=np.float32).reshape(shape).copy()
    return ForecastData(
        stamp_ns=time_to_ns(msg.header.stamp), frame_id=msg.header.frame_id,
        body_id=msg.body_id, model_name=msg.model_name, joint_names=tuple(msg.joint_names),
        frame_period_ns=time_to_ns(msg.frame_period), positions_m=positions,
        uncertainty_m=uncertainty)


def features_to_msg(stamp_ns: int, frame_id: str, body_id: str, layer: str,
                    values: np.ndarray) -> MotionFeatures:
    """Build a MotionFeatures message from a (D,) activation vector."""
    return MotionFeatures(header=_header(stamp_ns, frame_id), body_id=body_id, layer=layer,
                          values=_float32_field(np.ravel(values)))


def features_from_msg(msg: MotionFeatures) -> Tuple[int, str, str, np.ndarray]:
    """Return (stamp_ns, body_id, layer, values (D,) float32) of a MotionFeatures message."""
    values = np.frombuffer(msg.values, dtype=np.float32).copy()
    return time_to_ns(msg.header.stamp), msg.body_id, msg.layer, values


def action_to_msg(stamp_ns: int, frame_id: str, body_id: str, labels: Sequence[str],
                  probabilities: np.ndarray) -> ActionEstimate:
    """Build an ActionEstimate message; the label is the most probable class."""
    probabilities = np.asarray(probabilities, dtype=np.float32)
    assert probabilities.shape == (len(labels),), \
        f'expected {len(labels)} probabilities, got {probabilities.shape}'
    best = int(np.argmax(probabilities))
    return ActionEstimate(header=_header(stamp_ns, frame_id), body_id=body_id,
                          label=labels[best], confidence=float(probabilities[best]),
                          labels=list(labels), probabilities=_float32_field(probabilities))


def action_from_msg(msg: ActionEstimate) -> Tuple[int, str, str, float, Tuple[str, ...],
                                                   np.ndarray]:
    """Return (stamp_ns, body_id, label, confidence, labels, probabilities) of a message."""
    probabilities = np.frombuffer(msg.probabilities, dtype=np.float32).copy()
    return (time_to_ns(msg.header.stamp), msg.body_id, msg.label, float(msg.confidence),
            tuple(msg.labels), probabilities)


def forecast_error_to_msg(stamp_ns: int, frame_id: str, body_id: str, model_name: str,
                          horizons_ms: Sequence[float], mean_error_mm: Sequence[float],
                          counts: Sequence[int]) -> ForecastError:
    """Build a ForecastError message of running errors per horizon."""
    assert len(horizons_ms) == len(mean_error_mm) == len(counts), \
        'horizons, errors and counts must have one entry per horizon'
    return ForecastError(header=_header(stamp_ns, frame_id), body_id=body_id,
                         model_name=model_name,
                         horizons_ms=_float32_field(np.asarray(horizons_ms)),
                         mean_error_mm=_float32_field(np.asarray(mean_error_mm)),
                         counts=array.array('I', [int(c) for c in counts]))


def forecast_error_from_msg(msg: ForecastError) -> Tuple[str, np.ndarray, np.ndarray,
                                                         np.ndarray]:
    """Return (body_id, horizons_ms, mean_error_mm, counts) of a ForecastError message."""
    return (msg.body_id, np.frombuffer(msg.horizons_ms, dtype=np.float32).copy(),
            np.frombuffer(msg.mean_error_mm, dtype=np.float32).copy(),
            np.array(msg.counts, dtype=np.int64))
