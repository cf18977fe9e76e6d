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
Put a calibrated action classifier with `unknown` onto a checkpoint: `motionte classifier`.

`motionte classifier --checkpoint C.pt --config config/classifier.yaml --output C2.pt`

The recordings are every labelled trial of ../shared/data (CMU AMC/BVH,
and the DAZ BVH and DeepMimic trials where `data.formats` names them; the
exp-map benchmark's files that are no copy of a CMU trial, corpus.py) and the
CMU trials of no class ('other').  The split is by subject: a CMU trial is in
its subject's split (`data.val_subjects`, `data.test_subjects`; every other
subject trains), so no subject is in two splits; the exp-map files name no
subject, so the benchmark's train files train and its test files validate
(EXPMAP_SPLITS).  Test recordings are only scored.  A class is supported when
it has a training and a validation recording; a class without either is no
class (its recordings are left out; `unsupported` says why).  The
N-50-20-M classifier (models/classifier.py) trains on the encoder's
`feature` layer of the window ending at every `train_stride_frames`-th
frame (less the mean pose `input_mean` names, as the Predictor takes it off:
models/classifier.normalise_input), pooled over the windows of the last
`history_s` seconds as the Predictor pools them
(models/classifier.FeatureHistory), with the 'other'
training windows pushed towards a uniform output (outlier exposure).
On validation a temperature is fitted (least negative log-likelihood of
the classes' windows) and the unknown threshold is the
smallest that turns `unknown_target` of the 'other' windows into unknown.
Reported per split and class: accuracy (unknown counts as wrong), the
confusion matrix (unknown as last column), the expected calibration error
(ECE) of the calibrated top probability, and the unknown rate of 'other'.
"""

import argparse
import dataclasses
from dataclasses import dataclass, field
import math
from pathlib import Path
import sys
from typing import Any, Dict, List, Sequence, Tuple

from motionte_ros import cpu
from motionte_ros.body import skeleton
from motionte_ros.config import load_yaml, to_dict, write_json
from motionte_ros.data import labels as action_labels
from motionte_ros.models import checkpoint
from motionte_ros.models.classifier import check_input_mean, face_forward, fit_classifier
from motionte_ros.models.classifier import FIXED_POSE_MEANS, HISTORY_POOLS
from motionte_ros.models.classifier import normalise_input, NS_PER_S, pool_history
from motionte_ros.models.classifier import recent_mean_poses
from motionte_ros.online.label_filter import decide
from motionte_ros.representation import corpus
from motionte_ros.representation.classification import cap_per_class, layer_features
import numpy as np
import torch

SPLITS = ('train', 'val', 'test')
# The exp-map benchmark's files name no subject: its train files train and its test files
# (held out by the benchmark, no motion in both) validate; test is the test subjects alone.
EXPMAP_SPLITS = {'train': 'train', 'test': 'val'}
EXPMAP_SUBJECT = 'expmap'  # how the subject tables name the exp-map files' (unknown) people


@dataclass(frozen=True)
class ClassifierTrainConfig:
    """Data, split, classifier, calibration and unknown threshold of `motionte classifier`."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    include_expmap: bool = True          # the CMU exp-map benchmark's recordings join
    feature: str = 'bottleneck'          # encoder layer classified
    history_s: float = 0.0               # its windows of this many seconds pooled; 0: one
    history_pool: str = 'mean'           # how (models/classifier.HISTORY_POOLS)
    # Training copies of each recording normalised with another training recording's mean
    # pose: after a change of action the Predictor's running mean is still the last one's.
    mean_pose_swaps: int = 0
    # Training copies of each recording turned about Z by seeded random angles: the poses
    # keep the global rotation, so a class is otherwise learnt at its recordings' headings.
    yaw_copies: int = 0
    # The mean pose subtracted from each window the encoder reads for the classifier
    # (models/classifier.INPUT_MEANS): the trial's, the window's own, a moving mean over
    # about `recent_mean_s`, 'fixed' (the training recordings' average mean pose), or
    # 'heading' (the window turned to face +X, less the average training window so turned).
    input_mean: str = 'trial'
    recent_mean_s: float = 0.0           # 'recent': the moving mean's time constant
    train_stride_frames: int = 2         # frames between training windows of a recording
    eval_stride_frames: int = 2          # frames between scored windows
    max_windows_per_class: int = 3000    # seeded cap on training windows per class
    hidden_units: Tuple[int, ...] = (50, 20)  # N-50-20-M
    epochs: int = 30
    lr: float = 3e-3
    batch_size: int = 256
    outlier_weight: float = 0.5          # weight of the 'other' windows' uniform target
    unknown_target: float = 0.95         # share of validation 'other' windows made unknown
    ece_bins: int = 15                   # equal-width confidence bins of the ECE
    seed: int = 0                        # seeds the subsets and the training
    num_threads: int = 2                 # CPU threads

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if not 0.0 <= self.unknown_target < 1.0:
            raise ValueError(f'unknown_target must lie in [0, 1), got {self.unknown_target}')
        if not self.history_s >= 0:
            raise ValueError(f'history_s must be >= 0, got {self.history_s}')
        if self.history_pool not in HISTORY_POOLS:
            raise ValueError(f'history_pool must be one of {HISTORY_POOLS}, got '
                             f'{self.history_pool!r}')
        if self.mean_pose_swaps < 0:
            raise ValueError(f'mean_pose_swaps must be >= 0, got {self.mean_pose_swaps}')
        if self.yaw_copies < 0:
            raise ValueError(f'yaw_copies must be >= 0, got {self.yaw_copies}')
        check_input_mean(self.input_mean, self.recent_mean_s)


def recording_split(recording: corpus.LabelledRecording) -> str:
    """Return the classifier's split of a recording: its subject's, or EXPMAP_SPLITS'."""
    if recording.subject:
        return recording.encoder_split
    return EXPMAP_SPLITS.get(recording.encoder_split, recording.encoder_split)


def split_corpus(recordings: Sequence[corpus.LabelledRecording]
                 ) -> Tuple[Tuple[str, ...], np.ndarray, np.ndarray, Dict[str, str]]:
    """
    Return the supported class names, each recording's class (R,) and split (R,), and why not.

    The split is recording_split's (by subject).  Class -1 is 'other'; -2 a class
    without a training or a validation recording (left out); the last value maps
    each such class name to the reason.
    """
    split = np.array([recording_split(r) for r in recordings], dtype=object)
    found: Dict[int, set] = {}
    for r, s in zip(recordings, split):
        if r.label >= 0:
            found.setdefault(r.label, set()).add(s)
    supported = sorted(k for k, s in found.items() if {'train', 'val'} <= s)
    unsupported = {action_labels.CLASS_NAMES[k]: ' and '.join(
        f'no {what} recording' for what, name in (('training', 'train'), ('validation', 'val'))
        if name not in s) for k, s in sorted(found.items()) if k not in supported}
    remap = {old: new for new, old in enumerate(supported)}
    classes = np.array([remap.get(r.label, -2) if r.label >= 0 else -1 for r in recordings],
                       dtype=np.int64)
    names = tuple(action_labels.CLASS_NAMES[k] for k in supported)
    return names, classes, split, unsupported


def subject_table(recordings: Sequence[corpus.LabelledRecording], split: np.ndarray,
                  fps: float) -> Dict[str, Dict[str, Dict[str, Dict[str, float]]]]:
    """
    Return per action ('other' included) and split the subjects' recordings and seconds.

    {action: {split: {subject: {'recordings': n, 'seconds': s}}}}; the exp-map files'
    subject is EXPMAP_SUBJECT.
    """
    table: Dict[str, Dict[str, Dict[str, Dict[str, float]]]] = {}
    for r, s in zip(recordings, split):
        entry = table.setdefault(r.action, {name: {} for name in SPLITS})[s].setdefault(
            r.subject or EXPMAP_SUBJECT, {'recordings': 0, 'seconds': 0.0})
        entry['recordings'] += 1
        entry['seconds'] += r.num_frames / fps
    order = list(action_labels.CLASS_NAMES) + [action_labels.OTHER]
    return {action: {name: dict(sorted(table[action][name].items())) for name in SPLITS}
            for action in sorted(table, key=order.index)}


def format_subjects(table: Dict[str, Any], classes: Sequence[str],
                    unsupported: Dict[str, str]) -> str:
    """Return the subject table: per action and split, 'subject (recordings, seconds)'."""
    lines = [f"{'action':<26}{'split':<6}subjects (recordings, seconds)"]
    for action, splits in table.items():
        status = ('' if action in classes or action == action_labels.OTHER
                  else f' [no class: {unsupported.get(action, "?")}]')
        for name in SPLITS:
            cells = ', '.join(f"{subject} ({v['recordings']}, {v['seconds']:.0f} s)"
                              for subject, v in splits[name].items()) or '-'
            lines.append(f"{action if name == 'train' else '':<26}{name:<6}{cells}"
                         + (status if name == 'train' else ''))
    return '\n'.join(lines)


def expected_calibration_error(confidence: np.ndarray, correct: np.ndarray,
                               bins: int = 15) -> float:
    """Return the ECE: bin-weighted |accuracy - mean confidence| over equal-width bins."""
    confidence = np.asarray(confidence, dtype=np.float64)
    if confidence.size == 0:
        return float('nan')
    which = np.minimum((confidence * bins).astype(int), bins - 1)
    total = 0.0
    for b in range(bins):
        inside = which == b
        if inside.any():
            total += inside.sum() * abs(np.mean(correct[inside]) - confidence[inside].mean())
    return float(total / confidence.size)


def fit_temperature(logits: np.ndarray, labels: np.ndarray) -> float:
    """Return the temperature (0.05-20) of least negative log-likelihood of labels (N,)."""
    logits_t = torch.from_numpy(np.asarray(logits, dtype=np.float64))
    labels_t = torch.from_numpy(np.asarray(labels, dtype=np.int64))
    grid = np.exp(np.linspace(math.log(0.05), math.log(20.0), 241))
    nll = [float(torch.nn.functional.cross_entropy(logits_t / t, labels_t)) for t in grid]
    return float(grid[int(np.argmin(nll))])


def choose_threshold(other_top: np.ndarray, target: float) -> float:
    """Return the least threshold below which `target` of top probabilities (N,) lie."""
    if other_top.size == 0 or target <= 0:
        return 0.0
    ordered = np.sort(other_top)
    k = int(math.ceil(target * len(ordered))) - 1
    nxt = ordered[k + 1] if k + 1 < len(ordered) else ordered[k] + 1e-6
    return float(min(1.0, 0.5 * (ordered[k] + nxt) if nxt > ordered[k] else ordered[k] + 1e-6))


def report(probs: np.ndarray, classes: np.ndarray, class_names: Sequence[str],
           threshold: float, bins: int) -> Dict[str, Any]:
    """Return per-class accuracy, confusion (unknown last), ECE; the other's unknown rate."""
    m = len(class_names)
    decided = decide(probs, threshold) if len(probs) else np.zeros(0, np.int64)
    known = classes >= 0
    top = probs.max(axis=1) if len(probs) else np.zeros(0)
    correct = decided == classes  # unknown counts as wrong
    # The ECE is of the confidence (the calibrated top probability) against the top class.
    top_right = (probs.argmax(axis=1) if len(probs) else np.zeros(0, np.int64)) == classes
    matrix = np.zeros((m, m + 1), dtype=np.int64)
    np.add.at(matrix, (classes[known], decided[known]), 1)
    per_class = {}
    for k, name in enumerate(class_names):
        rows = classes == k
        if rows.any():
            per_class[name] = {
                'windows': int(rows.sum()), 'accuracy': float(correct[rows].mean()),
                'unknown_rate': float((decided[rows] == m).mean()),
                'ece': expected_calibration_error(top[rows], top_right[rows], bins)}
    other = classes == -1
    accs = [v['accuracy'] for v in per_class.values()]
    return {
        'windows': int(known.sum()),
        'accuracy': float(correct[known].mean()) if known.any() else float('nan'),
        'balanced_accuracy': float(np.mean(accs)) if accs else float('nan'),
        'ece': expected_calibration_error(top[known], top_right[known], bins),
        'per_class': per_class, 'confusion': matrix.tolist(),
        'other_windows': int(other.sum()),
        'other_unknown_rate': float((decided[other] == m).mean()) if other.any()
        else float('nan')}


def swap_mean_poses(recordings: Sequence[corpus.LabelledRecording], copies: int, seed: int
                    ) -> List[corpus.LabelledRecording]:
    """
    Return `copies` copies of each recording, each normalised with another one's mean pose.

    Copy c of recording i (in order c, then i) holds the same poses minus the
    mean pose of a seeded other recording j != i.
    """
    if len(recordings) < 2:
        return []
    rng = np.random.default_rng(seed)
    n = len(recordings)
    out = []
    for _ in range(copies):
        for i, rec in enumerate(recordings):
            j = int(rng.integers(n - 1))
            j += j >= i  # any other recording
            donor = recordings[j].mean_pose_m
            out.append(dataclasses.replace(
                rec, positions_m=(rec.positions_m + rec.mean_pose_m - donor).astype(np.float32),
                mean_pose_m=donor))
    return out


def turn_copies(recordings: Sequence[corpus.LabelledRecording], copies: int, seed: int
                ) -> List[corpus.LabelledRecording]:
    """
    Return `copies` copies of each recording turned about Z by seeded uniform angles.

    Poses and mean pose turn together (about the vertical through the root), so
    each copy stays normalised as the original is.
    """
    rng = np.random.default_rng(seed + 1)
    out = []
    for _ in range(copies):
        for rec in recordings:
            angle = 2 * math.pi * rng.random()
            c, s = math.cos(angle), math.sin(angle)
            rot_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]], np.float32)  # R^T
            out.append(dataclasses.replace(
                rec, positions_m=(rec.positions_m @ rot_t).astype(np.float32),
                mean_pose_m=(rec.mean_pose_m @ rot_t).astype(np.float32)))
    return out


