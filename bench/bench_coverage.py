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

r"""
Coverage of the intervals the Predictor publishes, static and adapted online.

Every recording of one split of the encoder's dataset (default: test) is
streamed frame by frame at 60 Hz through the pure Predictor with Monte-Carlo
dropout (`--samples` passes, a forecast at every `--stride-frames`-th frame)
and each forecast whose whole future lies in the recording is scored: the
share of true coordinates inside forecast +- k_p,t * sigma for each level p
the checkpoint's calibration
states (`motionte represent calibrate`), per horizon frame.  'static' is the
stored calibration's sigma (adapt_uncertainty off); each pair of gains is
interval_adaptation.IntervalAdaptation run over the same stream, as the
Predictor runs it (checked against the Predictor for the default on the
first recording).  With --sigma-factors the stored sigma is also multiplied
by each factor before the adaptation: a person whose errors are that much
larger or smaller for their spread than the fit data's (select_gain: the
rule the default was chosen by on the validation split).

`--frame global` (default) scores what the Predictor publishes: positions in
the fixed frame with the default root motion (the learned pelvis trajectory,
its own spread added to sigma), all 24 joints, the pelvis included.
`--frame root_relative` scores the pose about the pelvis as before the
trajectory (root_motion held, all joints but the root, the adaptation
replayed on root-relative poses).

    . .venv/env.sh && python bench/bench_coverage.py --checkpoint models/h_te_cmu.pt \\
        --data ../shared/data --split val --sigma-factors 0.7 1 1.4 \\
        --gains-per-s 1.2 2.4 4.8 --horizon-gains-per-s 0 0.6 1.2 \\
        --json out/bench_coverage_val.json
"""

import argparse
import dataclasses
from statistics import NormalDist
import sys
from typing import Dict, List, Sequence

from motionte_ros import cpu, metrics
from motionte_ros.body import skeleton
from motionte_ros.config import write_json
from motionte_ros.data.dataset import add_data_arguments, data_arguments
from motionte_ros.models import checkpoint
from motionte_ros.models.uncertainty import interval_multipliers
from motionte_ros.online.interval_adaptation import IntervalAdaptation, IntervalAdaptationConfig
from motionte_ros.online.predictor import NS_PER_S, Predictor, PredictorConfig
from motionte_ros.representation.calibration import CalibrateConfig, coverage_per_frame
import numpy as np
import torch

T0_NS = 1_700_000_000_000_000_000


def load(split: str, data=None):
    """Return (name, poses (F, 24, 3) with the root) of a split's recordings, and the fps."""
    from motionte_ros.config import from_dict
    from motionte_ros.data.dataset import build_dataset, DataConfig
    config = from_dict(DataConfig, dict(data or {}), where='data')
    ds = build_dataset(config)
    return [(r.name, r.positions_m + r.mean_pose_m + r.root_m[:, None])
            for r in ds.recordings if r.split == split], float(config.fps)


FRAMES = ('global', 'root_relative')


def stream(predictor: Predictor, poses_m: np.ndarray, fps: float, seed: int = 0,
           frame: str = 'global'):
    """
    Return a stream's frame indices (n,), forecasts (n, K, 24, 3) and sigmas (n, K, 24) x 2.

    Forecasts as published ('global') or less the last observed root; the
    sigmas without the adaptation's scale, then as published.  The dropout
    masks are seeded.
    """
    torch.manual_seed(seed)
    period_ns = NS_PER_S / fps
    frames, forecasts, sigmas, published = [], [], [], []
    for i, pose in enumerate(poses_m):
        stamp = T0_NS + int(round(i * period_ns))
        predictor.add_frame('b', stamp, 'world', skeleton.JOINT_NAMES, pose)
        for out in predictor.step(stamp):
            frames.append(i)
            forecasts.append(out.forecast_m - (pose[0] if frame == 'root_relative' else 0.0))
            sigmas.append(out.uncertainty_m[..., 0] / out.uncertainty_scale[:, None])
            published.append(out.uncertainty_m[..., 0])
    return (np.array(frames, dtype=np.int64), np.array(forecasts), np.array(sigmas),
            np.array(published))


