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
from collections import OrderedDict
from dataclasses import dataclass
import struct
from typing import Mapping, Optional, Sequence, Tuple

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseArray, TransformStamped
from motionte_ros.body import skeleton
from motionte_ros.msg import ActionEstimate, ForecastError, MotionFeatures
from motionte_ros.msg import MotionForecast, Skeleton, ZoneStatus
from motionte_ros.online.blend import EXPERTS as BLEND_EXPERTS
from motionte_ros.online.frames import RigidTransform
from motionte_ros.online.label_filter import ActionLabel
from motionte_ros.online.zone import ZoneConfig, ZoneReading
import numpy as np
from rclpy.serialization import deserialize_message
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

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


_CDR_LE = b'\x00\x01'  # encapsulation of little-endian plain CDR, what ROS 2 RMWs send
# The serialized joint_names of the last few name tuples seen (count and strings, as they
# appear in a message) -> the tuple: a tracker sends the same names in every message.
_JOINT_NAMES_SEEN: 'OrderedDict[bytes, Tuple[str, ...]]' = OrderedDict()
_MAX_JOINT_NAMES_SEEN = 8
_MAX_JOINT_NAMES_SEEN_BYTES = 8192  # longer joint_names are read each time, not kept


def skeleton_from_serialized(data: bytes, max_joints: Optional[int] = None) -> SkeletonFrame:
    """
    Read a serialized Skeleton (a raw subscription's bytes) into arrays.

    The same SkeletonFrame as `skeleton_from_msg(deserialize_message(data,
    Skeleton))`: little-endian CDR, what the ROS 2 middlewares send, is read
    directly (about 6 us, 16 when the joint names are new, instead of 50-85:
    rclpy builds a Python object per Point); any other encoding goes through
    rclpy.  Raises ValueError if the bytes are not a Skeleton.  A message
    with more than `max_joints` joint names is not read further (decoding
    10,000 names takes milliseconds): its frame has that many empty names and
    no positions, for the predictor to drop as too_many_joints.
    """
    if bytes(data[:2]) != _CDR_LE:
        try:
            return skeleton_from_msg(deserialize_message(data, Skeleton))
        except Exception as e:  # rclpy raises various types for bad bytes
            raise ValueError(f'not a serialized Skeleton: {e}') from None
    return _skeleton_from_cdr_le(bytes(data), max_joints)


def _cdr_aligned(pos: int, align: int) -> int:
    """Return `pos` moved up to `align` bytes; CDR aligns from the end of the 4-byte header."""
    return pos + (-(pos - 4)) % align


def _cdr_strings(data: bytes, pos: int, n: int) -> Tuple[Tuple[str, ...], int]:
    """Read `n` CDR strings (uint32 length with the NUL, bytes, NUL) at `pos`; return the end."""
    out = []
    for _ in range(n):
        pos = _cdr_aligned(pos, 4)
        if pos + 4 > len(data):
            raise ValueError(f'Skeleton message truncated at byte {pos} of {len(data)}')
        (length,) = struct.unpack_from('<I', data, pos)
        end = pos + 4 + length
        if length == 0 or end > len(data) or data[end - 1] != 0:
            raise ValueError(f'Skeleton message: bad string at byte {pos}')
        try:
            out.append(data[pos + 4:end - 1].decode('utf-8'))
        except UnicodeDecodeError as e:
            raise ValueError(f'Skeleton message: a string is not UTF-8 ({e})') from None
        pos = end
    return tuple(out), pos


def _cdr_count(data: bytes, pos: int, item_bytes: int, align: int) -> Tuple[int, int]:
    """Read a sequence length at `pos`; return it and where its (aligned) items start."""
    pos = _cdr_aligned(pos, 4)
    if pos + 4 > len(data):
        raise ValueError(f'Skeleton message truncated at byte {pos} of {len(data)}')
    (n,) = struct.unpack_from('<I', data, pos)
    start = _cdr_aligned(pos + 4, align) if n else pos + 4
    if start + n * item_bytes > len(data):
        raise ValueError(f'Skeleton message: {n} items do not fit its {len(data)} bytes')
    return n, start


