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
Pictures of what a temporal encoder learned: `motionte represent pictures --out DIR`.

- sta_unit_UUU.png (the paper's Figure 1): spike-triggered average input
  windows of bottleneck units.  A unit's activity over the training windows
  is scaled to [0, 1] (1st to 99th percentile); the windows where it exceeds 0.8 are averaged,
  weighted by the activity, and drawn as a skeleton filmstrip
  (data/filmstrip.py).  The units shown are those whose average moves most.
- latent_pca.png, latent_gpfa.png (Figure 3): bottleneck trajectories of
  whole recordings, one per action, reduced to 3-D by PCA and by GPFA
  (elephant's gpfa_core on the continuous features, 10 Hz steps).
- forecasts.png (Figure 4): per test action, the past (grey), the ground
  truth (black) and the prediction (red) side by side.
"""

import argparse
from dataclasses import dataclass, field
from pathlib import Path
import sys
from typing import Any, Dict, List, Sequence, Tuple

import matplotlib
from motionte_ros import cpu
from motionte_ros.body import skeleton
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data import labels
from motionte_ros.data.dataset import build_dataset, DataConfig
from motionte_ros.data.filmstrip import draw_filmstrip, LIMB_COLOURS
from motionte_ros.models import checkpoint
from motionte_ros.representation import corpus
from motionte_ros.representation.classification import layer_features
from motionte_ros.training.evaluate import for_windows
import numpy as np
import torch


@dataclass(frozen=True)
class PicturesConfig:
    """What each picture shows."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    seed: int = 0                        # seeds the windows drawn
    sta_windows: int = 4000              # training windows whose activity is measured
    sta_units: int = 6                   # bottleneck units drawn
    sta_threshold: float = 0.8           # scaled activity above which a window counts
    sta_percentile: float = 1.0          # activity scaled to [0, 1] between these percentiles
    sta_panels: int = 8                  # frames drawn per unit
    latent_actions: Tuple[str, ...] = ('walking', 'running', 'jumping', 'dancing',
                                       'cartwheel', 'basketball', 'soccer', 'washwindow')
    latent_stride_frames: int = 6        # frames between latent steps (10 Hz at 60 Hz)
    latent_max_seconds: float = 20.0     # at most this much of each recording
    gpfa_iterations: int = 100           # EM iterations of GPFA
    forecast_windows_per_action: int = 1  # forecast rows per test action
    forecast_past_panels: int = 3        # past frames drawn per row
    forecast_future_panels: int = 5      # future frames drawn per row (truth + prediction)
    num_threads: int = 2                 # CPU threads


def spike_triggered_averages(activity: np.ndarray, windows: np.ndarray, threshold: float,
                             percentile: float = 1.0) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return per unit the activity-weighted mean window (U, T, J, 3) and its window count (U,).

    `activity` (N, U) is scaled per unit to [0, 1] between its `percentile`
    and 100 - `percentile` percentiles over the N windows (clipped; the
    bottleneck is linear, so a few outliers would otherwise set the scale);
    only windows above `threshold` contribute, weighted by their scaled
    activity.
    """
    assert activity.ndim == 2 and len(activity) == len(windows), \
        f'expected activity (N, U) for N windows, got {activity.shape} and {len(windows)}'
    assert 0.0 <= percentile < 50.0, f'percentile must lie in [0, 50), got {percentile}'
    low = np.percentile(activity, percentile, axis=0)
    high = np.percentile(activity, 100.0 - percentile, axis=0)
    scaled = np.clip((activity - low) / np.maximum(high - low, 1e-12), 0.0, 1.0)  # (N, U)
    weight = np.where(scaled > threshold, scaled, 0.0)  # (N, U)
    counts = (weight > 0).sum(axis=0)
    flat = windows.reshape(len(windows), -1).astype(np.float64)  # (N, T*J*3)
    sta = (weight.T @ flat) / np.maximum(weight.sum(axis=0), 1e-12)[:, None]
    return sta.reshape((activity.shape[1],) + windows.shape[1:]), counts


def pca_3d(features: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return features (N, D) projected on their 3 principal axes (N, 3) and variance shares."""
    centred = features - features.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    share = s ** 2 / max(float((s ** 2).sum()), 1e-12)
    return centred @ vt[:3].T, share[:3]


def gpfa_3d(sequences: Sequence[np.ndarray], bin_width_ms: float, iterations: int
            ) -> List[np.ndarray]:
    """Return 3-D orthonormalised GPFA trajectories (T_i, 3) of sequences (T_i, D)."""
    from elephant.gpfa import gpfa_core  # imports scikit-learn; only this picture needs it
    seqs = np.array([(len(s), np.asarray(s, dtype=np.float64).T) for s in sequences],
                    dtype=[('T', int), ('y', 'O')])
    params, _ = gpfa_core.fit(seqs, x_dim=3, bin_width=bin_width_ms, em_max_iters=iterations,
                              tau_init=10 * bin_width_ms)
    seqs, _ = gpfa_core.exact_inference_with_ll(seqs, params, get_ll=False)
    _, seqs = gpfa_core.orthonormalize(params, seqs)
    return [np.asarray(s['latent_variable_orth']).T for s in seqs]


def _plot_latent(trajectories, names, actions, path, title):
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(6.4, 5.6), dpi=110)
    ax = fig.add_subplot(projection='3d')
    colours = plt.get_cmap('tab10')
    for traj, name, action in zip(trajectories, names, actions):
        colour = colours(labels.CLASS_NAMES.index(action) % 10)
        ax.plot(traj[:, 0], traj[:, 1], traj[:, 2], color=colour, linewidth=1.2,
                label=f'{action} ({name})')
        ax.scatter(*traj[0], color=colour, marker='o', s=12)
    ax.set_xlabel('1')
    ax.set_ylabel('2')
    ax.set_zlabel('3')
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, loc='upper left')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def _draw_pose(ax, pose, colour, alpha=1.0, linewidth=1.4, limb_colours=False):
    for limb, joints in skeleton.LIMB_JOINT_INDICES.items():
        for j in joints:
            parent = skeleton.PARENTS[j]
            if parent >= 0:
                ax.plot(pose[[parent, j], 0], pose[[parent, j], 2], linewidth=linewidth,
                        color=LIMB_COLOURS[limb] if limb_colours else colour, alpha=alpha)


