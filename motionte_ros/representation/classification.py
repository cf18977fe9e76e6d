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
Action classification from layer features (the paper's Table 1).

`motionte represent classify --checkpoint H.pt [S.pt C.pt] --json R.json --out DIR`

Every time step of a recording is described by a feature vector: a
temporal encoder's lower layer (nearest the data), bottleneck or upper
layer (nearest the output) on the window ending there; the raw window
itself (100 frames, 1.67 s); or the code of a deep sparse autoencoder
(dsae.py) of the last 0.2 s, sized to the first encoder's parameter count.
Each is classified by the same N-50-20-M sigmoid network with a softmax
output (models/classifier.py), trained with class-balanced cross-entropy on
the training recordings of every action and tested on the first 8 s of the
held-out recordings (corpus.py).  Reported: accuracy over held-out time
steps, the mean per-class recall (balanced accuracy) and a confusion matrix
per row (PNG).
"""

import argparse
from dataclasses import dataclass, field
from pathlib import Path
import sys
from typing import Any, Dict, Optional, Sequence, Tuple

import matplotlib
from motionte_ros import cpu
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data.labels import CLASS_NAMES
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
from motionte_ros.models.classifier import ActionClassifier, fit_classifier
from motionte_ros.representation import corpus
from motionte_ros.representation.dsae import DSAEConfig, hidden_units_for_parameters
from motionte_ros.representation.dsae import train_dsae
import numpy as np
import torch

RAW_WINDOW_FRAMES = 100  # the raw-window baseline: the paper's 1.67 s at 60 Hz


@dataclass(frozen=True)
class ClassifyConfig:
    """The classification protocol: corpus, split, time steps, classifier and baselines."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    include_expmap: bool = True          # add the CMU exp-map benchmark's recordings
    heldout_fraction: float = 0.25       # recordings of each action held out for the test
    seed: int = 0                        # seeds the split, subsets and every training
    test_seconds: float = 8.0            # time steps tested: the first 8 s of a recording
    min_history_frames: int = 30         # first time step: a window ending at this frame
    train_stride_frames: int = 5         # frames between training time steps
    test_stride_frames: int = 2          # frames between tested time steps
    max_train_steps_per_class: int = 1500  # seeded cap on training time steps per action
    layers: Tuple[str, ...] = ('lower', 'bottleneck', 'upper')  # encoder layers classified
    raw_window: bool = True              # also classify the raw input window
    dsae: bool = True                    # also classify a deep sparse autoencoder's code
    dsae_config: Dict[str, Any] = field(default_factory=dict)  # DSAEConfig fields
    dsae_max_clips: int = 20000          # seeded cap on DSAE training clips
    hidden_units: Tuple[int, ...] = (50, 20)  # the classifier's sigmoid layers
    epochs: int = 40                     # classifier training epochs
    lr: float = 3e-3                     # classifier Adam learning rate
    batch_size: int = 256                # classifier batch size
    num_threads: int = 2                 # CPU threads


@torch.no_grad()
def layer_features(model, windows: np.ndarray, layers: Sequence[str],
                   batch_size: int = 500) -> Dict[str, np.ndarray]:
    """
    Return the named layers of a temporal encoder, each (N, D), for windows (N, T, J, 3).

    A model that observes fewer than T frames sees the last ones.
    """
    model.eval()
    windows = windows[:, -model.input_frames:]
    parts: Dict[str, list] = {name: [] for name in layers}
    for i in range(0, len(windows), batch_size):
        feats = model.features(torch.from_numpy(np.ascontiguousarray(windows[i:i + batch_size])))
        for name in layers:
            if name not in feats:
                raise ValueError(f'model has no feature {name!r}; it has {sorted(feats)}')
            parts[name].append(feats[name].numpy())
    return {name: np.concatenate(p) if p else np.zeros((0, 0), np.float32)
            for name, p in parts.items()}


@torch.no_grad()
def predict_classes(clf: ActionClassifier, features: np.ndarray) -> np.ndarray:
    """Return the most probable class (N,) of features (N, D)."""
    x = torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))
    return clf(x).argmax(dim=1).numpy()


def confusion_matrix(true: np.ndarray, predicted: np.ndarray, num_classes: int) -> np.ndarray:
    """Return counts (M, M): row = true class, column = predicted class."""
    matrix = np.zeros((num_classes, num_classes), dtype=np.int64)
    np.add.at(matrix, (np.asarray(true), np.asarray(predicted)), 1)
    return matrix