def _windows(recordings, indices, input_frames: int, stride: int):
    """Return windows (N, T, 24, 3) ending at every `stride`-th frame, owners and ends (N,)."""
    x, _, owner = corpus.step_windows(recordings, indices, input_frames, input_frames, 0, stride)
    ends = [corpus.window_ends(recordings[i].num_frames, input_frames - 1,
                               recordings[i].num_frames, stride) for i in indices]
    return x, owner, np.concatenate(ends) if ends else np.zeros(0, np.int64)


def _input_means(recordings, owner: np.ndarray, end_frames: np.ndarray, fps: float,
                 config: ClassifierTrainConfig, fixed_m: np.ndarray):
    """
    Return the mean pose (N, 24, 3) taken off each window for the classifier, or None.

    In the recordings' normalised coordinates: 'recent', the RecentMeanPose at the
    window's end; 'fixed', `fixed_m` (24, 3) less the recording's own mean pose;
    'heading' (whose windows are root-relative poses), `fixed_m` itself.
    """
    if config.input_mean not in ('recent', 'fixed', 'heading'):
        return None
    if config.input_mean == 'heading':
        return np.broadcast_to(fixed_m, (len(owner),) + np.shape(fixed_m))
    out = np.empty((len(owner), skeleton.NUM_JOINTS, 3), dtype=np.float32)
    for rec in np.unique(owner):
        idx = np.flatnonzero(owner == rec)
        if config.input_mean == 'fixed':
            out[idx] = fixed_m - recordings[rec].mean_pose_m
        else:
            means = recent_mean_poses(recordings[rec].positions_m, fps, config.recent_mean_s)
            out[idx] = means[end_frames[idx]]
    return out


