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
The per-body expert blend against the model alone and the two simple forecasts.

Recordings are replayed frame by frame at their own rate (their own stamps)
through the pure Predictor with the blend on (online/blend.py); each forecast
carries the three experts' forecasts (model, zero velocity, constant
velocity) and the published blend, all in the input frame, pelvis included.
Each is scored against the observed pose at stamp + horizon (linearly
between the recording's frames, the joints valid at both), as MPJPE in the
fixed frame (global, pelvis included), mm, after the first `--skip-s` (2 s)
of each body.  Sets: the encoder dataset's split (`--split`, 60 Hz, standard
joints) and the Kinect v2 tracker recordings (`--kinect`, 30 Hz; read by the
package's reader, data/readers.read_recording: the kinect_v2 preset onto the
standard body, Z up; not-tracked joints missing, inferred ones kept at
confidence 0.5; stamped as tools/replay publishes them, gap frames left
out).  Each (learning rate, memory) of the grid is one replay;
`--weights-clip` prints the weights over time of one Kinect clip.

    . .venv/env.sh && python bench/bench_blend.py --split val \\
        --learning-rates 4 8 16 --memories-s 0.25 0.5 1 --json out/bench_blend_val.json
    . .venv/env.sh && python bench/bench_blend.py --split test \\
        --kinect ../shared/data/kinect_v2/laban --json out/bench_blend_test.json