def plot_forecasts(rows: Sequence[Dict[str, Any]], fps: float, past_panels: int,
                   future_panels: int, path) -> Path:
    """Draw per row past poses (grey), then truth (black) and prediction (red), side view."""
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    if not rows:
        raise ValueError('no forecasts to draw')
    cols = past_panels + future_panels
    fig, axes = plt.subplots(len(rows), cols, figsize=(1.25 * cols, 2.3 * len(rows)),
                             dpi=110, squeeze=False)
    for r, row in enumerate(rows):
        past, truth, pred = row['past_m'], row['truth_m'], row['prediction_m']  # (T, J, 3)
        past_frames = np.linspace(0, len(past) - 1, past_panels).round().astype(int)
        future_frames = np.linspace(len(truth) / future_panels - 1, len(truth) - 1,
                                    future_panels).round().astype(int)
        panels = [('past', f, past[f], None) for f in past_frames] + \
                 [('future', f, truth[f], pred[f]) for f in future_frames]
        everything = np.concatenate([past, truth, pred])
        z_low, z_high = everything[..., 2].min() - 0.05, everything[..., 2].max() + 0.05
        for c, (kind, f, pose, predicted) in enumerate(panels):
            ax = axes[r, c]
            if kind == 'past':
                _draw_pose(ax, pose, 'grey')
                ax.set_title(f'{(f - len(past) + 1) / fps:+.2f} s', fontsize=7)
            else:
                _draw_pose(ax, pose, 'black')
                _draw_pose(ax, predicted, 'tab:red', alpha=0.8)
                ax.set_title(f'{(f + 1) / fps:+.2f} s', fontsize=7)
            ax.set_xlim(-0.7, 0.7)
            ax.set_ylim(z_low, z_high)
            ax.set_aspect('equal')
            ax.set_xticks([])
            ax.set_yticks([])
        axes[r, 0].set_ylabel(row['title'], fontsize=7)
    fig.suptitle('past (grey), ground truth (black), prediction (red); side view', fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _sta_pictures(model, ds, config, out, fps):
    windows = ds.windows('train')
    rng = np.random.default_rng(config.seed)
    idx = np.arange(len(windows))
    if 0 < config.sta_windows < len(idx):
        idx = np.sort(rng.choice(idx, size=config.sta_windows, replace=False))
    x, _ = windows.gather(idx)
    means = np.stack([ds.recordings[r].mean_pose_m for r in windows.recording_index[idx]])
    activity = layer_features(model, x, ['bottleneck'])['bottleneck']
    sta, counts = spike_triggered_averages(activity, x + means[:, None], config.sta_threshold,
                                           config.sta_percentile)
    motion = sta.std(axis=1).mean(axis=(1, 2))  # (U,) how much each average moves
    units = [int(u) for u in np.argsort(-motion) if counts[u] > 0][:config.sta_units]
    files = []
    for u in units:
        path = out / f'sta_unit_{u:03d}.png'
        draw_filmstrip(sta[u], fps, num_panels=config.sta_panels,
                       title=f'bottleneck unit {u}: average of {int(counts[u])} windows with '
                       f'activity > {config.sta_threshold:g}', path=str(path))
        files.append(path.name)
    return files, {'units': units, 'windows_per_unit': [int(counts[u]) for u in units],
                   'windows_measured': int(len(idx))}


def _latent_pictures(model, config, out, fps):
    recordings, _, _ = corpus.load_corpus(config.data)
    chosen = []
    for action in config.latent_actions:
        members = [r for r in recordings if r.action == action]
        if members:
            chosen.append(max(members, key=lambda r: r.num_frames))
    assert chosen, f'no recording of {config.latent_actions}'
    max_frames = int(round(config.latent_max_seconds * fps))
    sequences = []
    for rec in chosen:
        ends = corpus.window_ends(rec.num_frames, 0, max_frames or rec.num_frames,
                                  config.latent_stride_frames)
        x = corpus.windows_ending_at(rec.positions_m, ends, model.input_frames)
        sequences.append(layer_features(model, x, ['bottleneck'])['bottleneck'])
    names = [r.name for r in chosen]
    actions = [r.action for r in chosen]
    lengths = np.cumsum([0] + [len(s) for s in sequences])
    projected, share = pca_3d(np.concatenate(sequences))
    pca = [projected[a:b] for a, b in zip(lengths[:-1], lengths[1:])]
    _plot_latent(pca, names, actions, out / 'latent_pca.png',
                 f'bottleneck PCA (variance {100 * share.sum():.0f}% in 3 components)')
    bin_ms = 1000.0 * config.latent_stride_frames / fps
    gpfa = gpfa_3d(sequences, bin_ms, config.gpfa_iterations)
    _plot_latent(gpfa, names, actions, out / 'latent_gpfa.png',
                 f'bottleneck GPFA (3 latents, {bin_ms:.0f} ms bins)')
    return ['latent_pca.png', 'latent_gpfa.png'], {
        'recordings': names, 'pca_variance_share': [float(v) for v in share],
        'steps': [int(len(s)) for s in sequences]}


@torch.no_grad()
def _forecast_picture(model, ds, config, out, fps):
    windows = ds.windows('test')
    rng = np.random.default_rng(config.seed)
    rows = []
    for label in sorted(set(windows.labels.tolist())):
        idx = np.flatnonzero(windows.labels == label)
        for i in np.sort(rng.choice(idx, size=min(len(idx),
                                                  config.forecast_windows_per_action),
                                    replace=False)):
            x, y = windows.gather([i])
            rec = ds.recordings[int(windows.recording_index[i])]
            # The shipped model observes 10 frames: it sees the window's last ones.
            pred = for_windows(model.eval(), x.shape[1])(torch.from_numpy(x)).numpy()
            mean = rec.mean_pose_m
            rows.append({'title': f"{labels.CLASS_NAMES[label] if label >= 0 else 'other'}\n"
                                  f'{rec.name}', 'past_m': x[0] + mean, 'truth_m': y[0] + mean,
                         'prediction_m': pred[0] + mean})
    plot_forecasts(rows, fps, config.forecast_past_panels, config.forecast_future_panels,
                   out / 'forecasts.png')
    return ['forecasts.png'], {'rows': [r['title'].replace('\n', ' ') for r in rows]}


def run(checkpoint_path, out_dir, config: PicturesConfig = PicturesConfig(),
        parts: Sequence[str] = ('sta', 'latent', 'forecast')) -> Dict[str, Any]:
    """Draw the chosen pictures of one checkpoint into `out_dir`; return what was drawn."""
    cpu.use_cpu(config.num_threads)
    unknown = sorted(set(parts) - {'sta', 'latent', 'forecast'})
    if unknown:
        raise ValueError(f"unknown pictures {unknown}; expected 'sta', 'latent', 'forecast'")
    ckpt = checkpoint.load(checkpoint_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data_config = from_dict(DataConfig, dict(config.data), where='data')
    fps = float(data_config.fps)
    if abs(ckpt.fps - fps) > 1e-6:
        raise ValueError(f'{ckpt.path}: model runs at {ckpt.fps} Hz, the data at {fps} Hz')
    result = {'config': to_dict(config), 'checkpoint': str(ckpt.path), 'files': []}
    ds = build_dataset(data_config) if {'sta', 'forecast'} & set(parts) else None
    drawers = {'sta': lambda: _sta_pictures(ckpt.model, ds, config, out, fps),
               'latent': lambda: _latent_pictures(ckpt.model, config, out, fps),
               'forecast': lambda: _forecast_picture(ckpt.model, ds, config, out, fps)}
    for part in parts:
        files, info = drawers[part]()
        result['files'] += files
        result[part] = info
    return result


def main(argv=None) -> int:
    """Run `motionte represent pictures --checkpoint C.pt --out DIR [--json PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte represent pictures',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', required=True, help='temporal encoder checkpoint')
    parser.add_argument('--out', required=True, help='folder for the PNG files')
    parser.add_argument('--config', help='YAML with a pictures: section '
                        '(config/represent.yaml)')
    parser.add_argument('--only', nargs='+', default=['sta', 'latent', 'forecast'],
                        help='a subset of: sta latent forecast')
    parser.add_argument('--json', help='write what was drawn here')
    args = parser.parse_args(argv)
    config = (load_yaml(PicturesConfig, args.config, section='pictures') if args.config
              else PicturesConfig())
    result = run(args.checkpoint, args.out, config, args.only)
    for name in result['files']:
        print(Path(args.out) / name)
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