def adapted_scales(frames: np.ndarray, forecasts_m: np.ndarray, sigmas_m: np.ndarray,
                   poses_m: np.ndarray, fps: float, config: IntervalAdaptationConfig,
                   frame: str = 'global') -> np.ndarray:
    """Return the scale (n, K) the Predictor's IntervalAdaptation gives each forecast."""
    period_ns = NS_PER_S / fps
    adaptation = None
    scales = np.ones(forecasts_m.shape[:2])
    at = {int(f): j for j, f in enumerate(frames)}
    valid = np.ones(skeleton.NUM_JOINTS, dtype=bool)
    for i, pose in enumerate(poses_m):
        stamp = T0_NS + int(round(i * period_ns))
        if adaptation is not None:
            adaptation.observe(stamp, pose - (pose[0] if frame == 'root_relative' else 0.0),
                               valid)
        j = at.get(i)
        if j is None:
            continue
        if adaptation is None:
            adaptation = IntervalAdaptation(config, forecasts_m.shape[1], int(round(period_ns)),
                                            skeleton.NUM_JOINTS)
        scales[j] = adaptation.scale
        adaptation.remember(stamp, forecasts_m[j], sigmas_m[j])
    return scales


def scored_joints(frame: str) -> List[int]:
    """Return the joints scored: all in the fixed frame, all but the root about it."""
    return list(metrics.ALL_JOINTS if frame == 'global' else metrics.SCORED_JOINTS)


def inside_counts(frames, forecasts_m, sigmas_m, poses_m, multipliers: Dict[float, np.ndarray],
                  frame: str = 'global') -> Dict[float, np.ndarray]:
    """Return {p: coordinates inside +-k_p,t sigma (K,)} over the scored forecasts."""
    k_frames = forecasts_m.shape[1]
    joints = scored_joints(frame)
    keep = np.flatnonzero(frames + k_frames < len(poses_m))  # the whole future recorded
    future = poses_m[frames[keep, None] + 1 + np.arange(k_frames)]  # (n, K, 24, 3)
    truth = future - (future[:, :, :1] if frame == 'root_relative' else 0.0)
    z = (np.abs(truth - forecasts_m[keep])[:, :, joints]
         / sigmas_m[keep][:, :, joints, None])  # (n, K, J-1, 3)
    coords = len(keep) * len(joints) * 3  # per horizon frame
    return {p: coords * coverage_per_frame(z, 1.0, k) for p, k in multipliers.items()}


def scored(frames, poses_m, k_frames: int) -> int:
    """Return how many forecasts have their whole future in the recording."""
    return int(np.sum(frames + k_frames < len(poses_m)))


