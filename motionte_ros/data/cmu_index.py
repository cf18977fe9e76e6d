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
The CMU index files: INDEX.tsv (one row per file) and CMU's trial listing.

INDEX.tsv gives the true frame rate of each trial (BVH headers always claim
120 Hz), its description (for labels) and the ASF to read an AMC with.
cmu_trial_descriptions.csv is CMU's listing of all trials, used as a
fallback for files that are not in INDEX.tsv.
"""

import csv
from dataclasses import dataclass
import functools
from pathlib import Path
import re
from typing import Dict, Optional, Tuple

INDEX_FILE = 'INDEX.tsv'
# The notes of a row that repeats a trial of another format to check its retargeting
# (cmu/deepmimic/ trials also in asfamc/ or bvh/): never read as more motion.
CROSS_CHECK_NOTE = 'CROSS-CHECK ONLY'
DESCRIPTIONS_FILE = 'cmu_trial_descriptions.csv'
_TRIAL_NAME = re.compile(r'^(\d+)_(\d+)')


@dataclass(frozen=True)
class CmuIndexEntry:
    """One row of INDEX.tsv."""

    file: str          # path relative to the index's folder, e.g. 'bvh/07/07_03.bvh'
    subject: str       # e.g. '07' ('' for skeleton files)
    trial: str         # e.g. '03'
    frames: int        # frames in the file (BVH: including the converter's T-pose)
    description: str   # CMU's description of the motion
    file_format: str   # the 'format' column: 'asf', 'amc', 'bvh', 'expmap_txt'
    fps: Optional[float]  # true frame rate; None where not given
    asf: str           # ASF to use for an AMC, relative to the index folder, or 'MISSING'
    valid: bool
    notes: str

    @property
    def cross_check(self) -> bool:
        """Return True for a copy of a trial kept only to check a retargeting (not motion)."""
        return CROSS_CHECK_NOTE in self.notes


@dataclass(frozen=True)
class CmuTrial:
    """One row of CMU's trial listing."""

    subject: str      # zero-padded to two digits, as in the file names
    trial: str        # zero-padded to two digits
    description: str
    fps: float


def _fps_of(text: str) -> Optional[float]:
    """Parse the fps column: a number, possibly followed by where it came from."""
    match = re.match(r'\s*(\d+(?:\.\d*)?)(?:\s|$)', text or '')
    return float(match.group(1)) if match else None


def load_index_rows(index_path) -> Dict[str, Dict[str, str]]:
    """Read INDEX.tsv into {relative file path: the row's columns as written}."""
    stat = Path(index_path).stat()
    return _load_index_rows(str(index_path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=8)
def _load_index_rows(index_path: str, mtime_ns: int, size: int) -> Dict[str, Dict[str, str]]:
    # Keyed on the file's mtime and size too, so an edited index is read again.
    with Path(index_path).open(newline='') as f:
        return {row['file']: dict(row) for row in csv.DictReader(f, delimiter='\t')}


def load_index(index_path) -> Dict[str, CmuIndexEntry]:
    """Read INDEX.tsv into {relative file path: entry}."""
    entries = {}
    for file, row in load_index_rows(index_path).items():
        frames = row.get('frames') or ''
        entries[file] = CmuIndexEntry(
            file=file, subject=row.get('subject', ''), trial=row.get('trial', ''),
            frames=int(frames) if frames.isdigit() else 0,
            description=row.get('description', ''), file_format=row.get('format', ''),
            fps=_fps_of(row.get('fps', '')), asf=row.get('asf', ''),
            valid=row.get('valid', 'True') == 'True', notes=row.get('notes', ''))
    return entries


@functools.lru_cache(maxsize=8)
def load_trial_descriptions(csv_path) -> Dict[Tuple[str, str], CmuTrial]:
    """Read CMU's trial listing into {(subject, trial): trial}, ids zero-padded."""
    trials = {}
    with Path(csv_path).open(newline='', encoding='utf-8', errors='replace') as f:
        for row in csv.DictReader(f):
            try:
                subject = f'{int(row["Subject"]):02d}'
                trial = f'{int(row["Trial #"]):02d}'
            except (KeyError, ValueError):
                continue
            trials[(subject, trial)] = CmuTrial(
                subject, trial, row.get('Motion Description', ''),
                _fps_of(row.get('framerate', '')) or 120.0)
    return trials


def trial_ids(path) -> Tuple[str, str]:
    """Return (subject, trial) from a CMU file name like '07_12_trim.amc'."""
    match = _TRIAL_NAME.match(Path(path).name)
    if match is None:
        raise ValueError(f'{path}: not a CMU trial name (expected SS_TT...)')
    return match.group(1), match.group(2)


def find_index_root(path) -> Optional[Path]:
    """Return the nearest folder above `path` that holds INDEX.tsv, or None."""
    for folder in Path(path).resolve().parents:
        if (folder / INDEX_FILE).is_file():
            return folder
    return None


def lookup(path) -> Optional[CmuIndexEntry]:
    """Find the INDEX.tsv entry of a file from the nearest index above it."""
    root = find_index_root(path)
    if root is None:
        return None
    relative = Path(path).resolve().relative_to(root).as_posix()
    return load_index(root / INDEX_FILE).get(relative)


def trial_info(path) -> Tuple[Optional[float], str]:
    """
    Return (fps, description) of a CMU trial file; (None, '') when unknown.

    INDEX.tsv wins; CMU's trial listing next to it is the fallback.
    """
    entry = lookup(path)
    if entry is not None and entry.fps is not None:
        return entry.fps, entry.description
    root = find_index_root(path)
    if root is not None and (root / DESCRIPTIONS_FILE).is_file():
        try:
            key = trial_ids(path)
        except ValueError:
            return None, ''
        trial = load_trial_descriptions(root / DESCRIPTIONS_FILE).get(key)
        if trial is not None:
            return trial.fps, trial.description
    return None, ''