def pooled_features(features: np.ndarray, owner: np.ndarray, end_frames: np.ndarray,
                    fps: float, history_s: float, pool: str) -> np.ndarray:
    """Return each window's classifier input (N, D'): its recording's history pooled."""
    out = np.empty((len(features), features.shape[1] * (1 if pool == 'mean' else 2)),
                   dtype=np.float32)
    for rec in np.unique(owner):
        idx = np.flatnonzero(owner == rec)
        stamps_ns = np.round(end_frames[idx] * (NS_PER_S / fps)).astype(np.int64)
        out[idx] = pool_history(stamps_ns, features[idx], history_s, pool)
    return out


def run(checkpoint_path, config: ClassifierTrainConfig = ClassifierTrainConfig(),
        output=None, recordings=None, fps=None) -> Dict[str, Any]:
    """Train, calibrate and score the classifier on a checkpoint's encoder; write it if asked."""
    cpu.use_cpu(config.num_threads)
    ckpt = checkpoint.load(checkpoint_path)
    if recordings is None:
        recordings, _, fps = corpus.load_corpus(config.data, config.include_expmap,
                                                include_other=True)
    if fps is not None and abs(ckpt.fps - fps) > 1e-6:
        raise ValueError(f'{ckpt.path}: a model at {ckpt.fps} Hz; the recordings are at '
                         f'{fps} Hz (set data.fps)')
    class_names, classes, split, unsupported = split_corpus(recordings)
    if len(class_names) < 2:
        raise ValueError(f'only {len(class_names)} classes have a training and a validation '
                         'recording; put subjects of more classes in data.val_subjects '
                         '(every subject outside val_subjects and test_subjects trains)')
    feats, window_classes = {}, {}
    for name in SPLITS:
        used = [i for i in range(len(recordings)) if split[i] == name and classes[i] >= -1]
        stride = config.train_stride_frames if name == 'train' else config.eval_stride_frames
        recs, recs_classes = [recordings[i] for i in used], classes[used]
        if name == 'train' and config.yaw_copies:
            recs = recs + turn_copies(recs, config.yaw_copies, config.seed)
            recs_classes = np.tile(recs_classes, config.yaw_copies + 1)
        if name == 'train':
            # 'fixed': the average mean pose of the training recordings (classes and
            # 'other', turned copies included).
            fixed_m = np.mean([r.mean_pose_m for r in recs], axis=0)
        if name == 'train' and config.mean_pose_swaps:
            recs = recs + swap_mean_poses(recs, config.mean_pose_swaps, config.seed)
            recs_classes = np.tile(recs_classes, config.mean_pose_swaps + 1)
        x, owner, ends = _windows(recs, range(len(recs)), ckpt.input_frames, stride)
        if config.input_mean == 'heading':
            # Turning needs the root-relative poses, not the poses less their trial's mean;
            # the fixed pose is the average training window facing +X.
            x = x + np.stack([r.mean_pose_m for r in recs])[owner][:, None]
            if name == 'train':
                fixed_m = face_forward(x).mean(axis=(0, 1))
        x = normalise_input(x, config.input_mean,
                            _input_means(recs, owner, ends, ckpt.fps, config, fixed_m))
        feats[name] = pooled_features(
            layer_features(ckpt.model, x, (config.feature,))[config.feature], owner, ends,
            ckpt.fps, config.history_s, config.history_pool)
        window_classes[name] = recs_classes[owner] if len(owner) else np.zeros(0, np.int64)
    y_tr = window_classes['train']
    keep = cap_per_class(y_tr[y_tr >= 0], config.max_windows_per_class, config.seed)
    known_tr = np.flatnonzero(y_tr >= 0)[keep]
    outliers = feats['train'][y_tr == -1]
    clf = fit_classifier(feats['train'][known_tr], y_tr[known_tr], len(class_names),
                         config.hidden_units, config.epochs, config.lr, config.batch_size,
                         config.seed, config.feature, class_names, outliers,
                         config.outlier_weight)
    with torch.no_grad():
        logits = {name: clf(torch.from_numpy(f)).numpy() if len(f) else
                  np.zeros((0, len(class_names)), np.float32) for name, f in feats.items()}
    y_va = window_classes['val']
    temperature = fit_temperature(logits['val'][y_va >= 0], y_va[y_va >= 0])
    probs = {name: torch.softmax(torch.from_numpy(v) / temperature, dim=-1).numpy()
             for name, v in logits.items()}
    threshold = choose_threshold(probs['val'][y_va == -1].max(axis=1)
                                 if (y_va == -1).any() else np.zeros(0), config.unknown_target)
    clf.config = dataclasses.replace(clf.config, temperature=temperature,
                                     unknown_threshold=threshold, history_s=config.history_s,
                                     history_pool=config.history_pool,
                                     input_mean=config.input_mean,
                                     recent_mean_s=config.recent_mean_s,
                                     fixed_mean_pose_m=tuple(
                                         float(v) for v in fixed_m.reshape(-1))
                                     if config.input_mean in FIXED_POSE_MEANS else ())
    result = {'config': to_dict(config), 'checkpoint': str(ckpt.path),
              'classes': list(class_names), 'unknown_label': clf.config.unknown_label,
              'temperature': temperature, 'unknown_threshold': threshold,
              'recordings': {name: {'known': int(((split == name) & (classes >= 0)).sum()),
                                    'other': int(((split == name) & (classes == -1)).sum())}
                             for name in SPLITS},
              'unsupported': unsupported,
              'subjects': subject_table(recordings, split, fps or ckpt.fps),
              'test_recordings': [recordings[i].name for i in range(len(recordings))
                                  if split[i] == 'test' and classes[i] >= -1]}
    for name in SPLITS:
        result[name] = report(probs[name], window_classes[name], class_names, threshold,
                              config.ece_bins)
        raw = torch.softmax(torch.from_numpy(logits[name]), dim=-1).numpy()
        known = window_classes[name] >= 0
        result[name]['ece_uncalibrated'] = expected_calibration_error(
            raw[known].max(axis=1), raw[known].argmax(axis=1) == window_classes[name][known],
            config.ece_bins)
    if output:
        summary = {k: result[k] for k in ('classes', 'unknown_label', 'temperature',
                                          'unknown_threshold')}
        summary.update({f'{s}_{k}': result[s][k] for s in ('val', 'test')
                        for k in ('accuracy', 'balanced_accuracy', 'ece',
                                  'other_unknown_rate')})
        result['written'] = str(write_classifier(ckpt.path, output, clf, summary,
                                                 to_dict(config)))
    return result