def run(ckpt, split: str, samples: int, stride_frames: int, gains: Sequence[float],
        horizon_gains: Sequence[float], sigma_factors: Sequence[float], data=None,
        max_seconds: float = 0.0, frame: str = 'global') -> Dict:
    """Replay a split's recordings; return the coverage of every variant."""
    stored = interval_multipliers(ckpt.extra, samples)
    k_frames = ckpt.output_frames
    if stored is None:  # uncalibrated: the Gaussian's multiples of sigma
        print(f'{ckpt.path}: no interval calibration (motionte represent calibrate); '
              'scoring Gaussian intervals', file=sys.stderr)
        stored = {p: np.full(k_frames, NormalDist().inv_cdf(0.5 + p / 2))
                  for p in CalibrateConfig.levels}
    multipliers = {p: np.asarray(k, dtype=np.float64) for p, k in stored.items()}
    recordings, fps = load(split, data)
    default = IntervalAdaptationConfig()
    # The intervals describe the model's forecast (the adaptation scores it, not the blend's
    # mix; docs/predictor.md, The blend), so the bench scores them about the model's forecast.
    config = PredictorConfig(uncertainty_samples=samples, adapt_uncertainty=False,
                             forecast_interval_s=stride_frames / fps,
                             root_motion='held' if frame == 'root_relative' else 'learned',
                             blend=False)
    frames_max = int(round(max_seconds * fps)) if max_seconds > 0 else None
    coords = 3 * len(scored_joints(frame))
    variants = [('static', f, None) for f in sigma_factors] + [
        (f'gain {g:g}+{h:g}/s', f, dataclasses.replace(default, gain_per_s=g,
                                                       horizon_gain_per_s=h))
        for g in gains for h in horizon_gains for f in sigma_factors]
    totals = {(name, f): {p: np.zeros(k_frames) for p in multipliers}
              for name, f, _ in variants}
    per_recording: List[Dict] = []
    windows = 0
    checked = False
    for name, poses in recordings:
        poses = poses[:frames_max]
        frames, forecasts, sigmas, _ = stream(Predictor(ckpt, config), poses, fps, frame=frame)
        n = scored(frames, poses, k_frames)
        if not n:
            continue
        if not checked:  # the bench's replay of the adaptation is the Predictor's
            on = dataclasses.replace(config, adapt_uncertainty=True)
            f2, _, _, published = stream(Predictor(ckpt, on), poses, fps, frame=frame)
            scale = adapted_scales(frames, forecasts, sigmas, poses, fps, default, frame)
            assert np.array_equal(f2, frames)
            np.testing.assert_allclose(published, sigmas * scale[:, :, None], rtol=1e-4)
            checked = True
        windows += n
        entry = {'name': name, 'forecasts': n, 'coverage': {}}
        for vname, factor, adaptation in variants:
            scale = (np.ones(forecasts.shape[:2]) if adaptation is None else adapted_scales(
                frames, forecasts, factor * sigmas, poses, fps, adaptation, frame))
            counts = inside_counts(frames, forecasts, factor * sigmas * scale[:, :, None],
                                   poses, multipliers, frame)
            for p, c in counts.items():
                totals[(vname, factor)][p] += c
            entry['coverage'][f'{vname} x{factor:g}'] = {
                f'{p:.4f}': float(c.sum() / (n * k_frames * coords)) for p, c in counts.items()}
        per_recording.append(entry)
    result = {'split': split, 'frame': frame, 'root_motion': Predictor(ckpt, config).root_motion,
              'fps': fps, 'samples': samples, 'stride_frames': stride_frames,
              'max_seconds': max_seconds, 'recordings': len(per_recording),
              'forecasts': windows, 'levels': sorted(multipliers), 'variants': [],
              'per_recording': per_recording}
    for vname, factor, adaptation in variants:
        cover = {p: c / (windows * coords) for p, c in totals[(vname, factor)].items()}
        result['variants'].append({
            'name': vname, 'sigma_factor': factor,
            'adaptation': None if adaptation is None else dataclasses.asdict(adaptation),
            'mean': {f'{p:.4f}': float(c.mean()) for p, c in cover.items()},
            'at_ms': {f'{p:.4f}': {int(ms): float(c[metrics.horizon_frame(ms, fps) - 1])
                                   for ms in metrics.HORIZONS_MS} for p, c in cover.items()},
            'mean_deviation': float(np.mean([abs(c.mean() - p) for p, c in cover.items()])),
            'max_horizon_deviation': float(max(np.abs(c - p).max() for p, c in cover.items()))})
    result['selection'] = select_gain(result['variants'])
    return result


def select_gain(variants: Sequence[Dict]) -> Dict:
    """
    Return the variant with the least worst-case deviation over the sigma factors.

    The deviation is the largest |coverage - level| over the levels and
    horizon frames; ties (within 0.1 points) go to the least worst-case
    mean deviation over the levels.
    """
    worst: Dict[str, float] = {}
    worst_mean: Dict[str, float] = {}
    for v in variants:
        worst[v['name']] = max(worst.get(v['name'], 0.0), v['max_horizon_deviation'])
        worst_mean[v['name']] = max(worst_mean.get(v['name'], 0.0), v['mean_deviation'])
    best = min(round(1000 * w) for w in worst.values())
    tied = [name for name, w in worst.items() if round(1000 * w) <= best]
    return {'variant': min(tied, key=lambda name: worst_mean[name]),
            'worst_max_deviation': worst, 'worst_mean_deviation': worst_mean}