def _cdr_joint_names(data: bytes, pos: int) -> Tuple[Tuple[str, ...], int]:
    """Read the joint_names sequence at `pos`, from bytes seen before when they match."""
    pos = _cdr_aligned(pos, 4)  # a sequence's length is 4-aligned, so its layout is fixed
    for raw, names in tuple(_JOINT_NAMES_SEEN.items()):
        if data.startswith(raw, pos):
            return names, pos + len(raw)
    n, start = _cdr_count(data, pos, 5, 4)  # each name: 4 length bytes and a NUL at least
    names, end = _cdr_strings(data, start, n)
    if end - pos <= _MAX_JOINT_NAMES_SEEN_BYTES:
        _JOINT_NAMES_SEEN[data[pos:end]] = names
    while len(_JOINT_NAMES_SEEN) > _MAX_JOINT_NAMES_SEEN:
        _JOINT_NAMES_SEEN.popitem(last=False)
    return names, end


def _skeleton_from_cdr_le(data: bytes, max_joints: Optional[int]) -> SkeletonFrame:
    if len(data) < 12:
        raise ValueError(f'Skeleton message truncated: {len(data)} bytes')
    sec, nanosec = struct.unpack_from('<iI', data, 4)  # header.stamp
    (frame_id, body_id), pos = _cdr_strings(data, 12, 2)
    if max_joints is not None:
        n, _ = _cdr_count(data, pos, 5, 4)
        if n > max_joints:
            return SkeletonFrame(stamp_ns=sec * NS_PER_S + nanosec, frame_id=frame_id,
                                 body_id=body_id, joint_names=('',) * n,
                                 positions_m=np.zeros((0, 3)), confidence=None)
    joint_names, pos = _cdr_joint_names(data, pos)
    n, pos = _cdr_count(data, pos, 24, 8)  # geometry_msgs/Point: 3 float64
    positions = np.frombuffer(data, '<f8', 3 * n, pos).reshape(-1, 3).astype(np.float64)
    pos += 24 * n
    n, pos = _cdr_count(data, pos, 4, 4)
    confidence = np.frombuffer(data, '<f4', n, pos).astype(np.float32) if n else None
    return SkeletonFrame(stamp_ns=sec * NS_PER_S + nanosec, frame_id=frame_id,
                         body_id=body_id, joint_names=joint_names, positions_m=positions,
                         confidence=confidence)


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
    blend_weights: Optional[np.ndarray] = None  # (E, K) float32 of blend_experts, or None
    blend_experts: Tuple[str, ...] = BLEND_EXPERTS  # the experts' names, rows of blend_weights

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
    if data.blend_weights is not None:
        assert data.blend_weights.shape == (len(data.blend_experts), num_frames), \
            'blend_weights must be experts x frames'
        msg.blend_experts = list(data.blend_experts)
        msg.blend_weights = _float32_field(data.blend_weights)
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
    weights = None
    if len(msg.blend_weights):
        if len(msg.blend_weights) != len(msg.blend_experts) * int(msg.num_frames):
            raise ValueError(f'MotionForecast has {len(msg.blend_weights)} blend weights, '
                             'expected len(blend_experts) x num_frames = '
                             f'{len(msg.blend_experts) * int(msg.num_frames)}')
        weights = np.frombuffer(msg.blend_weights, dtype=np.float32).reshape(
            len(msg.blend_experts), int(msg.num_frames)).copy()
    return ForecastData(
        stamp_ns=time_to_ns(msg.header.stamp), frame_id=msg.header.frame_id,
        body_id=msg.body_id, model_name=msg.model_name, joint_names=tuple(msg.joint_names),
        frame_period_ns=time_to_ns(msg.frame_period), positions_m=positions,
        uncertainty_m=uncertainty, blend_weights=weights,
        blend_experts=tuple(msg.blend_experts) if weights is not None else BLEND_EXPERTS)


def features_to_msg(stamp_ns: int, frame_id: str, body_id: str, layer: str,
                    values: np.ndarray) -> MotionFeatures:
    """Build a MotionFeatures message from a (D,) activation vector."""
    return MotionFeatures(header=_header(stamp_ns, frame_id), body_id=body_id, layer=layer,
                          values=_float32_field(np.ravel(values)))


def features_from_msg(msg: MotionFeatures) -> Tuple[int, str, str, np.ndarray]:
    """Return (stamp_ns, body_id, layer, values (D,) float32) of a MotionFeatures message."""
    values = np.frombuffer(msg.values, dtype=np.float32).copy()
    return time_to_ns(msg.header.stamp), msg.body_id, msg.layer, values