def scores_of(matrix: np.ndarray) -> Dict[str, Any]:
    """Return accuracy, balanced accuracy (mean recall of tested classes) and recalls."""
    tested = matrix.sum(axis=1) > 0
    recall = np.divide(np.diag(matrix), matrix.sum(axis=1),
                       out=np.full(len(matrix), np.nan), where=tested)
    return {'accuracy': float(np.trace(matrix) / max(matrix.sum(), 1)),
            'balanced_accuracy': float(np.nanmean(recall)) if tested.any() else float('nan'),
            'recall': {CLASS_NAMES[k] if k < len(CLASS_NAMES) else str(k): float(recall[k])
                       for k in np.flatnonzero(tested)}}


def plot_confusion(matrix: np.ndarray, class_names: Sequence[str], path, title: str) -> Path:
    """Write a row-normalised confusion matrix (true rows, predicted columns) as a PNG."""
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    rows = matrix.sum(axis=1, keepdims=True)
    share = np.divide(matrix, rows, out=np.zeros(matrix.shape), where=rows > 0)
    fig, ax = plt.subplots(figsize=(6.4, 5.6), dpi=110)
    ax.imshow(share, vmin=0.0, vmax=1.0, cmap='Blues')
    for (i, j), value in np.ndenumerate(share):
        if matrix[i, j]:
            ax.text(j, i, f'{100 * value:.0f}', ha='center', va='center', fontsize=7,
                    color='white' if value > 0.5 else 'black')
    ax.set_xticks(range(len(class_names)), class_names, rotation=60, ha='right', fontsize=8)
    ax.set_yticks(range(len(class_names)), class_names, fontsize=8)
    ax.set_xlabel('predicted')
    ax.set_ylabel('true (row %)')
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def cap_per_class(labels: np.ndarray, cap: int, seed: int) -> np.ndarray:
    """Return sorted indices keeping at most `cap` seeded random items of each label."""
    rng = np.random.default_rng(seed)
    keep = []
    for label in np.unique(labels):
        idx = np.flatnonzero(labels == label)
        if 0 < cap < len(idx):
            idx = np.sort(rng.choice(idx, size=cap, replace=False))
        keep.append(idx)
    return np.sort(np.concatenate(keep)) if keep else np.zeros(0, np.int64)


def _dsae_clips(recordings, indices, clip_frames: int, max_clips: int, seed: int):
    clips = []
    for i in indices:
        rec = recordings[i]
        ends = corpus.window_ends(rec.num_frames, clip_frames - 1, rec.num_frames, 2)
        clips.append(corpus.windows_ending_at(rec.positions_m, ends, clip_frames))
    clips = np.concatenate(clips)
    if 0 < max_clips < len(clips):
        rng = np.random.default_rng(seed)
        clips = clips[np.sort(rng.choice(len(clips), size=max_clips, replace=False))]
    return clips