"""

import argparse
import dataclasses
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

from motionte_ros import cpu
from motionte_ros.body import skeleton
from motionte_ros.config import write_json
from motionte_ros.data import readers
from motionte_ros.data.dataset import add_data_arguments, data_arguments
from motionte_ros.metrics import horizon_frame, HORIZONS_MS
from motionte_ros.models import checkpoint
from motionte_ros.online import trackers
from motionte_ros.online.blend import BlendConfig, EXPERTS
from motionte_ros.online.predictor import NS_PER_S, Predictor, PredictorConfig
from motionte_ros.tools.replay import source_from_recording
import numpy as np

T0_NS = 1_700_000_000_000_000_000
SERIES = EXPERTS + ('blend',)


@dataclasses.dataclass
class Recording:
    """One recording as the Predictor receives it."""

    name: str
    stamps_ns: np.ndarray    # (F,)
    positions_m: np.ndarray  # (F, N, 3)
    confidence: np.ndarray   # (F, N)
    joint_names: Tuple[str, ...]


def tracker_recording(path) -> Recording:
    """
    Read a tracker recording (e.g. a Kinect v2 CSV) with the package's reader, as replayed.

    data/readers.read_recording maps it onto the standard body (Z up, the
    tracker's preset, its confidences); tools/replay.source_from_recording
    gives the stamps the replay publishes (the recording's rate, gap frames
    left out).
    """
    source = source_from_recording(readers.read_recording(path), 'b', 'world')
    return Recording(Path(path).stem, T0_NS + source.times_ns, source.positions_m,
                     source.confidence, source.joint_names)


def split_recordings(split: str, data: Dict) -> Tuple[List[Recording], float]:
    """Return the encoder dataset's recordings of one split (60 Hz, standard joints)."""
    from motionte_ros.config import from_dict
    from motionte_ros.data.dataset import build_dataset, DataConfig
    config = from_dict(DataConfig, data, where='data')
    ds = build_dataset(config)
    fps = float(config.fps)
    out = []
    for r in ds.recordings:
        if r.split != split:
            continue
        poses = r.positions_m + r.mean_pose_m + r.root_m[:, None]
        stamps = T0_NS + np.round(np.arange(len(poses)) * NS_PER_S / fps).astype(np.int64)
        out.append(Recording(r.name, stamps, poses, np.ones(poses.shape[:2]),
                             skeleton.JOINT_NAMES))
    return out, fps


def truth_at(stamps_ns: np.ndarray, poses_m: np.ndarray, valid: np.ndarray, at_ns: np.ndarray):
    """Return poses (n, 24, 3) and validity (n, 24) at times at_ns, linearly between frames."""
    right = np.clip(np.searchsorted(stamps_ns, at_ns, side='left'), 1, len(stamps_ns) - 1)
    left = right - 1
    w = ((at_ns - stamps_ns[left]) / (stamps_ns[right] - stamps_ns[left]))[:, None, None]
    pose = (1 - w) * poses_m[left] + w * poses_m[right]
    return pose, valid[left] & valid[right]


def stream(ckpt, rec: Recording, config: PredictorConfig, ks: Sequence[int]) -> Dict:
    """
    Replay one recording through the Predictor (blend on); return what the grid needs.

    Per forecast: its stamp, the experts' forecasts at horizon frames ks (E, H,
    24, 3) and the published blend there; per forecast the blend kept for
    scoring (stamps 0.1 s apart): the model's whole forecast, the last pose
    and velocity.  The truth: the mapped observed poses and their validity.
    """
    predictor = Predictor(ckpt, config)
    compiled = trackers.compile_mapping(config.mapping(), rec.joint_names)  # the truth's
    truth, truth_valid = zip(*(compiled.apply(p, c > 0)
                               for p, c in zip(rec.positions_m, rec.confidence)))
    future_s = np.arange(1, predictor.output_frames + 1) / predictor.fps
    out = {'truth': np.array(truth), 'truth_valid': np.array(truth_valid), 'frame': [],
           'stamp_ns': [], 'experts': [], 'blend': [], 'kept': {}, 'weights': [],
           'future_s': future_s, 'period_ns': predictor.frame_period_ns,
           'frames': predictor.output_frames}
    for i, (stamp, pos, conf) in enumerate(zip(rec.stamps_ns, rec.positions_m,
                                               rec.confidence)):
        stamp = int(stamp)
        predictor.add_frame('b', stamp, 'world', rec.joint_names, pos, conf)
        for o in predictor.step(stamp):
            body = predictor._bodies['b']
            experts = o.blend.experts_m(future_s)
            if body.blend.stamps_ns[body.blend.used].max() == stamp:  # kept just now
                last = experts[1, 0]
                out['kept'][len(out['stamp_ns'])] = (
                    experts[0], last, (experts[2, 0] - last) / future_s[0])
            out['frame'].append(i)
            out['stamp_ns'].append(stamp)
            out['experts'].append(experts[:, ks])
            out['blend'].append(o.forecast_m[ks])
            out['weights'].append(o.blend.weights[:, ks])
    return out


def reblend(s: Dict, rec: Recording, blend: BlendConfig, ks: Sequence[int]
            ) -> Tuple[np.ndarray, np.ndarray]:
    """Return the blend (n, H, 24, 3) and weights (n, E, H) `blend` gives a stream's experts."""
    from motionte_ros.online.blend import ExpertBlend
    b = ExpertBlend(blend, s['frames'], s['period_ns'], skeleton.NUM_JOINTS)
    forecasts, weights = [], []
    j = 0
    n = len(s['stamp_ns'])
    for i, stamp in enumerate(rec.stamps_ns):
        while j < n and s['frame'][j] == i:
            w = b.weights()
            if j in s['kept']:
                assert b.remember(int(stamp), *s['kept'][j])
            forecasts.append(np.einsum('ehjc,eh->hjc', s['experts'][j], w[:, ks]))
            weights.append(w[:, ks])
            j += 1
        b.observe(int(stamp), s['truth'][i], s['truth_valid'][i])  # after the step, as in it
    return np.array(forecasts), np.array(weights)


def errors(s: Dict, rec: Recording, series: Dict[str, np.ndarray], ks: Sequence[int],
           skip_s: float) -> Tuple[Dict[str, np.ndarray], np.ndarray]:
    """Return each series' error sums (H,) in mm and the counts (H,) of scored forecasts."""
    stamps = np.array(s['stamp_ns'])
    at = stamps[:, None] + (np.array(ks) + 1) * s['period_ns']  # (n, H)
    pose, ok = truth_at(rec.stamps_ns, s['truth'], s['truth_valid'], at.reshape(-1))
    pose = pose.reshape(*at.shape, *pose.shape[1:])
    ok = ok.reshape(*at.shape, -1)
    scored = ((stamps - rec.stamps_ns[0] >= skip_s * NS_PER_S)[:, None]
              & (at <= rec.stamps_ns[-1]) & ok.any(-1))  # (n, H)
    sums = {}
    for name, forecast in series.items():
        err = np.linalg.norm(forecast - pose, axis=-1)  # (n, H, 24)
        mpjpe = (err * ok).sum(-1) / np.maximum(ok.sum(-1), 1)
        sums[name] = (mpjpe * scored).sum(0) * 1e3
    return sums, scored.sum(0)


def score(streams, recordings: Sequence[Recording], blend: BlendConfig, ks: Sequence[int],
          skip_s: float, check: bool = False) -> Dict:
    """Return the mean error (mm) per series and horizon over recordings, and per recording."""
    total = {s: np.zeros(len(ks)) for s in SERIES}
    counts = np.zeros(len(ks))
    per, weights = {}, {}
    for s, rec in zip(streams, recordings):
        if not s['stamp_ns']:
            continue
        forecast, w = reblend(s, rec, blend, ks)
        if check:  # the grid's blend is the Predictor's
            np.testing.assert_allclose(forecast, np.array(s['blend']), atol=1e-4)
        experts = np.array(s['experts'])
        series = dict(zip(EXPERTS, np.moveaxis(experts, 1, 0)))
        series['blend'] = forecast
        sums, n = errors(s, rec, series, ks, skip_s)
        for name in SERIES:
            total[name] += sums[name]
        counts += n
        per[rec.name] = {name: (sums[name] / np.maximum(n, 1)).round(2).tolist()
                         for name in SERIES}
        per[rec.name]['forecasts_scored'] = n.astype(int).tolist()
        weights[rec.name] = list(zip((np.array(s['stamp_ns']) - rec.stamps_ns[0]) / NS_PER_S,
                                     w))
    means = {name: (total[name] / np.maximum(counts, 1)).round(2).tolist() for name in SERIES}
    return {'mean_mm': means, 'forecasts_scored': counts.astype(int).tolist(),
            'per_recording_mm': per, 'per_body': per_body(per), '_weights': weights}


def per_body(per: Dict[str, Dict[str, List[float]]], tolerance: float = 1.05) -> Dict:
    """Return each body's blend over its better simple forecast per horizon, and the worst."""
    ratios = {}
    for name, p in per.items():
        best = np.minimum(p['zero_velocity'], p['constant_velocity'])
        ratios[name] = [round(float(b / s), 4) if n else None
                        for b, s, n in zip(p['blend'], best, p['forecasts_scored'])]
    worst = {name: max(r for r in rs if r is not None) for name, rs in ratios.items()
             if any(r is not None for r in rs)}
    name = max(worst, key=worst.get, default=None)
    return {'blend_over_best_simple': ratios,
            'worst': None if name is None else [name, worst[name]],
            f'bodies_over_{tolerance:g}': sorted(n for n, w in worst.items() if w > tolerance)}


def verdict(means: Dict[str, List[float]]) -> Dict[str, List[float]]:
    """Return the blend's ratio to the better simple forecast and to the model, per horizon."""
    best_simple = np.minimum(means['zero_velocity'], means['constant_velocity'])
    blend = np.array(means['blend'])
    return {'blend_over_best_simple': (blend / best_simple).round(4).tolist(),
            'blend_over_model': (blend / np.array(means['model'])).round(4).tolist()}


def print_table(title: str, means: Dict, horizons_ms: Sequence[float]) -> None:
    """Print one set's table: a row per series, a column per horizon."""
    print(f'\n{title}: global MPJPE, mm (pelvis included)')
    print('series             ' + ''.join(f'{h:>8.0f}' for h in horizons_ms))
    for s in SERIES:
        print(f'{s:<19}' + ''.join(f'{v:8.1f}' for v in means[s]))
    for name, ratios in verdict(means).items():
        print(f'{name:<19}' + ''.join(f'{v:8.3f}' for v in ratios))


def main(argv=None) -> int:
    """Run the benchmark; print tables, write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--checkpoint', default='models/h_te_cmu.pt')
    parser.add_argument('--split', default='test', choices=('train', 'val', 'test', 'none'))
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    parser.add_argument('--kinect', default='', help='folder of Kinect v2 CSV recordings')
    parser.add_argument('--learning-rates', type=float, nargs='*',
                        default=[BlendConfig.learning_rate])
    parser.add_argument('--memories-s', type=float, nargs='*', default=[BlendConfig.memory_s])
    parser.add_argument('--skip-s', type=float, default=2.0,
                        help='seconds of each body not scored')
    parser.add_argument('--max-recordings', type=int, default=0)
    parser.add_argument('--weights-clip', default='Ges04_comehere',
                        help='Kinect clip whose weights over time are printed')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    cpu.use_cpu(1)
    ckpt = checkpoint.load(args.checkpoint)
    sets = {}
    if args.split != 'none':
        recs, _ = split_recordings(args.split, data_arguments({}, args))
        sets[f'split {args.split}'] = recs[:args.max_recordings or None]
    if args.kinect:
        sets['kinect_v2'] = [tracker_recording(p) for p in sorted(Path(args.kinect).glob(
            '*.csv'))]
    result = {'checkpoint': args.checkpoint, 'horizons_ms': list(HORIZONS_MS),
              'skip_s': args.skip_s, 'runs': []}
    streams = {}
    for set_name, recs in sets.items():
        config = PredictorConfig(classify=False, blend=True)
        ks = [min(horizon_frame(h, ckpt.fps), ckpt.output_frames) - 1 for h in HORIZONS_MS]
        streams[set_name] = [stream(ckpt, rec, config, ks) for rec in recs]
    for eta in args.learning_rates:
        for memory_s in args.memories_s:
            blend = BlendConfig(learning_rate=eta, memory_s=memory_s)
            run = {'learning_rate': eta, 'memory_s': memory_s, 'sets': {}}
            for set_name, recs in sets.items():
                out = score(streams[set_name], recs, blend, ks, args.skip_s,
                            check=blend == BlendConfig())
                weights = out.pop('_weights')
                out.update(verdict(out['mean_mm']))
                run['sets'][set_name] = out
                print_table(f'{set_name} (eta {eta:g}, memory {memory_s:g} s, '
                            f'{len(recs)} recordings)', out['mean_mm'], HORIZONS_MS)
                body = out['per_body']
                over = body['bodies_over_1.05']
                if body['worst'] is not None:
                    bodies = len(body['blend_over_best_simple'])
                    print(f'per body: worst blend / better simple {body["worst"][1]:.3f} '
                          f'({body["worst"][0]}); {len(over)} of {bodies}'
                          f' bodies over 1.05 at some horizon'
                          + (f': {", ".join(over)}' if over else ''))
                if args.weights_clip in weights:
                    rows = weights[args.weights_clip][::15]
                    run['weights_clip'] = {
                        'clip': args.weights_clip, 'experts': list(EXPERTS),
                        'rows': [{'t_s': round(float(t), 2), 'weights': w.round(3).tolist()}
                                 for t, w in rows]}
                    print(f'\nweights over time, {args.weights_clip} (model / zero / const '
                          'velocity) at ' + ' '.join(f'{h:g}' for h in HORIZONS_MS) + ' ms')
                    for t, w in rows:
                        print(f'{t:6.2f} s  ' + '  '.join(
                            '/'.join(f'{v:.2f}' for v in w[:, i]) for i in range(w.shape[1])))
            result['runs'].append(run)
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