def action_to_msg(stamp_ns: int, frame_id: str, body_id: str, action) -> ActionEstimate:
    """Build an ActionEstimate message from a label_filter.ActionLabel."""
    labels = tuple(action.labels)
    probabilities = np.asarray(action.probabilities, dtype=np.float32)
    raw = np.asarray(action.raw_probabilities, dtype=np.float32)
    if probabilities.shape != (len(labels),) or raw.shape != (len(labels),):
        raise ValueError(f'expected {len(labels)} probabilities, got {probabilities.shape} '
                         f'and {raw.shape}')
    return ActionEstimate(header=_header(stamp_ns, frame_id), body_id=body_id,
                          label=action.label, confidence=float(action.confidence),
                          smoothed=bool(action.smoothed), labels=list(labels),
                          probabilities=_float32_field(probabilities),
                          raw_probabilities=_float32_field(raw),
                          unknown_threshold=float(action.unknown_threshold))


def action_from_msg(msg: ActionEstimate) -> Tuple[int, str, ActionLabel]:
    """Return (stamp_ns, body_id, label_filter.ActionLabel) of an ActionEstimate message."""
    return time_to_ns(msg.header.stamp), msg.body_id, ActionLabel(
        label=msg.label, confidence=float(msg.confidence), smoothed=bool(msg.smoothed),
        labels=tuple(msg.labels),
        probabilities=np.frombuffer(msg.probabilities, dtype=np.float32).copy(),
        raw_probabilities=np.frombuffer(msg.raw_probabilities, dtype=np.float32).copy(),
        unknown_threshold=float(msg.unknown_threshold))


def forecast_error_to_msg(stamp_ns: int, frame_id: str, body_id: str, model_name: str,
                          horizons_ms: Sequence[float], mean_error_mm: Sequence[float],
                          counts: Sequence[int],
                          global_error_mm: Sequence[float] = ()) -> ForecastError:
    """Build a ForecastError message of running errors per horizon (global: fixed frame)."""
    assert len(horizons_ms) == len(mean_error_mm) == len(counts), \
        'horizons, errors and counts must have one entry per horizon'
    assert len(global_error_mm) in (0, len(horizons_ms)), \
        'global errors must have one entry per horizon (or none)'
    return ForecastError(header=_header(stamp_ns, frame_id), body_id=body_id,
                         model_name=model_name,
                         horizons_ms=_float32_field(np.asarray(horizons_ms)),
                         mean_error_mm=_float32_field(np.asarray(mean_error_mm)),
                         global_error_mm=_float32_field(np.asarray(global_error_mm)),
                         counts=array.array('I', [int(c) for c in counts]))


def forecast_error_from_msg(msg: ForecastError) -> Tuple[str, np.ndarray, np.ndarray,
                                                         np.ndarray]:
    """Return (body_id, horizons_ms, mean_error_mm, counts) of a ForecastError message."""
    return (msg.body_id, np.frombuffer(msg.horizons_ms, dtype=np.float32).copy(),
            np.frombuffer(msg.mean_error_mm, dtype=np.float32).copy(),
            np.array(msg.counts, dtype=np.int64))


DIAGNOSTIC_LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')


