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
Kinect v2 body-tracker recordings: the LabanotationSuite CSV and NTU RGB+D `.skeleton`.

Both hold the 25 Kinect v2 JointType joints in the camera frame, metres:
x to the sensor's left, y up, z the way the sensor faces.  That is a
right-handed frame with the CMU axes, so the reader's transform to the
standard Z-up frame is p_std = Q @ p_cam with Q = Q_CAMERA_TO_STANDARD (X =
depth away from the sensor, Y = the sensor's left, Z = up): a person facing
the sensor faces -X.  The sensor is taken to be level (a tilted sensor's
tilt stays in the data).  The joints reach the standard body through the
`kinect_v2` tracker preset (online/trackers.py, SpineBase is the pelvis);
positions are the tracker's own, not retargeted to standard bone lengths,
because that is what the predictor sees live.

Tracking state per joint: 2 (tracked) -> confidence 1, 1 (inferred) ->
INFERRED_CONFIDENCE, 0 (not tracked) -> 0, a missing joint.  A standard
joint averaged from several Kinect joints takes the lowest of their
confidences.  Frames where the body is absent (NTU: not in that frame's
body list; CSV: a RelativeTime step of two or more periods) are gaps: every
joint has confidence 0.  Missing positions are interpolated in time from
the joint's nearest observed frames (held at the ends), so positions stay
finite; the replay does not publish a frame whose joints are all missing.
"""

from pathlib import Path
from typing import Dict, List, Optional, Tuple

from motionte_ros.body import kinematics
from motionte_ros.body import skeleton
from motionte_ros.data import labels
from motionte_ros.data.recording import MotionFileError, Recording
from motionte_ros.online import trackers
import numpy as np

NUM_KINECT_JOINTS = 25
KINECT_JOINT_NAMES = trackers.TRACKER_JOINT_NAMES['kinect_v2']
# Camera (x sensor's left, y up, z forward) -> standard (X forward, Y left, Z up).
Q_CAMERA_TO_STANDARD = np.array([[0.0, 0.0, 1.0],
                                 [1.0, 0.0, 0.0],
                                 [0.0, 1.0, 0.0]])
Q_CAMERA_TO_STANDARD.setflags(write=False)
INFERRED_CONFIDENCE = 0.5   # confidence of a joint the tracker only inferred (state 1)
STATE_CONFIDENCE = np.array([0.0, INFERRED_CONFIDENCE, 1.0], dtype=np.float32)
TICKS_PER_S = 10_000_000    # Kinect RelativeTime: 100 ns ticks
NTU_FPS = 30.0
CSV_VALUES_PER_FRAME = 1 + NUM_KINECT_JOINTS * 4   # RelativeTime, then x y z state
NTU_BODY_VALUES = 10
NTU_JOINT_VALUES = 12


def standard_from_kinect(positions_cam_m: np.ndarray, states: np.ndarray
                         ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Map Kinect camera-frame joints onto the standard body.

    positions_cam_m (F, 25, 3) and states (F, 25) in {0, 1, 2} give standard
    positions (F, 24, 3) in the Z-up frame, missing ones filled in time, and
    confidences (F, 24) float32 (0 = missing).
    """
    compiled = trackers.compile_mapping(trackers.mapping_for('kinect_v2'), KINECT_JOINT_NAMES)
    kinect_conf = STATE_CONFIDENCE[np.clip(states, 0, 2).astype(int)]          # (F, 25)
    clean = np.where((kinect_conf > 0)[..., None], positions_cam_m, 0.0)
    mapped = np.einsum('jn,fnc->fjc', compiled.weights, clean)                # (F, 24, 3)
    masked = np.where(compiled.uses[None], kinect_conf[:, None, :], np.inf)    # (F, 24, 25)
    confidence = masked.min(axis=2).astype(np.float32)                         # (F, 24)
    positions = kinematics.change_frame(Q_CAMERA_TO_STANDARD, mapped)
    return _fill_missing(positions, confidence), confidence


def _fill_missing(positions_m: np.ndarray, confidence: np.ndarray) -> np.ndarray:
    """Interpolate each joint's missing frames from its observed ones; rest pose if never."""
    out = positions_m.copy()
    frames = np.arange(positions_m.shape[0])
    seen = confidence > 0
    rest = skeleton.rest_pose_m()
    for j in range(skeleton.NUM_JOINTS):
        if seen[:, j].all():
            continue
        if seen[:, j].any():
            for c in range(3):
                out[:, j, c] = np.interp(frames, frames[seen[:, j]],
                                         positions_m[seen[:, j], j, c])
        else:
            out[:, j] = out[:, 0] + rest[j]
    return out


def _recording(path: Path, positions_cam_m, states, fps: float, fps_source: str,
               name: str, subject: str, action: str, description: str) -> Recording:
    positions, confidence = standard_from_kinect(positions_cam_m, states)
    pelvis_seen = np.flatnonzero(confidence[:, 0] > 0)
    if pelvis_seen.size == 0:
        raise MotionFileError(path, None, 'no frame has a tracked SpineBase (the pelvis)')
    first, last = int(pelvis_seen[0]), int(pelvis_seen[-1]) + 1
    return Recording(name=name, positions_m=positions[first:last], fps=float(fps),
                     subject=subject, action=action, source=str(path),
                     description=description, fps_source=fps_source,
                     confidence=confidence[first:last])


def read_kinect_csv(path, fps: Optional[float] = None) -> Recording:
    """
    Read a LabanotationSuite Kinect v2 CSV (one frame a line: RelativeTime, 25 x y z state).

    Frames are placed on a regular grid at the mean single-frame RelativeTime
    step (or `fps` if given); a step of two periods or more leaves gap frames.
    """
    path = Path(path)
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read Kinect CSV ({e})')
    rows = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        parts = line.strip().rstrip(',').split(',')
        if len(parts) != CSV_VALUES_PER_FRAME:
            raise MotionFileError(path, number, f'{len(parts)} values; expected '
                                                f'{CSV_VALUES_PER_FRAME} (RelativeTime, then '
                                                f'x, y, z, state of 25 joints)')
        try:
            row = np.array([float(p) for p in parts])
        except ValueError:
            raise MotionFileError(path, number, 'expected numbers')
        if not np.all(np.isfinite(row)) or not np.all(np.isin(row[4::4], (0, 1, 2))):
            raise MotionFileError(path, number, 'expected finite values and states 0, 1 or 2')
        rows.append(row)
    if len(rows) < 2:
        raise MotionFileError(path, None, f'{len(rows)} frames; expected at least 2')
    data = np.stack(rows)
    ticks = data[:, 0]
    steps = np.diff(ticks)
    if not np.all(steps > 0):
        bad = int(np.flatnonzero(steps <= 0)[0]) + 2
        raise MotionFileError(path, bad, 'RelativeTime does not increase')
    if fps is None:
        # Kinect v2 steps alternate about 33.0, 33.0 and 34.1 ms: the mean of the
        # single-frame steps (within half a median step of it) is the frame period.
        median = float(np.median(steps))
        period_ticks = float(np.mean(steps[np.abs(steps - median) < 0.5 * median]))
        fps = TICKS_PER_S / period_ticks
        fps_source = f'the RelativeTime column (mean step {period_ticks / 1e4:.2f} ms)'
    else:
        period_ticks = TICKS_PER_S / fps
        fps_source = 'given'
    slots = np.round((ticks - ticks[0]) / period_ticks).astype(int)
    slots = np.maximum.accumulate(np.maximum(slots, 0))
    num_frames = int(slots[-1]) + 1
    joints = data[:, 1:].reshape(-1, NUM_KINECT_JOINTS, 4)
    positions = np.zeros((num_frames, NUM_KINECT_JOINTS, 3))
    states = np.zeros((num_frames, NUM_KINECT_JOINTS), dtype=int)
    positions[slots] = joints[:, :, :3]    # a later frame in the same slot wins
    states[slots] = joints[:, :, 3].astype(int)
    gaps = num_frames - len(np.unique(slots))
    return _recording(path, positions, states, fps, fps_source, name=f'kinect_v2/{path.stem}',
                      subject='kinect_v2', action=labels.OTHER,
                      description=f'Kinect v2 CSV, {len(rows)} frames, {gaps} gap frames')


class _Lines:
    """Numbered non-empty lines of a text file, for errors that name the line."""

    def __init__(self, path: Path, lines: List[str]):
        self.path = path
        self._lines = [(n, t.split()) for n, t in enumerate(lines, start=1) if t.strip()]
        self._pos = 0

    def take(self, count: int, what: str) -> Tuple[int, List[float]]:
        if self._pos >= len(self._lines):
            raise MotionFileError(self.path, self._lines[-1][0] if self._lines else 1,
                                  f'file ends early; expected {what}')
        number, parts = self._lines[self._pos]
        self._pos += 1
        if len(parts) != count:
            raise MotionFileError(self.path, number, f'{len(parts)} values; expected {what}')
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise MotionFileError(self.path, number, f'expected numbers ({what})')
        if not all(np.isfinite(values)):
            raise MotionFileError(self.path, number, f'non-finite value ({what})')
        return number, values

    def take_count(self, what: str, low: int, high: int) -> int:
        number, (value,) = self.take(1, what)
        if not (value == int(value) and low <= value <= high):
            raise MotionFileError(self.path, number, f'{what} {value:g}; expected an integer '
                                                     f'from {low} to {high}')
        return int(value)

    @property
    def rest(self) -> int:
        return len(self._lines) - self._pos


def read_ntu_bodies(path) -> Tuple[int, Dict[str, Tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """
    Parse an NTU RGB+D `.skeleton` file into its bodies, tracked by bodyID.

    Returns the frame count and, per bodyID in order of appearance, the
    frames it is in (K,), its camera positions (K, 25, 3) and states (K, 25).
    """
    path = Path(path)
    try:
        lines = _Lines(path, path.read_text(errors='replace').splitlines())
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read NTU skeleton file ({e})')
    num_frames = lines.take_count('the frame count', 1, 10 ** 7)
    bodies: Dict[str, List[Tuple[int, np.ndarray, np.ndarray]]] = {}
    for frame in range(num_frames):
        count = lines.take_count(f'the body count of frame {frame + 1}', 0, 64)
        for _ in range(count):
            number, _values = lines.take(NTU_BODY_VALUES, f'{NTU_BODY_VALUES} body values '
                                                          f'(bodyID first)')
            body_id = lines._lines[lines._pos - 1][1][0]
            joints = lines.take_count('the joint count', NUM_KINECT_JOINTS,
                                      NUM_KINECT_JOINTS)
            rows = np.array([lines.take(NTU_JOINT_VALUES, f'{NTU_JOINT_VALUES} joint values '
                                                          f'(x y z depthX depthY colorX colorY '
                                                          f'orientW-Z trackingState)')[1]
                             for _ in range(joints)])
            if not np.all(np.isin(rows[:, 11], (0, 1, 2))):
                raise MotionFileError(path, number, f'body {body_id}: tracking state must be '
                                                    f'0, 1 or 2')
            if body_id in bodies and bodies[body_id][-1][0] == frame:
                raise MotionFileError(path, number, f'body {body_id} twice in frame '
                                                    f'{frame + 1}')
            bodies.setdefault(body_id, []).append((frame, rows[:, :3], rows[:, 11].astype(int)))
    if lines.rest:
        raise MotionFileError(path, None, f'{lines.rest} lines after the {num_frames} frames '
                                          f'the header announces')
    return num_frames, {b: (np.array([f for f, _, _ in v]), np.stack([p for _, p, _ in v]),
                            np.stack([s for _, _, s in v])) for b, v in bodies.items()}


def read_ntu_skeleton(path, fps: Optional[float] = None, body_id: str = '') -> Recording:
    """
    Read one body of an NTU RGB+D `.skeleton` file (Kinect v2, 30 Hz) onto the standard body.

    `body_id` picks the body by its bodyID; '' takes the body seen in the
    most frames.  Frames without it are gaps (confidence 0).
    """
    path = Path(path)
    num_frames, bodies = read_ntu_bodies(path)
    if not bodies:
        raise MotionFileError(path, None, f'no body in any of the {num_frames} frames')
    if body_id:
        if body_id not in bodies:
            raise MotionFileError(path, None, f'no body {body_id!r}; bodies: {list(bodies)}')
    else:
        body_id = max(bodies, key=lambda b: len(bodies[b][0]))
    frames, body_positions, body_states = bodies[body_id]
    positions = np.zeros((num_frames, NUM_KINECT_JOINTS, 3))
    states = np.zeros((num_frames, NUM_KINECT_JOINTS), dtype=int)
    positions[frames] = body_positions
    states[frames] = body_states
    fps_source = 'given' if fps is not None else 'the NTU RGB+D rate (30 Hz)'
    others = [b for b in bodies if b != body_id]
    # NTU names: SsssCcccPpppRrrrAaaa; the performer is the subject.
    stem = path.stem
    subject = stem[stem.index('P') + 1:stem.index('P') + 4] \
        if len(stem) >= 20 and stem[0] == 'S' and 'P' in stem else stem
    return _recording(path, positions, states, NTU_FPS if fps is None else fps, fps_source,
                      name=f'ntu/{stem}' + (f'/{body_id}' if others else ''),
                      subject=subject, action=labels.OTHER,
                      description=f'NTU RGB+D skeleton, body {body_id} in {len(frames)} of '
                                  f'{num_frames} frames' +
                                  (f'; other bodies {others}' if others else ''))
