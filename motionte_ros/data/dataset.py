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
The CMU training data: trials read, resampled, normalised, split and cached.

`build_dataset(DataConfig(...))` reads every CMU trial of the configured
formats listed in INDEX.tsv (AMC and BVH by default; the DAZ-layout BVH of
cmu/bvh_daz and the DeepMimic retargetings of cmu/deepmimic on request,
never a row marked CROSS-CHECK ONLY), keeps one copy of each (subject,
trial), the longest in seconds, and on request ('expmap') the CMU exp-map
benchmark's train files that are shown not to be a val or test subject's
trial (data/copies.py: no copy of one, no length candidate of one; the
others are left out with their reason in meta 'expmap_decisions'),
resamples to `fps`,
removes the root and the trial's mean pose, assigns each subject to one
split and caches the result under `cache_dir`, keyed by a fingerprint of the config,
the index rows, the labels, the source files' content and this module's
format version.
"""

from collections import Counter
from dataclasses import dataclass, replace
import hashlib
import json
import os
from pathlib import Path
import shutil
import tempfile
from typing import Any, Dict, List, Mapping, Optional, Tuple

from motionte_ros import paths
from motionte_ros.config import to_dict
from motionte_ros.data import cmu_index
from motionte_ros.data import copies
from motionte_ros.data import labels
from motionte_ros.data import preprocess
from motionte_ros.data.asf_amc import read_asf_amc
from motionte_ros.data.bvh import read_bvh
from motionte_ros.data.cmu_expmap import read_cmu_expmap
from motionte_ros.data.deepmimic import read_deepmimic
from motionte_ros.data.windows import make_window_set, WindowSet
import numpy as np
from tqdm import tqdm

SPLITS = ('train', 'val', 'test')
# DataConfig.formats entry -> the INDEX.tsv 'format' of its rows.
INDEX_FORMATS = {'amc': 'amc', 'bvh': 'bvh', 'bvh_daz': 'bvh_daz', 'deepmimic': 'deepmimic_json'}
# DataConfig.formats entries read from outside INDEX.tsv: the exp-map benchmark's
# train files (its test files are never training data).
EXPMAP_FORMAT = 'expmap'
EXPMAP_TRAIN_FOLDER = Path('expmap_convseq2seq') / 'train'
EXPMAP_SUBJECT = 'cmu_expmap_train'
FORMATS = tuple(INDEX_FORMATS) + (EXPMAP_FORMAT,)
SHORT_TRIAL_POLICIES = ('drop', 'shorter_output', 'keep')
# Bump when the cached arrays would change for the same config and files.
CACHE_VERSION = 2  # 2: dropped trials record their subject


@dataclass(frozen=True)
class DataConfig:
    """Which CMU trials to use, how to window them and how to split them."""

    # Folder holding cmu/INDEX.tsv; '' = $MOTIONTE_DATA, else ../shared/data beside the repo.
    data_root: str = ''
    # Frame rate of every recording after resampling (the paper: 60 Hz).
    fps: float = 60.0
    # Δt: frames in an input window and in the target window that follows it.
    input_frames: int = 100
    output_frames: int = 100
    # Frames between the starts of consecutive windows of one recording.
    stride_frames: int = 10
    # Source formats, in order of preference when a trial exists in several: some of
    # INDEX_FORMATS.  'bvh_daz' adds the salsa (60, 61) and Indian dance (94) trials,
    # 'deepmimic' the 50 trials of cmu/deepmimic that are not cross-check copies,
    # 'expmap' the exp-map benchmark's train files that are no val/test subject's
    # trial (subject EXPMAP_SUBJECT; copies of train trials are skipped).
    formats: Tuple[str, ...] = ('amc', 'bvh')
    # Subjects held out (a subject is never in two splits).  Test {02, 05, 09, 131}:
    # walking and 17 dance trials (05), running (09, one 71-frame trial at 60 Hz,
    # too short for any window), jumping (131 hop), and subject 02's walks, run,
    # jump and its everyday 'other' trials (punch, bend over and scoop, swordplay,
    # wash self; the core of evaluate's 'everyday' set): 22% of the raw frames.
    # Val {01, 35}: varied motion, not one subject's walking: 01's 14 playground
    # trials (climb, hang, sit, dangle, swing, jump down) and 35's 23 walks and 10
    # runs (none of the runs fits a window pair): 47% of the frames.  The other
    # subjects (03 06 07 08 49 135: walks, the training dances and cartwheels of
    # 49, jumps, balance, karate) train, 31%.  Only subject 49 has a running
    # trial that fits a window (49_04, with short_trials='shorter_output').
    val_subjects: Tuple[str, ...] = ('01', '35')
    test_subjects: Tuple[str, ...] = ('02', '05', '09', '131')
    # Trials shorter than input_frames + output_frames (3.3 s at 60 Hz: most CMU
    # walks and every run here): 'drop' them; keep those at least input_frames
    # + min_output_frames long ('shorter_output', for evaluation with
    # windows(split, output_frames=k)); or 'keep' them all (inspection only).
    short_trials: str = 'drop'
    min_output_frames: int = 25
    # ASF for AMC trials whose subject has none (subject 03), relative to cmu/.
    fallback_asf: str = 'asfamc/07/07.asf'
    # '' = $MOTIONTE_CACHE, else .cache/motionte relative to the working directory.
    cache_dir: str = ''

    def __post_init__(self):
        """Reject inconsistent settings where the config is made."""
        if self.short_trials not in SHORT_TRIAL_POLICIES:
            raise ValueError(f'short_trials must be one of {SHORT_TRIAL_POLICIES}, '
                             f'got {self.short_trials!r}')
        overlap = set(self.val_subjects) & set(self.test_subjects)
        if overlap:
            raise ValueError(f'subjects {sorted(overlap)} are in both val and test')
        bad = [f for f in self.formats if f not in FORMATS]
        if bad or not any(f in INDEX_FORMATS for f in self.formats):
            raise ValueError(f'formats must be some of {FORMATS}, at least one of '
                             f'{tuple(INDEX_FORMATS)}, got {self.formats}')
        if not (self.fps > 0 and self.input_frames > 0 and self.output_frames > 0
                and self.stride_frames > 0 and 0 < self.min_output_frames):
            raise ValueError('fps, input_frames, output_frames, stride_frames and '
                             'min_output_frames must be positive')


def resolve_data_root(config: DataConfig) -> Path:
    """
    Return the data folder: the config's, $MOTIONTE_DATA, or ../shared/data.

    A folder given as its cmu/ subfolder (the one holding INDEX.tsv) means
    the folder above it.
    """
    if config.data_root:
        root = Path(config.data_root)
    elif os.environ.get('MOTIONTE_DATA'):
        root = Path(os.environ['MOTIONTE_DATA'])
    else:
        return paths.data_root()
    if (root / cmu_index.INDEX_FILE).is_file() and not (root / 'cmu').is_dir():
        return root.parent
    return root


def add_data_arguments(parser) -> None:
    """Add `--data DIR` and `--test-subjects S ...` to a parser (data_arguments reads them)."""
    parser.add_argument('--data', metavar='DIR',
                        help="data root holding cmu/INDEX.tsv (default: the config's "
                             'data_root, else $MOTIONTE_DATA, else ../shared/data)')
    parser.add_argument('--test-subjects', nargs='+', metavar='SUBJECT',
                        help="the test split's subjects, e.g. 16 17 (default: the config's "
                             'test_subjects)')


def data_arguments(data: Mapping[str, Any], args) -> Dict[str, Any]:
    """
    Return the DataConfig fields `data` with `--data` and `--test-subjects` applied.

    A subject made a test subject is no longer a validation subject
    (DataConfig rejects the overlap).  A `--data` that is no folder raises
    FileNotFoundError naming it.
    """
    data = dict(data)
    if getattr(args, 'data', None):
        if not Path(args.data).is_dir():
            raise FileNotFoundError(f'--data {args.data}: no such folder')
        data['data_root'] = str(args.data)
    if getattr(args, 'test_subjects', None):
        test = tuple(str(s) for s in args.test_subjects)
        data['test_subjects'] = test
        val = data.get('val_subjects', DataConfig.val_subjects)
        data['val_subjects'] = tuple(s for s in val if s not in test)
    return data


def resolve_cache_dir(config: DataConfig) -> Path:
    """Return the cache folder: the config's, $MOTIONTE_CACHE, or .cache/motionte."""
    if config.cache_dir:
        return Path(config.cache_dir)
    return Path(os.environ.get('MOTIONTE_CACHE') or '.cache/motionte')