def format_table(result: Dict) -> str:
    """Return the coverage (%) per variant: means over the horizon, and per horizon."""
    levels = [f'{p:.4f}' for p in result['levels']]
    what = ('positions in the fixed frame, pelvis included (root motion '
            f"{result.get('root_motion')})" if result.get('frame', 'global') == 'global'
            else 'root-relative coordinates')
    lines = [f"coverage (%) of true {what}, {result['forecasts']} forecasts "
             f"of {result['recordings']} {result['split']} recordings, N = {result['samples']}",
             f"{'variant':<16}{'sigma x':>8}" + ''.join(f'{100 * float(p):>8.1f}' for p in levels)
             + '  mean |dev|  max |dev| per frame']
    for v in result['variants']:
        lines.append(f"{v['name']:<16}{v['sigma_factor']:>8g}"
                     + ''.join(f"{100 * v['mean'][p]:8.1f}" for p in levels)
                     + f"{100 * v['mean_deviation']:9.1f}{100 * v['max_horizon_deviation']:10.1f}")
    sel = result['selection']
    lines.append('worst over the sigma factors, max | mean |deviation| (points):')
    for name, w in sel['worst_max_deviation'].items():
        mark = '  <- pick' if name == sel['variant'] else ''
        lines.append(f"  {name:<20}{100 * w:6.1f}{100 * sel['worst_mean_deviation'][name]:6.1f}"
                     + mark)
    horizons = list(metrics.HORIZONS_MS)
    lines.append(f"{'per horizon (ms), sigma x1':<30}" + ''.join(f'{h:>7}' for h in horizons))
    for v in result['variants']:
        if v['sigma_factor'] != 1.0:
            continue
        for p in levels:
            lines.append(f"{v['name'] + ' ' + f'{100 * float(p):.1f}%':<30}"
                         + ''.join(f"{100 * v['at_ms'][p][h]:7.1f}" for h in horizons))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run the coverage benchmark; print the tables; write --json."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', default='models/h_te_cmu.pt')
    parser.add_argument('--split', default='test', choices=('train', 'val', 'test'),
                        help='recordings replayed (choose the gain on val)')
    parser.add_argument('--samples', type=int, default=8, help='Monte-Carlo passes N')
    parser.add_argument('--stride-frames', type=int, default=1,
                        help='frames between two forecasts of a recording')
    parser.add_argument('--gains-per-s', type=float, nargs='*',
                        default=[IntervalAdaptationConfig.gain_per_s],
                        help='shared-term gains scored ...')
    parser.add_argument('--horizon-gains-per-s', type=float, nargs='*',
                        default=[IntervalAdaptationConfig.horizon_gain_per_s],
                        help='... with each of these band-term gains')
    parser.add_argument('--sigma-factors', type=float, nargs='*', default=[1.0],
                        help='stored sigma multiplied by each before scoring')
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    parser.add_argument('--max-seconds', type=float, default=0.0,
                        help='replay at most this much of each recording (0: all)')
    parser.add_argument('--frame', choices=FRAMES, default='global',
                        help="'global': the published positions (default); 'root_relative'")
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    cpu.use_cpu(1)
    ckpt = checkpoint.load(args.checkpoint)
    result = run(ckpt, args.split, args.samples, args.stride_frames, args.gains_per_s,
                 args.horizon_gains_per_s, args.sigma_factors,
                 data=data_arguments({}, args),
                 max_seconds=args.max_seconds, frame=args.frame)
    result['checkpoint'] = args.checkpoint
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
