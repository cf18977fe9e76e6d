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
The replay schedule: which frame of which body is due when, and its stamp.

Pure and ROS-free; the replay node only asks `ReplaySchedule.due(elapsed_ns)`
on a timer and publishes what it gets.  Times are integer nanoseconds.

Playback time tau of a frame (recording nanoseconds since the replay began)
is `loop * (period + gap) + t - start_offset`, where t is the frame's time in
its recording; a frame is due once `elapsed_wall * rate_scale >= tau`, and
its stamp is `stamp_origin + tau`.  So stamps advance with the recording's
own times at any rate scale, and each loop wrap adds `loop_gap_s` of
silence: the predictor sees a jump in time (and resets its buffer) instead
of a teleporting body.
"""

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

from motionte_ros.body import skeleton
from motionte_ros.data.preprocess import resample
from motionte_ros.data.recording import Recording
import numpy as np

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class SkeletonSample:
    """One observed body at one instant: what a Skeleton message carries."""

    stamp_ns: int
    frame_id: str
    body_id: str
    joint_names: Tuple[str, ...]
    positions_m: np.ndarray            # (J, 3) float64
    confidence: Optional[np.ndarray]   # (J,) float32, or None (every joint valid)


@dataclass(frozen=True)
class ReplaySettings:
    """How a set of sources is played."""

    rate_scale: float = 1.0        # playback speed; 2.0 plays twice as fast as recorded
    loop: bool = False             # start each source again when it ends
    start_offset_s: float = 0.0    # recording time of the first played frame
    loop_gap_s: float = 1.0        # silence (and stamp jump) between two passes of a loop
    keep_recorded_stamps: bool = False  # stamps from the source (bags) instead of from now

    def __post_init__(self):
        """Reject settings that cannot be played."""
        if not self.rate_scale > 0:
            raise ValueError(f'rate_scale must be > 0, got {self.rate_scale}')
        if self.start_offset_s < 0 or self.loop_gap_s < 0:
            raise ValueError(f'start_offset_s ({self.start_offset_s}) and loop_gap_s '
                             f'({self.loop_gap_s}) must be >= 0')


@dataclass(frozen=True)
class ReplaySource:
    """One body's frames: positions at increasing times, played as one stream."""

    body_id: str
    frame_id: str
    joint_names: Tuple[str, ...]
    times_ns: np.ndarray               # (F,) int64, strictly increasing, times_ns[0] == 0
    positions_m: np.ndarray            # (F, J, 3) float64
    period_ns: int                     # length of one pass: frame 0 to frame 0 of the next
    origin_ns: int = 0                 # recorded stamp of time 0 (bags), else 0
    confidence: Optional[np.ndarray] = None  # (F, J) float32, or None

    def __post_init__(self):
        """Check that times and positions agree."""
        f = self.positions_m.shape[0]
        if not (self.positions_m.shape == (f, len(self.joint_names), 3)):
            raise ValueError(f'expected (F, {len(self.joint_names)}, 3) positions, got '
                             f'{self.positions_m.shape}')
        if not (self.times_ns.shape == (f,) and f >= 1):
            raise ValueError(f'expected one time per frame, got {self.times_ns.shape} for {f} '
                             f'frames')
        if not (self.times_ns[0] == 0 and np.all(np.diff(self.times_ns) > 0)):
            raise ValueError('times must start at 0 and increase strictly')
        if not (self.period_ns > self.times_ns[-1]):
            raise ValueError(f'period {self.period_ns} ns must exceed the last frame time '
                             f'{self.times_ns[-1]}')
        if not (self.confidence is None or self.confidence.shape == (f, len(self.joint_names))):
            raise ValueError('confidence must have one value per frame and joint')


def source_from_recording(recording: Recording, body_id: str, frame_id: str,
                          offset_m: Sequence[float] = (0.0, 0.0, 0.0),
                          publish_fps: float = 0.0) -> ReplaySource:
    """
    Make a source from a recording, moved by `offset_m` (3,), resampled if publish_fps > 0.

    A tracker recording's per-joint confidence travels with its frames (the
    nearest recorded frame's, when resampled); a frame whose joints are all
    missing (a gap: the tracker lost the body) is not played, so the stream
    has a hole in time there as a live tracker's would.
    """
    fps = float(publish_fps) if publish_fps > 0 else recording.fps
    positions = recording.positions_m
    confidence = recording.confidence
    if fps != recording.fps:
        positions = resample(positions, recording.fps, fps)
        if confidence is not None:
            nearest = np.round(np.arange(positions.shape[0]) * recording.fps / fps)
            confidence = confidence[np.minimum(nearest.astype(int), len(confidence) - 1)]
    offset = np.asarray(offset_m, dtype=np.float64)
    if not (offset.shape == (3,)):
        raise ValueError(f'offset_m must be (x, y, z), got {offset.shape}')
    num_frames = positions.shape[0]
    times = np.round(np.arange(num_frames) * (NS_PER_S / fps)).astype(np.int64)
    period_ns = int(round(num_frames * NS_PER_S / fps))
    if confidence is not None:
        played = np.flatnonzero((confidence > 0).any(axis=1))
        if played.size == 0:
            raise ValueError(f'{recording.source}: every joint of every frame is missing')
        times, positions, confidence = times[played], positions[played], confidence[played]
        period_ns -= int(times[0])
        times = times - times[0]
        confidence = confidence.astype(np.float32)
    return ReplaySource(body_id=body_id, frame_id=frame_id, joint_names=skeleton.JOINT_NAMES,
                        times_ns=times, positions_m=positions + offset,
                        period_ns=period_ns, confidence=confidence)


