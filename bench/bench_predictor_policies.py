#!/usr/bin/env python3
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
What the online predictor's policies cost in accuracy, on real held-out CMU trials.

1. Normalisation: the paper subtracts the whole trial's mean pose, which an
   online predictor cannot know.  Each test trial is streamed frame by frame
   through the Predictor from its first frame; at every `--stride` frames
   with a full window the forecast is scored against the true next frames,
   for mean_pose='running' and 'window', beside the offline trial mean (the
   model called directly, as the evaluation does) and zero velocity.  The
   running policy is also split by how long the body had been tracked.
2. Warm-up: a body appears at a random frame; after tau seconds the
   'pad' policy forecasts from a window padded with the first frame, while
   'wait' has nothing to offer until a full window (1.65 s): compared with
   zero velocity (holding the last pose), which is all a consumer has then.

Errors are MPJPE in mm on root-relative poses (metrics.py), test subjects of
data.dataset.DataConfig.

    . .venv/env.sh && python bench/bench_predictor_policies.py --model M.pt --json out.json
"""

import argparse
import json
from pathlib import Path
import sys
from typing import Dict, List

from motionte_ros import cpu, metrics
from motionte_ros.body import skeleton
from motionte_ros.config import from_dict
from motionte_ros.data.dataset import add_data_arguments, data_arguments, DataConfig
from motionte_ros.data.dataset import resolve_data_root
from motionte_ros.data.preprocess import normalize, resample
from motionte_ros.data.readers import read_recording
from motionte_ros.models import checkpoint
from motionte_ros.online.predictor import NS_PER_S, Predictor, PredictorConfig
import numpy as np
import torch

HORIZONS_MS = metrics.HORIZONS_MS
T0_NS = 1_700_000_000_000_000_000
WARMUP_S = (0.1, 0.25, 0.5, 1.0)
TRACKED_BUCKETS_S = ((1.65, 3.0), (3.0, 10.0), (10.0, 1e9))
_NAMES = skeleton.JOINT_NAMES


def test_trials(data_root: Path, config: DataConfig) -> List[Path]:
    """Return one file per test-subject trial (AMC preferred over its BVH conversion)."""
    cmu = data_root / 'cmu'
    found: Dict[str, Path] = {}
    for subject in config.test_subjects:
        for path in sorted((cmu / 'bvh' / subject).glob('*.bvh')):
            found[path.stem] = path
        for path in sorted((cmu / 'asfamc' / subject).glob('*.amc')):
            found[path.stem.replace('_trim', '')] = path
    return [found[k] for k in sorted(found)]


def _root_relative(positions_m: np.ndarray) -> np.ndarray:
    return positions_m - positions_m[..., :1, :]


def _stream(predictor: Predictor, body: str, positions_m: np.ndarray, first: int,
            last: int, fps: float):
    """Add frames first..last-1 of a recording as one body, stamped at `fps`."""
    period_ns = NS_PER_S / fps
    for i in range(first, last):
        predictor.add_frame(body, T0_NS + int(round(i * period_ns)), 'world',
                            _NAMES, positions_m[i])


def normalisation_errors(loaded, trials: List[np.ndarray], fps: float, stride: int) -> dict:
    """Score running, window and offline mean-pose normalisation on full windows."""
    t_in, t_out = loaded.input_frames, loaded.output_frames
    preds = {'offline_trial_mean': [], 'running': [], 'window': [], 'zero_velocity': []}
    targets, tracked_s = [], []
    for r, positions in enumerate(trials):
        offline_x, _, trial_mean = normalize(positions)
        predictors = {name: Predictor(loaded, PredictorConfig(warmup='wait', mean_pose=name,
                                                              max_gap_s=1.0))
                      for name in ('running', 'window')}
        fed = 0
        for end in range(t_in, positions.shape[0] - t_out + 1, stride):  # window [end-T, end)
            for name, predictor in predictors.items():
                _stream(predictor, 'b', positions, fed, end, fps)
                (out,) = predictor.step(0)
                preds[name].append(_root_relative(out.forecast_m))
            fed = end
            with torch.no_grad():
                x = torch.from_numpy(offline_x[None, end - t_in:end].astype(np.float32))
                offline = loaded.model(x)[0].numpy() + trial_mean
            preds['offline_trial_mean'].append(_root_relative(offline))
            last = _root_relative(positions[end - 1])
            preds['zero_velocity'].append(np.repeat(last[None], t_out, axis=0))
            targets.append(_root_relative(positions[end:end + t_out]))
            tracked_s.append(end / fps)
    target = np.stack(targets)
    tracked_s = np.array(tracked_s)
    result = {'windows': int(target.shape[0])}
    for name, p in preds.items():
        p = np.stack(p)
        result[name] = _scores(p, target, fps)
        if name == 'running':
            for lo, hi in TRACKED_BUCKETS_S:
                keep = (tracked_s >= lo) & (tracked_s < hi)
                if keep.any():
                    key = f'running_tracked_{lo:g}_to_{hi:g}s'
                    result[key] = _scores(p[keep], target[keep], fps)
                    result[key]['windows'] = int(keep.sum())
                    result[f'offline_tracked_{lo:g}_to_{hi:g}s'] = _scores(
                        np.stack(preds['offline_trial_mean'])[keep], target[keep], fps)
    return result


def warmup_errors(loaded, trials: List[np.ndarray], fps: float, starts_per_trial: int,
                  seed: int = 0) -> dict:
    """Score the 'pad' policy tau seconds after a body appears, against zero velocity."""
    rng = np.random.default_rng(seed)
    t_out = loaded.output_frames
    window_s = (loaded.input_frames - 1) / fps  # the full window: no padding from here on
    taus = [tau for tau in WARMUP_S if tau < window_s] + [window_s]
    preds = {tau: [] for tau in taus}
    zero = {tau: [] for tau in taus}
    targets = {tau: [] for tau in taus}
    for r, positions in enumerate(trials):
        longest = int(round(taus[-1] * fps)) + 1
        room = positions.shape[0] - longest - t_out
        if room <= 0:
            continue
        for start in rng.choice(room, size=min(starts_per_trial, room), replace=False):
            predictor = Predictor(loaded, PredictorConfig(warmup='pad', min_warmup_s=0.0))
            fed = start
            for tau in taus:
                end = start + int(round(tau * fps)) + 1  # frames start..end-1 observed
                _stream(predictor, 'b', positions, fed, end, fps)
                fed = end
                (out,) = predictor.step(0)
                preds[tau].append(_root_relative(out.forecast_m))
                last = _root_relative(positions[end - 1])
                zero[tau].append(np.repeat(last[None], t_out, axis=0))
                targets[tau].append(_root_relative(positions[end:end + t_out]))
    result = {}
    for tau in taus:
        if not targets[tau]:
            continue
        target = np.stack(targets[tau])
        result[f'{tau:.2f}s'] = {'pad': _scores(np.stack(preds[tau]), target, fps),
                                 'zero_velocity': _scores(np.stack(zero[tau]), target, fps),
                                 'windows': int(target.shape[0])}
    return result


def _scores(pred: np.ndarray, target: np.ndarray, fps: float) -> dict:
    horizons = [h for h in HORIZONS_MS if metrics.horizon_frame(h, fps) <= pred.shape[1]]
    scores = {f'{h}ms': v for h, v in
              metrics.mpjpe_at_horizons_mm(pred, target, fps, horizons).items()}
    scores['mean'] = metrics.mean_error_mm(pred, target)
    return scores


def _print_table(title: str, rows: Dict[str, dict]) -> None:
    keys = [f'{h}ms' for h in HORIZONS_MS] + ['mean']
    print(f'\n{title}')
    print(f'{"":34s}' + ''.join(f'{k:>9s}' for k in keys))
    for name, scores in rows.items():
        print(f'{name:34s}' + ''.join(f'{scores.get(k, float("nan")):9.1f}' for k in keys))


def main(argv=None) -> int:
    """Run both experiments; print tables and optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', required=True, help='trained checkpoint (.pt)')
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    parser.add_argument('--stride', type=int, default=10, help='frames between forecasts')
    parser.add_argument('--starts', type=int, default=20, help='warm-up starts per trial')
    parser.add_argument('--json', type=Path, help='write the results here')
    args = parser.parse_args(argv)
    cpu.use_cpu(1)
    loaded = checkpoint.load(args.model)
    config = from_dict(DataConfig, data_arguments({}, args), where='data')
    paths = test_trials(resolve_data_root(config), config)
    if not paths:
        print(f'no test trials under {resolve_data_root(config)}', file=sys.stderr)
        return 1
    trials = []
    for path in paths:
        rec = read_recording(path)
        trials.append(resample(rec.positions_m, rec.fps, loaded.fps))
    print(f'{len(trials)} test trials ({sum(t.shape[0] for t in trials)} frames at '
          f'{loaded.fps:g} Hz), model {args.model}')
    norm = normalisation_errors(loaded, trials, loaded.fps, args.stride)
    warm = warmup_errors(loaded, trials, loaded.fps, args.starts)
    _print_table(f'Mean-pose normalisation, full windows ({norm["windows"]} windows), MPJPE mm',
                 {k: v for k, v in norm.items() if isinstance(v, dict)})
    rows = {}
    for tau, r in warm.items():
        rows[f'pad after {tau} ({r["windows"]})'] = r['pad']
        rows[f'zero velocity after {tau}'] = r['zero_velocity']
    _print_table('Warm-up: tau seconds after a body appears, MPJPE mm', rows)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({'model': str(args.model),
                                         'trials': [str(p) for p in paths],
                                         'normalisation': norm, 'warmup': warm}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
