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
Labelled whole recordings and per-time-step windows for the representation experiments.

The corpus is every CMU AMC/BVH trial of the dataset (data/dataset.py,
short trials kept) whose action is one of labels.CLASS_NAMES, plus the CMU
exp-map benchmark files (both of its splits), each resampled to the
dataset's rate and normalised the same way (root removed, the trial's mean
pose subtracted).  An exp-map file that is a copy of a CMU trial already in
the corpus (the benchmark was converted from the same BVH files) is left
out, so no motion is in both the training and the test recordings.

A time step t of a recording is described by the window of the
`input_frames` frames ending at frame t; frames before the first are the
first frame repeated, so every step from `min_history_frames` on has a
window (most CMU runs are shorter than one window).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from motionte_ros.config import from_dict
from motionte_ros.data import labels, preprocess
from motionte_ros.data.copies import is_copy
from motionte_ros.data.dataset import build_dataset, DataConfig, resolve_data_root
from motionte_ros.data.dataset import NormalizedRecording
import numpy as np

EXPMAP_FOLDER = Path('cmu') / 'expmap_convseq2seq'


@dataclass(frozen=True)
class LabelledRecording:
    """One normalised recording with a class index (into labels.CLASS_NAMES)."""

    name: str                # e.g. 'cmu/07_03', 'cmu_expmap/test/walking_1'
    label: int               # index into labels.CLASS_NAMES, -1 for labels.OTHER
    encoder_split: str       # the temporal encoders' split it is in ('train', 'val', 'test')
    positions_m: np.ndarray  # (F, 24, 3) float32, normalised
    mean_pose_m: np.ndarray  # (24, 3) float32, the subtracted mean pose
    subject: str = ''        # the CMU subject ('07'); '' for the exp-map files (none given)

    @property
    def action(self) -> str:
        """Return the class name (labels.OTHER for -1)."""
        return labels.CLASS_NAMES[self.label] if self.label >= 0 else labels.OTHER

    @property
    def num_frames(self) -> int:
        """Return the number of frames."""
        return int(self.positions_m.shape[0])


def _from_dataset(recording: NormalizedRecording) -> LabelledRecording:
    return LabelledRecording(recording.name, labels.class_index(recording.action),
                             recording.split, np.asarray(recording.positions_m),
                             np.asarray(recording.mean_pose_m), recording.subject)


def read_expmap_recordings(folder: Path, fps: float) -> List[LabelledRecording]:
    """Read every exp-map benchmark file `folder`/SPLIT/ACTION/*.txt, normalised at `fps`."""
    from motionte_ros.data.cmu_expmap import read_cmu_expmap
    out = []
    for path in sorted(Path(folder).glob('*/*/*.txt')):
        rec = read_cmu_expmap(path)
        resampled = preprocess.resample(rec.positions_m, rec.fps, fps)
        normalised, _, mean_pose_m = preprocess.normalize(resampled)
        split = 'test' if path.parent.parent.name == 'test' else 'train'
        out.append(LabelledRecording(rec.name, labels.class_index(rec.action), split,
                                     normalised.astype(np.float32),
                                     mean_pose_m.astype(np.float32)))
    return out


def load_corpus(data: Optional[Dict] = None, include_expmap: bool = True,
                include_other: bool = False
                ) -> Tuple[List[LabelledRecording], List[str], float]:
    """
    Return the labelled recordings, the exp-map copies left out and the frame rate.

    include_other: also the CMU trials of no class (label -1, labels.OTHER).
    """
    # Whole recordings, however short.
    config = from_dict(DataConfig, {**dict(data or {}), 'short_trials': 'keep'}, where='data')
    ds = build_dataset(config)
    corpus = [_from_dataset(r) for r in ds.recordings
              if r.action in labels.CLASS_NAMES or include_other]
    copies = []
    if include_expmap:
        root = resolve_data_root(config)
        if (root / EXPMAP_FOLDER).is_dir():
            for rec in read_expmap_recordings(root / EXPMAP_FOLDER, config.fps):
                if any(is_copy(rec, c) for c in corpus if c.label == rec.label):
                    copies.append(rec.name)
                else:
                    corpus.append(rec)
    return corpus, copies, float(config.fps)


def split_recordings(recordings: Sequence[LabelledRecording], heldout_fraction: float,
                     seed: int) -> Tuple[List[int], List[int]]:
    """
    Split recordings per action into (train, held-out) index lists.

    Of each action, round(heldout_fraction * n) recordings (at least one,
    never all) are held out: first those the encoders did not train on
    (their val/test splits, the exp-map test split), then seeded others.
    An action with a single recording is only trained on.
    """
    assert 0.0 < heldout_fraction < 1.0, \
        f'heldout_fraction must lie in (0, 1), got {heldout_fraction}'
    rng = np.random.default_rng(seed)
    train, heldout = [], []
    for label in sorted({r.label for r in recordings}):
        members = [i for i, r in enumerate(recordings) if r.label == label]
        count = min(len(members) - 1, max(1, int(round(heldout_fraction * len(members)))))
        unseen = [i for i in members if recordings[i].encoder_split != 'train']
        seen = [i for i in members if recordings[i].encoder_split == 'train']
        order = list(rng.permutation(unseen)) + list(rng.permutation(seen))
        chosen = {int(i) for i in order[:count]}
        heldout += sorted(chosen)
        train += [i for i in members if i not in chosen]
    return sorted(train), sorted(heldout)


def window_ends(num_frames: int, first_frame: int, last_frame: int, stride_frames: int
                ) -> np.ndarray:
    """Return the frames t (N,) in [first_frame, min(last_frame, num_frames)) at a stride."""
    assert stride_frames > 0 and first_frame >= 0, \
        f'bad stride {stride_frames} or first frame {first_frame}'
    return np.arange(first_frame, min(last_frame, num_frames), stride_frames, dtype=np.int64)


def windows_ending_at(positions_m: np.ndarray, ends: np.ndarray, input_frames: int
                      ) -> np.ndarray:
    """Return windows (N, input_frames, J, 3) ending at frames `ends`, first frame repeated."""
    assert positions_m.ndim == 3, f'expected (F, J, 3) positions, got {positions_m.shape}'
    frame_index = np.asarray(ends)[:, None] - input_frames + 1 + np.arange(input_frames)
    return np.asarray(positions_m, dtype=np.float32)[np.clip(frame_index, 0, None)]


def step_windows(recordings: Sequence[LabelledRecording], indices: Sequence[int],
                 input_frames: int, min_history_frames: int, max_frames: int,
                 stride_frames: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return per-time-step windows of some recordings: (windows, labels, recording index).

    Windows (N, input_frames, J, 3) end at frames min_history_frames - 1,
    ... (every `stride_frames`) up to the first `max_frames` of each
    recording (0: the whole recording).
    """
    windows, window_labels, owners = [], [], []
    for i in indices:
        rec = recordings[i]
        last = rec.num_frames if max_frames <= 0 else max_frames
        ends = window_ends(rec.num_frames, max(0, min_history_frames - 1), last, stride_frames)
        windows.append(windows_ending_at(rec.positions_m, ends, input_frames))
        window_labels.append(np.full(ends.size, rec.label, dtype=np.int64))
        owners.append(np.full(ends.size, i, dtype=np.int64))
    if not windows:
        return (np.zeros((0, input_frames, 24, 3), np.float32), np.zeros(0, np.int64),
                np.zeros(0, np.int64))
    return np.concatenate(windows), np.concatenate(window_labels), np.concatenate(owners)
