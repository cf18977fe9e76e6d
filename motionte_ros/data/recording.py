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

"""A recording on the standard body: what every reader returns."""

from dataclasses import dataclass
from typing import Optional

from motionte_ros.body import skeleton
import numpy as np


class MotionFileError(ValueError):
    """A motion file that cannot be read: names the file, the line and what was expected."""

    def __init__(self, path, line, expected: str):
        where = f'{path}:{line}' if line is not None else f'{path}'
        super().__init__(f'{where}: {expected}')
        self.path = path
        self.line = line


class MissingOptionError(MotionFileError):
    """
    A file that cannot be read without something only the user knows.

    `option` is the reader's keyword ('fps', 'asf_path'); a command or node
    re-raises with its own name for it (`with_option_name`), so the message
    names what the user can pass there (--fps, parameter fps, ...).
    """

    def __init__(self, path, option: str, reason: str):
        super().__init__(path, None, f'{reason}; pass {option}=')
        self.option = option
        self.reason = reason

    def with_option_name(self, name: str) -> MotionFileError:
        """Return the same error asking for `name` (e.g. '--fps') instead of the keyword."""
        return MotionFileError(self.path, None, f'{self.reason}; pass {name}')


@dataclass(frozen=True)
class Recording:
    """One trial retargeted onto the standard body, in its source's frame rate."""

    name: str                # e.g. 'cmu/07_03' — unique within a dataset
    positions_m: np.ndarray  # (F, 24, 3) metres, Z up, root translation included
    fps: float               # frames per second of `positions_m`
    subject: str             # performer id; splits never put one subject in two splits
    action: str              # class name from the package's class list ('' if unknown)
    source: str              # path of the file it was read from
    description: str = ''    # free text from the source (e.g. the CMU trial description)
    fps_source: str = ''     # where `fps` came from, e.g. 'the CMU index', 'the BVH header'
    notes: str = ''          # what the reader left out, e.g. the BVH joints it did not place
    # Per-joint confidence (F, 24) float32 in [0, 1] from a tracker, or None (every joint
    # observed, as in motion capture).  0 is a joint the tracker did not see in that
    # frame: its position is filled in (interpolated in time) so it stays finite, and
    # the replay publishes the 0 so the predictor treats it as missing.
    confidence: Optional[np.ndarray] = None

    def __post_init__(self):
        """Check the shape and values once, where the recording is made."""
        p = self.positions_m
        if p.ndim != 3 or p.shape[1:] != (skeleton.NUM_JOINTS, 3):
            raise ValueError(f'{self.source}: expected (F, {skeleton.NUM_JOINTS}, 3) '
                             f'positions, got {p.shape}')
        if not np.all(np.isfinite(p)):
            raise ValueError(f'{self.source}: positions contain NaN or infinity')
        if not self.fps > 0:
            raise ValueError(f'{self.source}: frame rate must be positive, got {self.fps}')
        c = self.confidence
        if c is not None and not (c.shape == p.shape[:2] and np.all((c >= 0) & (c <= 1))):
            raise ValueError(f'{self.source}: expected ({p.shape[0]}, {skeleton.NUM_JOINTS}) '
                             f'confidences in [0, 1], got shape {c.shape}')

    @property
    def num_frames(self) -> int:
        """Return the number of frames."""
        return int(self.positions_m.shape[0])

    @property
    def duration_s(self) -> float:
        """Return the length in seconds."""
        return self.num_frames / self.fps