@dataclass(frozen=True)
class NormalizedRecording:
    """One trial at the dataset's rate, root removed and its mean pose subtracted."""

    name: str                # e.g. 'cmu/07_03'
    subject: str
    action: str              # labels.CLASS_NAMES entry or labels.OTHER
    split: str               # 'train', 'val' or 'test'
    positions_m: np.ndarray  # (F, 24, 3) float32, normalised
    root_m: np.ndarray       # (F, 3) float32 pelvis positions, metres
    mean_pose_m: np.ndarray  # (24, 3) float32 mean of the root-removed poses
    fps: float
    source: str = ''

    @property
    def num_frames(self) -> int:
        """Return the number of frames."""
        return int(self.positions_m.shape[0])

    def absolute_positions_m(self) -> np.ndarray:
        """Undo the normalisation: (F, 24, 3) metres with the root translation."""
        return preprocess.denormalize(self.positions_m, self.root_m, self.mean_pose_m)


@dataclass(frozen=True)
class _Source:
    file: Path
    fmt: str
    subject: str
    trial: str
    source_frames: int
    fps: float
    description: str
    asf: Optional[Path]


def select_sources(config: DataConfig) -> Tuple[List[_Source], List[str]]:
    """
    List one source file per (subject, trial) from INDEX.tsv, and the copies skipped.

    Of several copies the longest in seconds wins (07_12.bvh over the trimmed
    AMC); on a tie the format listed first in `config.formats`.  Rows marked
    CROSS-CHECK ONLY are never sources.
    """
    cmu = resolve_data_root(config) / 'cmu'
    index_path = cmu / cmu_index.INDEX_FILE
    if not index_path.is_file():
        raise FileNotFoundError(f'no CMU index at {index_path} (a data root holds '
                                f'cmu/INDEX.tsv, docs/data.md); set data_root '
                                f'(motionte evaluate --data DIR) or $MOTIONTE_DATA')
    best: Dict[Tuple[str, str], _Source] = {}
    skipped = []
    wanted = {INDEX_FORMATS[f]: f for f in config.formats if f in INDEX_FORMATS}
    for entry in cmu_index.load_index(index_path).values():
        if entry.file_format not in wanted or not entry.valid or entry.cross_check:
            continue
        fmt = wanted[entry.file_format]
        frames = entry.frames - (1 if fmt in ('bvh', 'bvh_daz') else 0)  # the T-pose
        asf = None
        if fmt == 'amc':
            asf = cmu / (entry.asf if entry.asf and entry.asf != 'MISSING'
                         else config.fallback_asf)
        source = _Source(cmu / entry.file, fmt, entry.subject, entry.trial, frames,
                         entry.fps or 120.0, entry.description, asf)
        key = (entry.subject, entry.trial)
        old = best.get(key)
        rank = (lambda s: (s.source_frames / s.fps, -config.formats.index(s.fmt)))
        if old is None or rank(source) > rank(old):
            if old is not None:
                skipped.append(str(old.file.relative_to(cmu)))
            best[key] = source
        else:
            skipped.append(str(source.file.relative_to(cmu)))
    sources = sorted(best.values(), key=lambda s: (s.subject, s.trial))
    if not sources:
        raise ValueError(f'{index_path} lists no valid {"/".join(wanted.values())} trial '
                         f'(formats: {config.formats})')
    return sources, sorted(skipped)