def write_classifier(source, destination, classifier, summary: Dict[str, Any],
                     train_config: Dict[str, Any]) -> Path:
    """Copy checkpoint `source` to `destination` with `classifier` and its description."""
    blob = checkpoint.read_raw(source)
    blob['class_names'] = list(classifier.config.class_names)
    blob['classifier_config'] = checkpoint.plain(to_dict(classifier.config))
    blob['classifier_state'] = {k: v.detach().cpu().clone()
                                for k, v in classifier.state_dict().items()}
    blob['metrics'] = {**(blob.get('metrics') or {}), 'classifier': checkpoint.plain(summary)}
    blob['extra'] = {**(blob.get('extra') or {}),
                     'classifier_training': checkpoint.plain(train_config)}
    return checkpoint.write_raw(blob, destination)


def format_table(result: Dict[str, Any]) -> str:
    """Return the per-class table of the test and validation splits and the confusion matrix."""
    classes = result['classes']
    history = result['config'].get('history_s', 0.0)
    lines = [f"classes {', '.join(classes)} + {result['unknown_label']}; temperature "
             f"{result['temperature']:.3g}, unknown below {result['unknown_threshold']:.3f}; "
             f"history {history:g} s ({result['config'].get('history_pool', 'mean')}); "
             f"input mean {result['config'].get('input_mean', 'trial')}"
             f" {result['config'].get('recent_mean_s', 0.0):g} s",
             format_subjects(result['subjects'], classes, result['unsupported']),
             f"{'split':<5} {'class':<18}{'windows':>8}{'accuracy':>9}{'unknown':>8}"
             f"{'ECE':>7}"]
    for name in ('val', 'test'):
        r = result[name]
        for cls, v in r['per_class'].items():
            lines.append(f"{name:<5} {cls:<18}{v['windows']:8d}{100 * v['accuracy']:8.1f}%"
                         f"{100 * v['unknown_rate']:7.1f}%{v['ece']:7.3f}")
        lines.append(f"{name:<5} {'all (balanced)':<18}{r['windows']:8d}"
                     f"{100 * r['accuracy']:8.1f}%{'':8}{r['ece']:7.3f}  balanced "
                     f"{100 * r['balanced_accuracy']:.1f}%, ECE uncalibrated "
                     f"{r['ece_uncalibrated']:.3f}")
        lines.append(f"{name:<5} {'other -> unknown':<18}{r['other_windows']:8d}"
                     f"{100 * r['other_unknown_rate']:8.1f}%")
    short = [c[:6] for c in classes] + ['unkn']
    lines.append('test confusion (rows true, columns published):')
    lines.append(f"{'':18}" + ''.join(f'{c:>7}' for c in short))
    for cls, row in zip(classes, result['test']['confusion']):
        if sum(row):
            lines.append(f'{cls:<18}' + ''.join(f'{v:7d}' for v in row))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte classifier --checkpoint C.pt [--config Y] [--output C2.pt] [--json P]`."""
    parser = argparse.ArgumentParser(prog='motionte classifier',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', required=True, help='temporal encoder checkpoint')
    parser.add_argument('--config', help='classifier YAML (config/classifier.yaml)')
    parser.add_argument('--output', help='write the checkpoint with the new classifier here '
                        '(may be the input path)')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    config = (load_yaml(ClassifierTrainConfig, args.config) if args.config
              else ClassifierTrainConfig())
    result = run(args.checkpoint, config, output=args.output)
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