def diagnostic_status(name: str, level: str, message: str,
                      values: Mapping[str, str]) -> DiagnosticStatus:
    """Build one DiagnosticStatus; level is 'OK', 'WARN', 'ERROR' or 'STALE'."""
    assert level in DIAGNOSTIC_LEVELS, f'level must be one of {DIAGNOSTIC_LEVELS}, got {level}'
    return DiagnosticStatus(level=bytes([DIAGNOSTIC_LEVELS.index(level)]), name=name,
                            message=message,
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


def diagnostics_to_msg(stamp_ns: int, statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    """Build a DiagnosticArray of statuses, stamped `stamp_ns`."""
    return DiagnosticArray(header=_header(stamp_ns, ''), status=list(statuses))


def transform_from_msg(msg: TransformStamped) -> RigidTransform:
    """Read a TransformStamped (child_frame_id into header.frame_id) as a RigidTransform."""
    t, q = msg.transform.translation, msg.transform.rotation
    return RigidTransform.from_xyzw(msg.header.frame_id, msg.child_frame_id,
                                    (t.x, t.y, t.z), (q.x, q.y, q.z, q.w))


# ---------------------------------------------------------------- tracker inputs

# Azure Kinect body-tracking markers: id = body * 100 + joint (k4abt joint order).
KINECT_IDS_PER_BODY = 100


def kinect_markers_to_frames(msg: MarkerArray,
                             joint_names: Sequence[str]) -> Tuple[SkeletonFrame, ...]:
    """
    Read an Azure Kinect body-tracking MarkerArray into one SkeletonFrame per body.

    Marker id = body x 100 + joint index into `joint_names` (the k4abt order);
    indices past the list are named 'joint_<i>' (the mapping ignores them).
    Deletion markers are skipped; body_id is the body number as text.
    """
    bodies = {}
    for marker in msg.markers:
        if marker.action != Marker.ADD:
            continue
        body, joint = divmod(int(marker.id), KINECT_IDS_PER_BODY)
        bodies.setdefault(body, []).append((joint, marker))
    frames = []
    for body, entries in bodies.items():
        entries.sort(key=lambda e: e[0])
        first = entries[0][1]
        names = tuple(joint_names[j] if 0 <= j < len(joint_names) else f'joint_{j}'
                      for j, _ in entries)
        positions = np.array([(m.pose.position.x, m.pose.position.y, m.pose.position.z)
                              for _, m in entries], dtype=np.float64)
        frames.append(SkeletonFrame(
            stamp_ns=time_to_ns(first.header.stamp), frame_id=first.header.frame_id,
            body_id=str(body), joint_names=names, positions_m=positions, confidence=None))
    return tuple(frames)


def pose_array_to_frame(msg: PoseArray, joint_names: Sequence[str],
                        body_id: str) -> SkeletonFrame:
    """Read a PoseArray (one pose per joint, in `joint_names` order) as one body's frame."""
    positions = np.array([(p.position.x, p.position.y, p.position.z) for p in msg.poses],
                         dtype=np.float64).reshape(-1, 3)
    return SkeletonFrame(stamp_ns=time_to_ns(msg.header.stamp),
                         frame_id=msg.header.frame_id, body_id=body_id,
                         joint_names=tuple(joint_names), positions_m=positions,
                         confidence=None)


# ---------------------------------------------------------------- RViz markers

# Bones of the standard body, (parent, child) index pairs.
_BONES = tuple((skeleton.PARENTS[j], j) for j in range(1, skeleton.NUM_JOINTS))
OBSERVED_RGBA = (0.1, 0.8, 0.2, 1.0)
FORECAST_RGB_NEAR = (1.0, 0.6, 0.0)   # first horizon: orange, most opaque
FORECAST_RGB_FAR = (0.9, 0.0, 0.3)    # last horizon: red, most transparent
PELVIS_PATH_RGBA = (0.1, 0.4, 1.0, 0.9)  # the forecast pelvis trajectory: blue


def marker_namespace(body_id: str) -> str:
    """Return the RViz marker namespace of one body."""
    return f'motionte/{body_id}'


def _bone_marker(header: Header, ns: str, marker_id: int, positions_m: np.ndarray,
                 rgba: Sequence[float], width_m: float, lifetime_ns: int) -> Marker:
    finite = np.all(np.isfinite(positions_m), axis=1)
    points = [Point(x=float(a[0]), y=float(a[1]), z=float(a[2]))
              for p, c in _BONES if finite[p] and finite[c]
              for a in (positions_m[p], positions_m[c])]
    marker = Marker(header=header, ns=ns, id=marker_id, type=Marker.LINE_LIST,
                    action=Marker.ADD, points=points,
                    lifetime=ns_to_duration(lifetime_ns))
    marker.pose.orientation.w = 1.0
    marker.scale.x = width_m
    marker.color = ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]),
                             a=float(rgba[3]))
    return marker


def body_markers(stamp_ns: int, frame_id: str, body_id: str, observed_m: np.ndarray,
                 forecasts_m: Sequence[np.ndarray], lifetime_ns: int = 0,
                 pelvis_path_m: Optional[np.ndarray] = None) -> MarkerArray:
    """
    Build the markers of one body: the observed skeleton and forecasts at a few horizons.

    observed_m: (24, 3) metres (NaN joints are left out); forecasts_m: one
    (24, 3) pose per horizon, nearest first, drawn with fading colour;
    pelvis_path_m: (K, 3) the forecast pelvis at every frame, drawn as a line
    from the observed pelvis.  One namespace per body (marker_namespace); ids
    0 (observed), 1.. (horizons), then the pelvis trajectory.
    """
    header = _header(stamp_ns, frame_id)
    ns = marker_namespace(body_id)
    markers = [_bone_marker(header, ns, 0, np.asarray(observed_m), OBSERVED_RGBA, 0.03,
                            lifetime_ns)]
    count = len(forecasts_m)
    for i, pose in enumerate(forecasts_m):
        f = i / max(count - 1, 1)  # 0 near .. 1 far
        rgb = [(1 - f) * a + f * b for a, b in zip(FORECAST_RGB_NEAR, FORECAST_RGB_FAR)]
        markers.append(_bone_marker(header, ns, i + 1, np.asarray(pose),
                                    (*rgb, 0.8 - 0.5 * f), 0.02, lifetime_ns))
    if pelvis_path_m is not None:
        path = np.concatenate([np.asarray(observed_m)[:1], np.asarray(pelvis_path_m)])
        path = path[np.all(np.isfinite(path), axis=1)]
        line = Marker(header=header, ns=ns, id=count + 1, type=Marker.LINE_STRIP,
                      action=Marker.ADD, lifetime=ns_to_duration(lifetime_ns),
                      points=[Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in path])
        line.pose.orientation.w = 1.0
        line.scale.x = 0.02
        line.color = ColorRGBA(r=PELVIS_PATH_RGBA[0], g=PELVIS_PATH_RGBA[1],
                               b=PELVIS_PATH_RGBA[2], a=PELVIS_PATH_RGBA[3])
        markers.append(line)
    return MarkerArray(markers=markers)


