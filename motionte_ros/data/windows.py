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
Input/target window pairs: Δt input frames followed by the next Δt frames.

A WindowSet stores only (recording, start) indices into one concatenated
frame array (which may be a read-only memmap of the dataset cache); the
windows are gathered on demand, so a batch costs only its own memory.

The frames are root-relative (the dataset removes the pelvis per frame); a
WindowSet made with `roots_m` (T, 3), the pelvis positions removed, and
`mean_poses_m` (R, J, 3), each recording's mean pose removed, also gives
each window's pelvis trajectory (`gather_roots`) and mean pose
(`gather_mean_poses`), for global error.  Windows whose targets are cut
from other frames (`target_frames`: a degraded input, the clean truth) can
have their own target roots (`target_roots_m`, default `roots_m`).
"""

import copy
from typing import Optional, Sequence, Tuple

import numpy as np


def window_starts(num_frames: int, input_frames: int, output_frames: int,
                  stride_frames: int) -> np.ndarray:
    """Return the start frames (N,) of every full window pair in a recording, 0, stride, ..."""
    if not (input_frames > 0 and output_frames >= 0 and stride_frames > 0):
        raise ValueError(f'bad window sizes: input {input_frames}, output {output_frames}, '
                         f'stride {stride_frames}')
    last = num_frames - input_frames - output_frames
    if last < 0:
        return np.zeros(0, dtype=np.int64)
    return np.arange(0, last + 1, stride_frames, dtype=np.int64)


class WindowSet:
    """Window pairs cut from a concatenated (T, J, 3) frame array by index."""

    def __init__(self, frames: np.ndarray, recording_offsets: np.ndarray,
                 recording_index: np.ndarray, start_frame: np.ndarray, labels: np.ndarray,
                 input_frames: int, output_frames: int,
                 recording_lengths: Optional[np.ndarray] = None,
                 target_frames: Optional[np.ndarray] = None,
                 roots_m: Optional[np.ndarray] = None,
                 mean_poses_m: Optional[np.ndarray] = None,
                 target_roots_m: Optional[np.ndarray] = None):
        """
        Wrap indices; `recording_offsets[r]` is the first frame of recording r in `frames`.

        `target_frames` (same shape as `frames`) is where targets are cut
        from, when they differ from what the model observes (a degraded
        input, the clean truth); default `frames`.  `target_roots_m` (T, 3)
        is likewise the pelvis of the target frames, default `roots_m`.
        """
        n = len(recording_index)
        if not (frames.ndim == 3):
            raise ValueError(f'expected (T, J, 3) frames, got {frames.shape}')
        if not (len(start_frame) == n and len(labels) == n):
            raise ValueError(f'{n} recording indices, {len(start_frame)} starts, {len(labels)} '
                             f'labels')
        self.frames = frames                      # (T, J, 3)
        self.target_frames = frames if target_frames is None else target_frames
        if not (self.target_frames.shape == frames.shape):
            raise ValueError(f'target frames {self.target_frames.shape} do not match frames '
                             f'{frames.shape}')
        self.recording_offsets = np.asarray(recording_offsets, dtype=np.int64)  # (R,)
        self.recording_index = np.asarray(recording_index, dtype=np.int64)      # (N,)
        self.start_frame = np.asarray(start_frame, dtype=np.int64)              # (N,)
        self.labels = np.asarray(labels, dtype=np.int64)                        # (N,)
        self.input_frames = int(input_frames)
        self.output_frames = int(output_frames)
        # (R,) frames of each recording; needed only by gather_time_warped.
        self.recording_lengths = (None if recording_lengths is None
                                  else np.asarray(recording_lengths, dtype=np.int64))
        if roots_m is not None and len(roots_m) != len(frames):
            raise ValueError(f'{len(roots_m)} root positions for {len(frames)} frames')
        self.roots_m = roots_m                    # (T, 3) pelvis positions, or None
        if target_roots_m is not None and roots_m is None:
            raise ValueError('target_roots_m needs roots_m (the observed pelvis)')
        if target_roots_m is not None and len(target_roots_m) != len(frames):
            raise ValueError(f'{len(target_roots_m)} target root positions for {len(frames)} '
                             f'frames')
        # (T, 3) pelvis of the target frames, or None.
        self.target_roots_m = roots_m if target_roots_m is None else target_roots_m
        self.mean_poses_m = mean_poses_m          # (R, J, 3) recording mean poses, or None
        self._inputs: Optional[np.ndarray] = None
        self._targets: Optional[np.ndarray] = None

    def __len__(self) -> int:
        """Return the number of window pairs."""
        return int(self.recording_index.size)

    def subset(self, keep: np.ndarray) -> 'WindowSet':
        """Return the windows `keep` selects (a boolean mask or indices), on the same frames."""
        kept = copy.copy(self)
        kept.recording_index = self.recording_index[keep]
        kept.start_frame = self.start_frame[keep]
        kept.labels = self.labels[keep]
        kept._inputs = kept._targets = None
        return kept

    def _gather(self, indices, offset: int, length: int, source=None) -> np.ndarray:
        source = self.frames if source is None else source
        first = self.recording_offsets[self.recording_index[indices]] + self.start_frame[indices]
        frame_index = first[:, None] + offset + np.arange(length)  # (B, length)
        return np.asarray(source[frame_index.reshape(-1)], dtype=np.float32).reshape(
            (len(first), length) + self.frames.shape[1:])

    def gather(self, indices: Sequence[int]) -> Tuple[np.ndarray, np.ndarray]:
        """Return (inputs (B, input_frames, J, 3), targets (B, output_frames, J, 3)) float32."""
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        return (self._gather(indices, 0, self.input_frames),
                self._gather(indices, self.input_frames, self.output_frames,
                             self.target_frames))

    @property
    def has_roots(self) -> bool:
        """Return whether the windows carry their pelvis trajectory and mean poses."""
        return self.roots_m is not None and self.mean_poses_m is not None

    def gather_roots(self, indices: Sequence[int]) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the pelvis positions (B, input_frames, 3), (B, output_frames, 3) float64.

        The input part is the observed pelvis (`roots_m`), the output part
        the target frames' (`target_roots_m`).
        """
        if not self.has_roots:
            raise ValueError('these windows carry no root trajectory (made without roots_m)')
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        first = self.recording_offsets[self.recording_index[indices]] + self.start_frame[indices]

        def cut(source, offset: int, length: int) -> np.ndarray:
            rows = (first[:, None] + offset + np.arange(length)).reshape(-1)
            return np.asarray(source[rows], dtype=np.float64).reshape(len(first), length, 3)
        return (cut(self.roots_m, 0, self.input_frames),
                cut(self.target_roots_m, self.input_frames, self.output_frames))

    def gather_mean_poses(self, indices: Sequence[int]) -> np.ndarray:
        """Return each window's recording mean pose (B, J, 3), removed from its frames."""
        if not self.has_roots:
            raise ValueError('these windows carry no mean poses (made without mean_poses_m)')
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        return np.asarray(self.mean_poses_m, dtype=np.float64)[self.recording_index[indices]]

    def gather_time_warped(self, indices: Sequence[int], speeds: np.ndarray
                           ) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return window pairs like gather(), each played `speeds[i]` times as fast.

        Window i's frames are sampled every speeds[i] source frames from its
        start, linearly interpolated (preprocess.interpolation_weights); a
        speed that would run past the end of the recording is lowered to fit.
        Speed 1 is gather() exactly.
        """
        from motionte_ros.data.preprocess import interpolation_weights
        assert self.recording_lengths is not None, 'time warping needs recording_lengths'
        assert self.target_frames is self.frames, 'time warping needs one frame array'
        assert self.target_roots_m is self.roots_m, 'time warping needs one root array'
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        length = self.input_frames + self.output_frames
        rec = self.recording_index[indices]
        start = self.start_frame[indices]
        room = (self.recording_lengths[rec] - 1 - start) / max(1, length - 1)
        speed = np.clip(np.asarray(speeds, dtype=np.float64).reshape(-1), 1e-3, room)
        first = self.recording_offsets[rec] + start
        query = first[:, None] + speed[:, None] * np.arange(length)  # (B, length) frames
        left, right, weight = interpolation_weights(
            np.arange(self.frames.shape[0], dtype=np.float64), query.reshape(-1))
        w = weight.astype(np.float32)[:, None, None]
        pairs = ((1.0 - w) * np.asarray(self.frames[left], dtype=np.float32)
                 + w * np.asarray(self.frames[right], dtype=np.float32)).reshape(
            (len(indices), length) + self.frames.shape[1:])
        return pairs[:, :self.input_frames], pairs[:, self.input_frames:]

    @property
    def inputs(self) -> np.ndarray:
        """All input windows, (N, input_frames, J, 3) float32 (built once, on first use)."""
        if self._inputs is None:
            self._inputs = self._gather(np.arange(len(self)), 0, self.input_frames)
        return self._inputs

    @property
    def targets(self) -> np.ndarray:
        """All target windows, (N, output_frames, J, 3) float32 (built once, on first use)."""
        if self._targets is None:
            self._targets = self._gather(np.arange(len(self)), self.input_frames,
                                         self.output_frames, self.target_frames)
        return self._targets


def make_window_set(frames: np.ndarray, recording_offsets: Sequence[int],
                    recording_lengths: Sequence[int], recording_labels: Sequence[int],
                    selected: Sequence[int], input_frames: int, output_frames: int,
                    stride_frames: int, target_frames: Optional[np.ndarray] = None,
                    roots_m: Optional[np.ndarray] = None,
                    mean_poses_m: Optional[np.ndarray] = None,
                    target_roots_m: Optional[np.ndarray] = None) -> WindowSet:
    """Cut every full window pair with the given stride from the selected recordings."""
    index, starts, labels = [], [], []
    for r in selected:
        s = window_starts(int(recording_lengths[r]), input_frames, output_frames,
                          stride_frames)
        index.append(np.full(s.size, r, dtype=np.int64))
        starts.append(s)
        labels.append(np.full(s.size, recording_labels[r], dtype=np.int64))
    cat = (lambda parts: np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64))
    return WindowSet(frames, np.asarray(recording_offsets), cat(index), cat(starts),
                     cat(labels), input_frames, output_frames,
                     recording_lengths=np.asarray(recording_lengths), target_frames=target_frames,
                     roots_m=roots_m, mean_poses_m=mean_poses_m,
                     target_roots_m=target_roots_m)