def select_expmap_sources(config: DataConfig) -> List[_Source]:
    """List the exp-map benchmark's train files if formats asks for 'expmap', else none."""
    if EXPMAP_FORMAT not in config.formats:
        return []
    cmu = resolve_data_root(config) / 'cmu'
    folder = cmu / EXPMAP_TRAIN_FOLDER
    files = sorted(folder.glob('*/*.txt'))
    if not files:
        raise FileNotFoundError(f'no exp-map train files {folder}/ACTION/*.txt; drop '
                                f"'expmap' from formats")
    if not (cmu / copies.TRIAL_DESCRIPTIONS_FILE).is_file():
        raise FileNotFoundError(f'no CMU trial list {cmu / copies.TRIAL_DESCRIPTIONS_FILE} '
                                f"(the exp-map files' length check needs it); drop 'expmap' "
                                f'from formats')
    return [_Source(path, EXPMAP_FORMAT, EXPMAP_SUBJECT, path.stem,
                    len(path.read_text().split()) - 1, 120.0,
                    f'CMU exp-map benchmark, train split, {path.stem}', None)
            for path in files]


def _reference_sources(config: DataConfig) -> List[_Source]:
    """Return the trials an exp-map file is compared with: of formats plus amc and bvh."""
    formats = tuple(f for f in config.formats if f in INDEX_FORMATS)
    formats += tuple(f for f in ('amc', 'bvh') if f not in formats)
    return select_sources(replace(config, formats=formats))[0]


