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
Whether a recording is a copy of a CMU trial, or could be one by its length.

`is_copy` compares two normalised recordings (root removed, mean pose
subtracted, one frame rate).  `read_trial_lengths` reads the CMU trial list
(cmu/cmu_trial_descriptions.csv: every CMU trial, most without a frame
count) and `length_candidates` lists the trials a recording of the CMU
exp-map benchmark (120 Hz, the converter's T-pose dropped) could be: its
'Frames 60fps' count is the 120 Hz frame count halved, rounded down, or
one less (02_01: 343 frames, 171; 06_01: 494, 246; measured on every copy
found, docs/data.md).
`expmap_decision` turns both into kept / duplicate / excluded.
"""

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Collection, List, Optional, Sequence, Tuple

from motionte_ros.data import labels
import numpy as np

# Mean distance (m) under which two normalised recordings are the same motion.
DUPLICATE_TOLERANCE_M = 0.02
# Frames two copies may differ by at one rate (resampling rounds).
COPY_FRAME_TOLERANCE = 2
# |Frames 60fps - frames at 120 Hz // 2| of a candidate: 0 or 1 on the 5 copies of a
# counted trial (docs/data.md), plus a frame of margin.
LENGTH_TOLERANCE_FRAMES_60HZ = 2
TRIAL_DESCRIPTIONS_FILE = 'cmu_trial_descriptions.csv'


def is_copy(a, b, tolerance_m: float = DUPLICATE_TOLERANCE_M) -> bool:
    """Return whether two normalised recordings (.positions_m (F, 24, 3)) are one motion."""
    pa, pb = np.asarray(a.positions_m), np.asarray(b.positions_m)
    if abs(pa.shape[0] - pb.shape[0]) > COPY_FRAME_TOLERANCE:
        return False
    n = min(pa.shape[0], pb.shape[0])
    # Normalised poses: constant retargeting offsets (e.g. the head) cancel.
    distance_m = np.linalg.norm(pa[:n] - pb[:n], axis=-1).mean()
    return float(distance_m) < tolerance_m


@dataclass(frozen=True)
class TrialLength:
    """One CMU trial of the trial list: its subject, trial, 60 Hz frames and class."""

    subject: str                 # as INDEX.tsv spells it: '02', '131'
    trial: str                   # '01'
    frames_60hz: Optional[int]   # None where the list gives no count
    action: str                  # labels.action_from_cmu_description of its description

    @property
    def name(self) -> str:
        """Return the trial's name, e.g. '02_01'."""
        return f'{self.subject}_{self.trial}'


def cmu_id(number: str) -> str:
    """Return a CMU subject or trial number as INDEX.tsv spells it ('2' -> '02')."""
    return str(int(number)).zfill(2)


def read_trial_lengths(path) -> List[TrialLength]:
    """Read cmu_trial_descriptions.csv into TrialLength rows."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'no CMU trial list at {path}: the exp-map source needs it '
                                f"(drop 'expmap' from formats)")
    with path.open(newline='') as f:
        rows = list(csv.DictReader(f))
    out = []
    for row in rows:
        count = (row.get('Frames 60fps') or '').strip()
        out.append(TrialLength(cmu_id(row['Subject']), cmu_id(row['Trial #']),
                               int(count) if count else None,
                               labels.action_from_cmu_description(
                                   row.get('Motion Description') or '')))
    return out


def length_candidates(frames_120hz: int, action: str, trials: Sequence[TrialLength],
                      held: Collection[Tuple[str, str]] = (),
                      tolerance: int = LENGTH_TOLERANCE_FRAMES_60HZ) -> List[TrialLength]:
    """
    Return the trials a 120 Hz recording of `action` could be by its length.

    A trial with a count is a candidate if the count is within `tolerance`
    of frames_120hz // 2; one without a count is if the data does not hold
    it (`held`: (subject, trial) pairs, compared pose by pose instead) and
    its description is of the same action.
    """
    target = int(frames_120hz) // 2
    return [t for t in trials
            if (t.frames_60hz is not None and abs(t.frames_60hz - target) <= tolerance)
            or (t.frames_60hz is None and (t.subject, t.trial) not in held
                and t.action == action)]


def expmap_decision(copy_of: Sequence[Tuple[str, str]], candidates: Sequence[TrialLength],
                    held_out: Collection[str]) -> Tuple[str, str]:
    """
    Return (decision, reason) for one exp-map file: 'kept', 'duplicate' or 'excluded'.

    `copy_of`: (name, subject) of the trials the file is a copy of.  A copy
    of a held-out (val or test) subject's trial is excluded, of another
    trial a duplicate (the original is kept); a file that is no copy is
    excluded if a length candidate is a held-out subject's trial.
    """
    held_out = set(held_out)
    bad = [name for name, subject in copy_of if subject in held_out]
    if bad:
        return 'excluded', f'copy of {", ".join(bad)} (held-out subject)'
    if copy_of:
        return 'duplicate', f'copy of {", ".join(name for name, _ in copy_of)}'
    bad = [t.name for t in candidates if t.subject in held_out]
    if bad:
        return 'excluded', f'length candidate {", ".join(bad)} of a held-out subject'
    return 'kept', f'no copy; {len(candidates)} length candidates, none held out'