def sources_from_samples(samples: Sequence[SkeletonSample],
                         offset_m: Sequence[float] = (0.0, 0.0, 0.0)) -> List[ReplaySource]:
    """Group recorded samples (e.g. a bag) into one source per body, in order of appearance."""
    if not samples:
        raise ValueError('no skeleton samples to replay')
    offset = np.asarray(offset_m, dtype=np.float64)
    by_body: Dict[str, List[SkeletonSample]] = {}
    for sample in samples:
        by_body.setdefault(sample.body_id, []).append(sample)
    sources = []
    for body_id, body in by_body.items():
        body = sorted(body, key=lambda s: s.stamp_ns)
        first = body[0]
        if any(s.joint_names != first.joint_names for s in body):
            raise ValueError(f'body {body_id!r}: joint names change within the recording')
        stamps = np.array([s.stamp_ns for s in body], dtype=np.int64)
        if np.any(np.diff(stamps) <= 0):
            raise ValueError(f'body {body_id!r}: two samples share a stamp')
        step = int(np.median(np.diff(stamps))) if len(body) > 1 else NS_PER_S // 60
        has_confidence = [s.confidence is not None for s in body]
        confidence = None
        if any(has_confidence):
            confidence = np.stack([s.confidence if s.confidence is not None
                                   else np.ones(len(first.joint_names), np.float32)
                                   for s in body]).astype(np.float32)
        sources.append(ReplaySource(
            body_id=body_id, frame_id=first.frame_id, joint_names=first.joint_names,
            times_ns=stamps - stamps[0],
            positions_m=np.stack([s.positions_m for s in body]) + offset,  # (F, J, 3)
            period_ns=int(stamps[-1] - stamps[0]) + step, origin_ns=int(stamps[0]),
            confidence=confidence))
    return sources


class ReplaySchedule:
    """Cursor over several sources: returns the frames due at a given elapsed wall time."""

    def __init__(self, sources: Sequence[ReplaySource], settings: ReplaySettings,
                 start_stamp_ns: int = 0):
        """Start every source at `settings.start_offset_s`; stamps begin at `start_stamp_ns`."""
        if not sources:
            raise ValueError('nothing to replay')
        self._sources = list(sources)
        self._settings = settings
        offset_ns = int(round(settings.start_offset_s * NS_PER_S))
        self._offset_ns = offset_ns
        self._gap_ns = int(round(settings.loop_gap_s * NS_PER_S))
        self._cursor = []   # per source: [loop, frame index]
        for source in self._sources:
            first = int(np.searchsorted(source.times_ns, offset_ns, side='left'))
            if first >= len(source.times_ns):
                raise ValueError(f'start offset {settings.start_offset_s} s is past the end of '
                                 f'body {source.body_id!r} '
                                 f'({source.times_ns[-1] / NS_PER_S:.3f} s)')
            self._cursor.append([0, first])
        if settings.keep_recorded_stamps:
            self._stamp_origin = [s.origin_ns + offset_ns for s in self._sources]
        else:
            self._stamp_origin = [int(start_stamp_ns)] * len(self._sources)

    @property
    def sources(self) -> Tuple[ReplaySource, ...]:
        """Return the sources in play order."""
        return tuple(self._sources)

    def loops(self, index: int) -> int:
        """Return how many times source `index` has wrapped."""
        return self._cursor[index][0]

    @property
    def finished(self) -> bool:
        """Return True when no source has a frame left (never while looping)."""
        return all(frame >= len(source.times_ns)
                   for source, (_, frame) in zip(self._sources, self._cursor))

    def _playback_ns(self, index: int) -> Optional[int]:
        loop, frame = self._cursor[index]
        source = self._sources[index]
        if frame >= len(source.times_ns):
            return None
        return loop * (source.period_ns + self._gap_ns) + int(source.times_ns[frame]) \
            - self._offset_ns

    def next_due_ns(self) -> Optional[int]:
        """Return the elapsed wall time (ns) at which the next frame is due, or None."""
        taus = [t for t in (self._playback_ns(i) for i in range(len(self._sources)))
                if t is not None]
        if not taus:
            return None
        return int(np.ceil(min(taus) / self._settings.rate_scale))

    def due(self, elapsed_ns: int) -> List[SkeletonSample]:
        """Return the frames due by `elapsed_ns` of wall time since the start, oldest first."""
        limit = elapsed_ns * self._settings.rate_scale
        out = []   # (tau, source index, sample)
        for index, source in enumerate(self._sources):
            while True:
                tau = self._playback_ns(index)
                if tau is None or tau > limit:
                    break
                loop, frame = self._cursor[index]
                confidence = None if source.confidence is None else source.confidence[frame]
                out.append((tau, index, SkeletonSample(
                    stamp_ns=self._stamp_origin[index] + tau, frame_id=source.frame_id,
                    body_id=source.body_id, joint_names=source.joint_names,
                    positions_m=source.positions_m[frame], confidence=confidence)))
                frame += 1
                if frame >= len(source.times_ns) and self._settings.loop:
                    loop, frame = loop + 1, 0
                self._cursor[index] = [loop, frame]
        out.sort(key=lambda item: (item[0], item[1]))
        return [sample for _, _, sample in out]