def _fingerprint(config: DataConfig, sources: List[_Source], skipped: List[str],
                 expmap: List[_Source] = ()) -> str:
    """
    Hash everything that changes the windows or their labels.

    The data config (less where the data and cache live), CACHE_VERSION, the
    INDEX.tsv rows of the trials used and skipped (every column: fps,
    description, asf, ...), the label each description gets, and the content
    of every file read.  Paths are relative to the index folder and files are
    hashed by content, so a clone or a copy of the data has the same
    fingerprint (checkpoints record it) and an edited file or row has another.
    With 'expmap' on, also the exp-map files, the trial list and the trials
    they are compared with; with it off the hash is what it was before.
    """
    cmu = resolve_data_root(config) / 'cmu'
    digest = hashlib.sha256()
    settings = to_dict(config)
    for key in ('data_root', 'cache_dir'):
        settings.pop(key)
    rows = cmu_index.load_index_rows(cmu / cmu_index.INDEX_FILE)
    used = sorted({s.file.relative_to(cmu).as_posix() for s in sources} | set(skipped))
    digest.update(json.dumps({
        'config': settings, 'version': CACHE_VERSION,
        'index_rows': [rows[name] for name in used],
        'labels': [labels.action_from_cmu_description(s.description) for s in sources],
    }, sort_keys=True).encode())
    files = sorted({s.file for s in sources} | {s.asf for s in sources if s.asf})
    if expmap:
        reference = _reference_sources(config)
        files = sorted(set(files) | {s.file for s in expmap} | {s.file for s in reference}
                       | {s.asf for s in reference if s.asf}
                       | {cmu / copies.TRIAL_DESCRIPTIONS_FILE})
        digest.update(json.dumps({'expmap_rule': _EXPMAP_RULE}, sort_keys=True).encode())
    for path in files:
        digest.update(path.relative_to(cmu).as_posix().encode())
        digest.update(_content_hash(path))
    return digest.hexdigest()[:20]


# What decides an exp-map file (hashed with 'expmap' on: a changed rule rebuilds).
_EXPMAP_RULE = {'tolerance_m': copies.DUPLICATE_TOLERANCE_M,
                'copy_frames': copies.COPY_FRAME_TOLERANCE,
                'length_frames_60hz': copies.LENGTH_TOLERANCE_FRAMES_60HZ, 'version': 1}