def delete_body_markers(stamp_ns: int, frame_id: str, body_id: str,
                        num_markers: int) -> MarkerArray:
    """Build DELETE markers for ids 0 .. num_markers - 1 of one body's namespace."""
    header = _header(stamp_ns, frame_id)
    return MarkerArray(markers=[
        Marker(header=header, ns=marker_namespace(body_id), id=i, action=Marker.DELETE)
        for i in range(num_markers)])


def zone_status_to_msg(stamp_ns: int, frame_id: str, body_id: str, reading: ZoneReading,
                       confidence: float) -> ZoneStatus:
    """Build a ZoneStatus message of one body's zone reading."""
    joint = skeleton.JOINT_NAMES[reading.entry_joint] if reading.entry_joint >= 0 else ''
    return ZoneStatus(header=_header(stamp_ns, frame_id), body_id=body_id,
                      entering=reading.entering, time_to_entry_s=reading.time_to_entry_s,
                      entry_joint=joint, min_distance_m=reading.min_distance_m,
                      min_distance_time_s=reading.min_distance_time_s,
                      confidence=float(confidence))


def zone_status_from_msg(msg: ZoneStatus) -> Tuple[int, str, ZoneReading]:
    """Return (stamp_ns, body_id, reading) of a ZoneStatus message."""
    names = skeleton.JOINT_NAMES
    joint = names.index(msg.entry_joint) if msg.entry_joint in names else -1
    return time_to_ns(msg.header.stamp), msg.body_id, ZoneReading(
        bool(msg.entering), float(msg.time_to_entry_s), joint, float(msg.min_distance_m),
        float(msg.min_distance_time_s))


ZONE_RGBA_CLEAR = (0.2, 0.7, 0.2, 0.3)
ZONE_RGBA_ENTERING = (0.9, 0.1, 0.1, 0.5)


def zone_markers(stamp_ns: int, frame_id: str, zone: ZoneConfig, entering: bool,
                 entries_m: Mapping[str, np.ndarray], lifetime_ns: int = 0) -> MarkerArray:
    """
    Build the zone's marker (red while a body is entering, else green) and each entry point.

    entries_m: body id -> (3,) the entering joint's forecast position at its
    entry; one sphere each (namespace motionte/zone, ids 1..).
    """
    header = _header(stamp_ns, frame_id)
    shape = Marker.CUBE if zone.shape == 'box' else Marker.CYLINDER
    zone_marker = Marker(header=header, ns='motionte/zone', id=0, type=shape,
                         action=Marker.ADD, lifetime=ns_to_duration(lifetime_ns))
    zone_marker.pose.position = Point(x=float(zone.center_m[0]), y=float(zone.center_m[1]),
                                      z=float(zone.center_m[2]))
    zone_marker.pose.orientation.w = 1.0
    if zone.shape == 'box':
        size = zone.size_m
    else:
        size = (2 * zone.radius_m, 2 * zone.radius_m, zone.size_m[2])
    zone_marker.scale.x, zone_marker.scale.y, zone_marker.scale.z = map(float, size)
    rgba = ZONE_RGBA_ENTERING if entering else ZONE_RGBA_CLEAR
    zone_marker.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    markers = [zone_marker]
    for i, (_, point) in enumerate(sorted(entries_m.items())):
        sphere = Marker(header=header, ns='motionte/zone', id=i + 1, type=Marker.SPHERE,
                        action=Marker.ADD, lifetime=ns_to_duration(lifetime_ns))
        sphere.pose.position = Point(x=float(point[0]), y=float(point[1]), z=float(point[2]))
        sphere.pose.orientation.w = 1.0
        sphere.scale.x = sphere.scale.y = sphere.scale.z = 0.1
        sphere.color = ColorRGBA(r=1.0, g=0.0, b=0.0, a=0.9)
        markers.append(sphere)
    return MarkerArray(markers=markers)