def run(checkpoint_paths: Sequence, config: ClassifyConfig = ClassifyConfig(),
        out_dir=None, recordings=None, fps: Optional[float] = None,
        progress: bool = False) -> Dict[str, Any]:
    """Classify held-out time steps from every feature; return the table and the corpus."""
    cpu.use_cpu(config.num_threads)
    loaded = [checkpoint.load(p) for p in checkpoint_paths]
    assert loaded or config.raw_window, 'nothing to classify: no checkpoint and no raw window'
    copies = []
    if recordings is None:
        recordings, copies, fps = corpus.load_corpus(config.data, config.include_expmap)
    assert fps is not None, 'pass the fps of the recordings'
    # The windows hold the most frames any model observes (the raw window: 100);
    # a model that observes fewer sees their last frames.
    input_frames = max([c.input_frames for c in loaded] + [RAW_WINDOW_FRAMES])
    for c in loaded:
        if abs(c.fps - fps) > 1e-6:
            raise ValueError(f'{c.path}: a model at {c.fps} Hz; the recordings are at '
                             f'{fps} Hz')
    train_idx, test_idx = corpus.split_recordings(recordings, config.heldout_fraction,
                                                  config.seed)
    x_tr, y_tr, _ = corpus.step_windows(recordings, train_idx, input_frames,
                                        config.min_history_frames, 0,
                                        config.train_stride_frames)
    keep = cap_per_class(y_tr, config.max_train_steps_per_class, config.seed)
    x_tr, y_tr = x_tr[keep], y_tr[keep]
    x_te, y_te, owner = corpus.step_windows(
        recordings, test_idx, input_frames, config.min_history_frames,
        int(round(config.test_seconds * fps)), config.test_stride_frames)
    num_classes = len(CLASS_NAMES)
    rows = []

    def evaluate(model_name, layer, f_tr, f_te, parameters=None):
        clf = fit_classifier(f_tr, y_tr, num_classes, config.hidden_units, config.epochs,
                             config.lr, config.batch_size, config.seed, feature=layer)
        matrix = confusion_matrix(y_te, predict_classes(clf, f_te), num_classes)
        row = {'model': model_name, 'layer': layer, 'units': int(f_tr.shape[1]),
               **scores_of(matrix), 'confusion': matrix.tolist()}
        if parameters is not None:
            row['model_parameters'] = int(parameters)
        rows.append(row)
        if progress:
            print(f"{model_name:>10s} {layer:>10s}: accuracy {100 * row['accuracy']:.1f}%",
                  file=sys.stderr)
        if out_dir is not None:
            plot_confusion(matrix, CLASS_NAMES, Path(out_dir) / f'confusion_{model_name}_'
                           f'{layer}.png', f"{model_name} {layer} ({row['units']} units): "
                           f"accuracy {100 * row['accuracy']:.1f}%")

    if config.raw_window:
        evaluate('raw', 'window', x_tr.reshape(len(x_tr), -1), x_te.reshape(len(x_te), -1))
    for ckpt in loaded:
        params = sum(p.numel() for p in ckpt.model.parameters())
        f_tr = layer_features(ckpt.model, x_tr, config.layers)
        f_te = layer_features(ckpt.model, x_te, config.layers)
        for layer in config.layers:
            evaluate(Path(ckpt.path).stem, layer, f_tr[layer], f_te[layer], params)
    if config.dsae:
        dsae_cfg = from_dict(DSAEConfig, config.dsae_config, where='dsae_config')
        if 'hidden_units' not in config.dsae_config:
            # As many parameters as the first encoder (else a default H-TE).
            reference = loaded[0].model if loaded else registry.build('h_te')
            target = sum(p.numel() for p in reference.parameters())
            dsae_cfg = from_dict(DSAEConfig, {**to_dict(dsae_cfg), 'hidden_units':
                                              hidden_units_for_parameters(
                                                  target, dsae_cfg.clip_frames * 72,
                                                  dsae_cfg.code_units)})
        clips = _dsae_clips(recordings, train_idx, dsae_cfg.clip_frames, config.dsae_max_clips,
                            config.seed)
        dsae, mse = train_dsae(clips, dsae_cfg, config.seed)
        with torch.no_grad():
            f_tr = dsae.encode(torch.from_numpy(x_tr[:, -dsae_cfg.clip_frames:])).numpy()
            f_te = dsae.encode(torch.from_numpy(x_te[:, -dsae_cfg.clip_frames:])).numpy()
        evaluate('dsae', 'code', f_tr, f_te, sum(p.numel() for p in dsae.parameters()))
        rows[-1]['dsae'] = {'config': to_dict(dsae_cfg), 'train_mse_standardised': mse,
                            'train_clips': int(len(clips))}
    per_class = {}
    for label, name in enumerate(CLASS_NAMES):
        tr = [recordings[i].name for i in train_idx if recordings[i].label == label]
        te = [recordings[i].name for i in test_idx if recordings[i].label == label]
        per_class[name] = {'train_recordings': len(tr), 'test_recordings': te,
                           'train_steps': int((y_tr == label).sum()),
                           'test_steps': int((y_te == label).sum())}
    return {'config': to_dict(config), 'fps': fps, 'class_names': list(CLASS_NAMES),
            'checkpoints': [str(c.path) for c in loaded], 'classes': per_class,
            'expmap_copies_left_out': copies, 'test_recordings': len(test_idx),
            'train_steps': int(len(y_tr)), 'test_steps': int(len(y_te)),
            'test_owner_count': int(len(np.unique(owner))), 'rows': rows}


def format_table(result: Dict[str, Any]) -> str:
    """Return the accuracy table as text."""
    lines = [f'{"model":>16s} {"layer":>10s} {"units":>6s} {"accuracy":>9s} {"balanced":>9s}']
    for r in result['rows']:
        lines.append(f"{r['model']:>16s} {r['layer']:>10s} {r['units']:6d} "
                     f"{100 * r['accuracy']:8.1f}% {100 * r['balanced_accuracy']:8.1f}%")
    lines.append(f"{result['train_steps']} training / {result['test_steps']} test time steps "
                 f"from {result['test_recordings']} held-out recordings")
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte represent classify --checkpoint C.pt ... [--json PATH] [--out DIR]`."""
    parser = argparse.ArgumentParser(prog='motionte represent classify',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', nargs='*', default=[], help='temporal encoder(s)')
    parser.add_argument('--config', help='YAML with a classify: section '
                        '(config/represent.yaml)')
    parser.add_argument('--json', help='write the results here')
    parser.add_argument('--out', help='folder for the confusion-matrix PNGs')
    args = parser.parse_args(argv)
    config = (load_yaml(ClassifyConfig, args.config, section='classify') if args.config
              else ClassifyConfig())
    result = run(args.checkpoint, config, out_dir=args.out, progress=True)
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