def _content_hash(path: Path) -> bytes:
    """Return a 16-byte hash of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.blake2b(digest_size=16)
    with path.open('rb') as f:
        for block in iter(lambda: f.read(1 << 20), b''):
            digest.update(block)
    return digest.digest()


def _split_of(config: DataConfig, subject: str) -> str:
    if subject in config.test_subjects:
        return 'test'
    if subject in config.val_subjects:
        return 'val'
    return 'train'


class Dataset:
    """Normalised recordings of all splits, their window pairs and a summary."""

    def __init__(self, config: DataConfig, fingerprint: str, frames: np.ndarray,
                 root_m: np.ndarray, mean_poses_m: np.ndarray, meta: dict):
        """Wrap cached arrays; use build_dataset() to make one."""
        self.config = config
        self.fingerprint = fingerprint
        self.frames = frames                   # (T, 24, 3) float32, all recordings
        self.root_m = root_m                   # (T, 3) float32 pelvis positions removed
        self.mean_poses_m = mean_poses_m       # (R, 24, 3) float32 mean poses removed
        self.meta = meta
        records = meta['recordings']
        self.offsets = np.array([r['offset'] for r in records], dtype=np.int64)  # (R,)
        self.lengths = np.array([r['frames'] for r in records], dtype=np.int64)  # (R,)
        self.recordings: Tuple[NormalizedRecording, ...] = tuple(
            NormalizedRecording(
                name=r['name'], subject=r['subject'], action=r['action'], split=r['split'],
                positions_m=frames[r['offset']:r['offset'] + r['frames']],
                root_m=root_m[r['offset']:r['offset'] + r['frames']],
                mean_pose_m=mean_poses_m[i], fps=config.fps, source=r['source'])
            for i, r in enumerate(records))

    def windows(self, split: str, output_frames: Optional[int] = None,
                stride_frames: Optional[int] = None) -> WindowSet:
        """
        Window pairs of one split ('train', 'val', 'test').

        `output_frames` defaults to the config's; a shorter one also cuts
        windows from short trials kept by short_trials='shorter_output'.
        """
        if split not in SPLITS:
            raise ValueError(f'split must be one of {SPLITS}, got {split!r}')
        output = self.config.output_frames if output_frames is None else int(output_frames)
        selected = [i for i, r in enumerate(self.recordings) if r.split == split]
        return make_window_set(
            self.frames, self.offsets, self.lengths,
            [labels.class_index(r.action) for r in self.recordings], selected,
            self.config.input_frames, output, stride_frames or self.config.stride_frames,
            roots_m=self.root_m, mean_poses_m=self.mean_poses_m)

    def subjects_by_split(self) -> Dict[str, List[str]]:
        """Return the subjects of each split, counting trials too short for a window."""
        found: Dict[str, set] = {split: set() for split in SPLITS}
        for r in self.recordings:
            found[r.split].add(r.subject)
        for d in self.meta['dropped']:
            found[d['split']].add(d.get('subject', '?'))
        return {split: sorted(subjects) for split, subjects in found.items()}

    def require_windows(self, split: str, output_frames: Optional[int] = None) -> WindowSet:
        """
        Return windows(split), or raise ValueError if it has none.

        The message lists the subjects found in the data root, in each split,
        and the subjects the config puts in val and test: a data root of other
        subjects puts them all in train, leaving val and test empty.
        """
        windows = self.windows(split, output_frames)
        if len(windows):
            return windows
        found = self.subjects_by_split()
        everyone = sorted({s for subjects in found.values() for s in subjects})
        recordings = [r for r in self.recordings if r.split == split]
        if found[split]:
            need = self.config.input_frames + (output_frames or self.config.output_frames)
            why = (f'its subjects {", ".join(found[split])} have {len(recordings)} '
                   f'recordings kept, none of {need} frames at {self.config.fps:g} Hz')
        else:
            why = 'no subject found is in it'
        listed = '; '.join(f'{name}: {", ".join(found[name]) or "none"}' for name in SPLITS)
        raise ValueError(
            f'no {split} windows: {why}. Subjects found in {resolve_data_root(self.config)}: '
            f'{", ".join(everyone)} ({listed}). Configured: val_subjects '
            f'{list(self.config.val_subjects)}, test_subjects '
            f'{list(self.config.test_subjects)}, every other subject trains; set them '
            f'(motionte evaluate --test-subjects ...)')

    def summary(self) -> dict:
        """Per split: recordings, frames, hours, windows, actions and the trials lost."""
        cfg = self.config
        need = cfg.input_frames + cfg.output_frames
        out = {'fingerprint': self.fingerprint, 'fps': cfg.fps,
               'input_frames': cfg.input_frames, 'output_frames': cfg.output_frames,
               'stride_frames': cfg.stride_frames, 'short_trials': cfg.short_trials,
               'duplicates_skipped': self.meta['duplicates_skipped'], 'splits': {}}
        for split in SPLITS:
            recs = [r for r in self.recordings if r.split == split]
            frames = int(sum(r.num_frames for r in recs))
            ws = self.windows(split)
            window_actions = Counter(
                labels.CLASS_NAMES[k] if k >= 0 else labels.OTHER for k in ws.labels.tolist())
            dropped = [d for d in self.meta['dropped'] if d['split'] == split]
            short_kept = [r for r in recs if r.num_frames < need]
            out['splits'][split] = {
                'subjects': sorted({r.subject for r in recs}),
                'recordings': len(recs), 'frames': frames,
                'hours': frames / cfg.fps / 3600.0, 'windows': len(ws),
                'actions': dict(sorted(Counter(r.action for r in recs).items())),
                'action_frames': dict(sorted(
                    (a, sum(r.num_frames for r in recs if r.action == a))
                    for a in {r.action for r in recs})),
                'window_actions': dict(sorted(window_actions.items())),
                'dropped_short': {'recordings': len(dropped),
                                  'frames': int(sum(d['frames'] for d in dropped)),
                                  'names': [d['name'] for d in dropped]},
                'short_kept': {'recordings': len(short_kept),
                               'frames': int(sum(r.num_frames for r in short_kept)),
                               'names': [r.name for r in short_kept]},
            }
        if 'expmap_decisions' in self.meta:
            out['expmap_decisions'] = self.meta['expmap_decisions']
        return out


def _read_source(source: _Source):
    if source.fmt == 'amc':
        # 07_12_trim.amc ends inside its last frame: use the complete ones.
        return read_asf_amc(source.file, asf_path=source.asf, fps=source.fps,
                            description=source.description, drop_incomplete_last_frame=True)
    if source.fmt == 'deepmimic':
        return read_deepmimic(source.file, fps=source.fps)
    return read_bvh(source.file, fps=source.fps, description=source.description)


@dataclass(frozen=True)
class _Trial:
    name: str
    subject: str
    positions_m: np.ndarray  # (F, 24, 3) normalised, at the dataset's rate


def _build(config: DataConfig, sources: List[_Source], progress: bool,
           expmap: List[_Source] = ()):
    need = config.input_frames + config.output_frames
    keep_at_least = {'drop': need, 'shorter_output': config.input_frames
                     + config.min_output_frames, 'keep': 1}[config.short_trials]
    positions, roots, means, records, dropped, trials = [], [], [], [], [], []
    offset = 0

    def add(recording, normalized, root_m, mean_pose_m):
        nonlocal offset
        split = _split_of(config, recording.subject)
        if normalized.shape[0] < keep_at_least:
            dropped.append({'name': recording.name, 'split': split,
                            'subject': recording.subject,
                            'frames': int(normalized.shape[0]), 'action': recording.action})
            return
        positions.append(normalized.astype(np.float32))
        roots.append(root_m.astype(np.float32))
        means.append(mean_pose_m.astype(np.float32))
        records.append({'name': recording.name, 'subject': recording.subject,
                        'action': recording.action, 'split': split, 'offset': offset,
                        'frames': int(normalized.shape[0]), 'source': recording.source,
                        'description': recording.description})
        offset += normalized.shape[0]

    for source in tqdm(sources, desc='reading CMU trials', disable=not progress):
        recording = _read_source(source)
        normalized = _normalized(config, recording)
        if expmap:
            trials.append(_Trial(recording.name, recording.subject, normalized[0]))
        add(recording, *normalized)
    meta = {}
    if expmap:
        meta['expmap_decisions'] = _add_expmap(config, sources, expmap, trials, add)
    if not records:
        subjects = sorted({d['subject'] for d in dropped})
        raise ValueError(f'no CMU trial is long enough for the configured windows '
                         f'({keep_at_least} frames at {config.fps:g} Hz; the longest has '
                         f'{max(d["frames"] for d in dropped)}); subjects found: '
                         f'{", ".join(subjects)}; change input_frames/output_frames or '
                         f'short_trials')
    return (np.concatenate(positions), np.concatenate(roots), np.stack(means),
            {'recordings': records, 'dropped': dropped, **meta})


def _normalized(config: DataConfig, recording):
    """Return (positions, root, mean pose) of a recording resampled to config.fps."""
    return preprocess.normalize(
        preprocess.resample(recording.positions_m, recording.fps, config.fps))


def _add_expmap(config: DataConfig, sources: List[_Source], expmap: List[_Source],
                trials: List[_Trial], add) -> List[dict]:
    """
    Decide each exp-map train file (data/copies.py), `add` those kept, return the decisions.

    `trials` are the dataset's trials, normalised; the trials of amc/bvh it
    does not read are read here, so every file is compared with both.
    """
    cmu = resolve_data_root(config) / 'cmu'
    used = {(s.subject, s.trial) for s in sources}
    trials = list(trials)
    reference = _reference_sources(config)
    for source in reference:
        if (source.subject, source.trial) not in used:
            recording = _read_source(source)
            trials.append(_Trial(recording.name, recording.subject,
                                 _normalized(config, recording)[0]))
    held = used | {(s.subject, s.trial) for s in reference}
    listed = copies.read_trial_lengths(cmu / copies.TRIAL_DESCRIPTIONS_FILE)
    held_out = set(config.val_subjects) | set(config.test_subjects)
    decisions = []
    for source in expmap:
        recording = read_cmu_expmap(source.file)
        normalized = _normalized(config, recording)
        this = _Trial(recording.name, recording.subject, normalized[0])
        copy_of = [(t.name, t.subject) for t in trials if copies.is_copy(this, t)]
        frames = int(recording.positions_m.shape[0])
        candidates = [] if copy_of else copies.length_candidates(
            frames, recording.action, listed, held)
        decision, reason = copies.expmap_decision(copy_of, candidates, held_out)
        decisions.append({'file': source.file.relative_to(cmu).as_posix(),
                          'name': recording.name, 'action': recording.action,
                          'frames_120hz': frames, 'decision': decision, 'reason': reason,
                          'copy_of': [name for name, _ in copy_of],
                          'candidates': [t.name for t in candidates]})
        if decision == 'kept':
            add(recording, *normalized)
    return decisions


def build_dataset(config: DataConfig = DataConfig(), progress: bool = False,
                  use_cache: bool = True) -> Dataset:
    """Read, normalise and split the CMU trials, or load them from the cache."""
    sources, skipped = select_sources(config)
    expmap = select_expmap_sources(config)
    fingerprint = _fingerprint(config, sources, skipped, expmap)
    folder = resolve_cache_dir(config) / f'cmu-{fingerprint}'
    if use_cache and (folder / 'meta.json').is_file():
        meta = json.loads((folder / 'meta.json').read_text())
        return Dataset(config, fingerprint,
                       np.load(folder / 'positions_m.npy', mmap_mode='r'),
                       np.load(folder / 'root_m.npy', mmap_mode='r'),
                       np.load(folder / 'mean_pose_m.npy'), meta)
    frames, root_m, mean_poses_m, meta = _build(config, sources, progress, expmap)
    meta['duplicates_skipped'] = skipped
    meta['fingerprint'] = fingerprint
    meta['config'] = to_dict(config)
    if use_cache:
        _write_cache(folder, frames, root_m, mean_poses_m, meta)
    return Dataset(config, fingerprint, frames, root_m, mean_poses_m, meta)


def _write_cache(folder: Path, frames, root_m, mean_poses_m, meta):
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix='.tmp-'))
    try:
        np.save(tmp / 'positions_m.npy', frames)
        np.save(tmp / 'root_m.npy', root_m)
        np.save(tmp / 'mean_pose_m.npy', mean_poses_m)
        (tmp / 'meta.json').write_text(json.dumps(meta, indent=1))
        if folder.exists():
            shutil.rmtree(folder)
        tmp.rename(folder)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
