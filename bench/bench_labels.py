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
How steady and how quick the published action label is: raw against smoothed.

Every recording of one split of the classifier's corpus (default: test; the
data and the subject split the checkpoint's classifier was trained with,
--data and --test-subjects override them; representation/action_classifier.py)
is streamed frame by frame at 60 Hz
through the pure Predictor (classify on, a forecast at every frame), and
each published label is compared with the truth (the recording's class, or
unknown for an 'other' trial).  Raw: the classifier's own label (the calibrated
top class, unknown below the checkpoint's threshold); smoothed: the
Predictor's forward filter (PredictorConfig.smooth_labels, label_filter.py).

* single clips: label changes per 10 s and accuracy, per recording and in
  all (changes after the first published label; duration from it);
* two-action clips: the first `--segment-s` seconds of one recording of a
  class followed by those of a recording of another class (one recording
  per class, every ordered pair), as one body without a gap; the delay is
  the time from the change until the label is first the new class ('not
  followed' when it never is before the clip ends); 'recognised' pairs are
  those where the raw label is the new class in most windows after the change.

    . .venv/env.sh && python bench/bench_labels.py --checkpoint models/h_te_cmu.pt \\
        --data ../shared/data --json out/bench_labels.json
"""

import argparse
import dataclasses
import sys
from typing import Dict, List, Optional, Sequence, Tuple

from motionte_ros import cpu
from motionte_ros.body import skeleton
from motionte_ros.config import from_dict, write_json
from motionte_ros.data.dataset import add_data_arguments, data_arguments
from motionte_ros.models import checkpoint
from motionte_ros.online.label_filter import decide, evidence, LabelFilter, LabelFilterConfig
from motionte_ros.online.predictor import NS_PER_S, Predictor, PredictorConfig
from motionte_ros.representation import corpus
from motionte_ros.representation.action_classifier import choose_threshold
from motionte_ros.representation.action_classifier import ClassifierTrainConfig
from motionte_ros.representation.action_classifier import split_corpus
import numpy as np

T0_NS = 1_700_000_000_000_000_000
MAX_CHANGE_DELAY_S = 0.5  # the target: a real change is followed within this


def stream_labels(predictor: Predictor, poses_m: np.ndarray, fps: float, body: str
                  ) -> Tuple[np.ndarray, List[str], List[str], np.ndarray]:
    """
    Return times (N,) s, raw and smoothed labels and raw probabilities (N, M) of a stream.

    Frame i is stamped T0_NS + round(i * period); times are stamps - T0_NS in seconds.
    """
    period_ns = NS_PER_S / fps
    threshold = predictor.checkpoint.classifier.config.unknown_threshold
    times, raw, smoothed, probs = [], [], [], []
    for i, pose in enumerate(poses_m):
        stamp = T0_NS + int(round(i * period_ns))
        predictor.add_frame(body, stamp, 'world', skeleton.JOINT_NAMES, pose)
        for out in predictor.step(stamp):
            a = out.action
            m = len(a.labels) - 1
            raw.append(a.labels[int(decide(a.raw_probabilities[None, :m], threshold)[0])])
            smoothed.append(a.label)
            times.append(stamp)
            probs.append(a.raw_probabilities[:m])
    return (np.array(times, dtype=np.int64) - T0_NS) / NS_PER_S, raw, smoothed, np.array(probs)


def smooth(times_s: np.ndarray, probs: np.ndarray, labels: Sequence[str], threshold: float,
           config: LabelFilterConfig) -> List[str]:
    """Return the labels the Predictor's filter publishes for raw probabilities (N, M)."""
    f = LabelFilter(probs.shape[1] + 1, config)
    stamps_ns = T0_NS + np.round(np.asarray(times_s) * NS_PER_S).astype(np.int64)
    out = []
    for stamp, q in zip(stamps_ns, probs):
        f.update(evidence(q, threshold), int(stamp))
        out.append(labels[f.index])
    return out


def changes(labels: List[str]) -> int:
    """Return how often consecutive labels differ."""
    return sum(a != b for a, b in zip(labels[:-1], labels[1:]))


def first_time(times: np.ndarray, labels: List[str], label: str, after_s: float
               ) -> Optional[float]:
    """Return the first time >= after_s at which `label` is published, or None."""
    for t, lab in zip(times, labels):
        if t >= after_s and lab == label:
            return float(t - after_s)
    return None


def training_config(ckpt):
    """
    Return the ClassifierTrainConfig the checkpoint's classifier was trained with.

    The defaults where it records none; keys of an older config that no longer
    exist (the recording split before the subject split) are dropped.
    """
    if not (ckpt.metrics.get('classifier') and 'classifier_training' in ckpt.extra):
        return ClassifierTrainConfig()
    known = {f.name for f in dataclasses.fields(ClassifierTrainConfig)}
    return from_dict(ClassifierTrainConfig, {k: v for k, v in
                                             ckpt.extra['classifier_training'].items()
                                             if k in known})


def load(split: str, ckpt, data=None):
    """
    Return (name, truth label, root-relative poses (F, 24, 3)) of a split's recordings, fps.

    data: the DataConfig fields (default: those the classifier was trained with).
    """
    config = training_config(ckpt)
    data = dict(config.data if data is None else data)
    recordings, _, fps = corpus.load_corpus(data, config.include_expmap, include_other=True)
    _, _, splits, _ = split_corpus(recordings)
    clf = ckpt.classifier.config
    out = []
    for rec, s in zip(recordings, splits):
        if s != split:
            continue
        if rec.label < 0:
            truth = clf.unknown_label
        elif rec.action in ckpt.class_names:
            truth = rec.action
        else:
            continue  # a class the classifier does not know
        out.append((rec.name, truth, rec.positions_m + rec.mean_pose_m))
    return out, fps


def run(ckpt, split: str, filter_config: LabelFilterConfig, segment_s: float,
        data=None, max_seconds: float = 0.0, sweep: Sequence[LabelFilterConfig] = (),
        sweep_unknown_targets: Sequence[float] = ()) -> Dict:
    """
    Replay a split's recordings and two-action clips; return the measurements.

    The sweep scores every filter of `sweep` at the checkpoint's unknown threshold,
    or, where `sweep_unknown_targets` are given, at each threshold that turns that
    share of the split's 'other' frames unknown (the classifier's rule, on this split).
    """
    recordings, fps = load(split, ckpt, data)
    config = PredictorConfig(classify=True, smooth_labels=True, label_filter=filter_config)
    clf = ckpt.classifier.config
    labels = tuple(ckpt.class_names) + (clf.unknown_label,)
    frames_max = int(round(max_seconds * fps)) if max_seconds > 0 else None
    singles, single_streams = [], []
    for name, truth, poses in recordings:
        times, raw, smoothed, probs = stream_labels(Predictor(ckpt, config),
                                                    poses[:frames_max], fps, name)
        if not len(times):
            continue
        # The Predictor's filter is label_filter's on the same probabilities.
        assert smooth(times, probs, labels, clf.unknown_threshold, filter_config) == smoothed
        singles.append({'name': name, 'truth': truth,
                        'duration_s': float(max(times[-1] - times[0], 1.0 / fps))})
        single_streams.append((times, raw, probs))
    # Two-action clips: the longest recording of each class, every ordered pair.
    longest: Dict[str, Tuple[str, np.ndarray]] = {}
    for name, truth, poses in recordings:
        if truth != clf.unknown_label and (
                truth not in longest or len(poses) > len(longest[truth][1])):
            longest[truth] = (name, poses)
    frames = int(round(segment_s * fps))
    pairs, pair_streams = [], []
    for a, (name_a, poses_a) in sorted(longest.items()):
        for b, (name_b, poses_b) in sorted(longest.items()):
            if a == b:
                continue
            clip = np.concatenate([poses_a[:frames], poses_b[:frames]])
            times, raw, _, probs = stream_labels(Predictor(ckpt, config), clip, fps, 'pair')
            pairs.append({'first': name_a, 'second': name_b, 'from': a, 'to': b,
                          'change_s': min(frames, len(poses_a)) / fps})
            pair_streams.append((times, raw, probs))

    def score(filter_cfg, threshold):
        out_singles = []
        for entry, (times, _, probs) in zip(singles, single_streams):
            raw = [labels[k] for k in decide(probs, threshold)]
            smoothed = smooth(times, probs, labels, threshold, filter_cfg)
            e = dict(entry)
            for kind, lab in (('raw', raw), ('smoothed', smoothed)):
                e[kind] = {'changes': changes(lab),
                           'accuracy': float(np.mean([v == e['truth'] for v in lab]))}
            out_singles.append(e)
        out_pairs = []
        for entry, (times, _, probs) in zip(pairs, pair_streams):
            raw = [labels[k] for k in decide(probs, threshold)]
            smoothed = smooth(times, probs, labels, threshold, filter_cfg)
            e = dict(entry)
            after = [v for t, v in zip(times, raw) if t >= e['change_s']]
            e['raw_share_after'] = float(np.mean([v == e['to'] for v in after])) if after else 0.0
            for kind, lab in (('raw', raw), ('smoothed', smoothed)):
                e[kind] = {'delay_s': first_time(times, lab, e['to'], e['change_s']),
                           'changes': changes(lab)}
            out_pairs.append(e)
        return out_singles, out_pairs

    scored_singles, scored_pairs = score(filter_config, clf.unknown_threshold)
    result = {'split': split, 'fps': fps, 'filter': dataclasses.asdict(filter_config),
              'segment_s': segment_s, 'max_seconds': max_seconds, 'singles': scored_singles,
              'pairs': scored_pairs,
              'summary': summarise(scored_singles, scored_pairs, clf.unknown_label),
              'sweep': []}
    other = [probs for entry, (_, _, probs) in zip(singles, single_streams)
             if entry['truth'] == clf.unknown_label]
    other_top = np.concatenate(other).max(axis=1) if other else np.zeros(0)
    thresholds = ([(target, choose_threshold(other_top, target))
                   for target in sweep_unknown_targets] or [(None, clf.unknown_threshold)])
    for target, threshold in thresholds:
        for cfg in sweep:
            s_, p_ = score(cfg, threshold)
            result['sweep'].append({'filter': dataclasses.asdict(cfg), 'unknown_target': target,
                                    'unknown_threshold': threshold,
                                    'summary': summarise(s_, p_, clf.unknown_label)})
    return result


def choose(result: Dict, max_changes_per_10s: float = 1.0, min_other_unknown: float = 0.8,
           max_accuracy_loss: float = 0.05) -> Optional[Dict]:
    """
    Return the sweep entry the rule of docs/studies/label_subjects.md picks, or None.

    Eligible: smoothed at most `max_changes_per_10s`, the 'other' clips unknown at
    least `min_other_unknown` of their time, accuracy at least the run's own setting's
    less `max_accuracy_loss`; the most recognised changes within 0.5 s, then the most
    changes within 0.5 s, then accuracy.  None unless it follows more (recognised,
    then all) changes within 0.5 s than the run's own setting.
    """
    base = result['summary']['smoothed']

    def key(v):
        return (v['recognised_within_0.5s'], v['within_0.5s'], v['accuracy'])

    eligible = [e for e in result['sweep']
                if e['summary']['smoothed']['changes_per_10s'] <= max_changes_per_10s
                and e['summary']['smoothed']['other_unknown'] >= min_other_unknown
                and e['summary']['smoothed']['accuracy'] >= base['accuracy'] - max_accuracy_loss]
    if not eligible:
        return None
    best = max(eligible, key=lambda e: key(e['summary']['smoothed']))
    return best if key(best['summary']['smoothed'])[:2] > key(base)[:2] else None


def summarise(singles: List[Dict], pairs: List[Dict], unknown_label: str = 'unknown') -> Dict:
    """Return changes per 10 s, accuracy, 'other' published unknown and change delays."""
    out = {}
    duration = sum(s['duration_s'] for s in singles)
    other = [s for s in singles if s['truth'] == unknown_label]
    other_s = sum(s['duration_s'] for s in other)
    for kind in ('raw', 'smoothed'):
        per10 = [10.0 * s[kind]['changes'] / s['duration_s'] for s in singles]
        delays = [p[kind]['delay_s'] for p in pairs]
        followed = [d for d in delays if d is not None]
        # Changes the windows themselves recognise: the new class is most of their labels.
        clear = [p[kind]['delay_s'] for p in pairs if p['raw_share_after'] >= 0.5]
        out[kind] = {
            'changes_per_10s': 10.0 * sum(s[kind]['changes'] for s in singles) / duration
            if duration else float('nan'),
            'max_changes_per_10s': max(per10) if per10 else float('nan'),
            'clips_over_1_per_10s': int(sum(v > 1.0 for v in per10)),
            'accuracy': float(sum(s[kind]['accuracy'] * s['duration_s'] for s in singles)
                              / duration) if duration else float('nan'),
            # Of the 'other' clips' time, the share published unknown.
            'other_unknown': float(sum(s[kind]['accuracy'] * s['duration_s'] for s in other)
                                   / other_s) if other_s else float('nan'),
            'pairs': len(pairs), 'followed': len(followed),
            'within_0.5s': int(sum(d <= MAX_CHANGE_DELAY_S for d in followed)),
            'median_delay_s': float(np.median(followed)) if followed else float('nan'),
            'max_delay_s': float(max(followed)) if followed else float('nan'),
            'recognised_pairs': len(clear),
            'recognised_within_0.5s': int(sum(d is not None and d <= MAX_CHANGE_DELAY_S
                                              for d in clear))}
    out['clips'] = len(singles)
    out['seconds'] = duration
    return out


def format_table(result: Dict) -> str:
    """Return the per-recording and the summary tables."""
    lines = [f"{result['split']} split, filter {result['filter']}",
             f"{'recording':<34}{'truth':<18}{'s':>6}{'raw ch/10s':>11}{'sm ch/10s':>10}"
             f"{'raw acc':>8}{'sm acc':>8}"]
    for s in result['singles']:
        d = s['duration_s']
        lines.append(f"{s['name']:<34}{s['truth']:<18}{d:6.1f}"
                     f"{10 * s['raw']['changes'] / d:11.1f}"
                     f"{10 * s['smoothed']['changes'] / d:10.1f}"
                     f"{100 * s['raw']['accuracy']:7.1f}%{100 * s['smoothed']['accuracy']:7.1f}%")
    lines.append(f"{'from -> to':<34}{'recognised':>11}{'raw delay s':>12}{'sm delay s':>11}")
    for p in result['pairs']:
        delays = [p[kind]['delay_s'] for kind in ('raw', 'smoothed')]
        lines.append(f"{p['from'] + ' -> ' + p['to']:<34}"
                     f"{'yes' if p['raw_share_after'] >= 0.5 else 'no':>11}"
                     + ''.join(f"{'-' if d is None else f'{d:.2f}':>{w}}"
                               for d, w in zip(delays, (12, 11))))
    lines.append(f"{'':<18}{'changes/10 s':>13}{'max/clip':>9}{'clips>1':>8}{'accuracy':>9}"
                 f"{'followed':>9}{'<=0.5 s':>8}{'median s':>9}{'max s':>7}"
                 f"{'recognised <=0.5 s':>19}{'other->unknown':>15}")
    for kind in ('raw', 'smoothed'):
        v = result['summary'][kind]
        lines.append(f"{kind:<18}{v['changes_per_10s']:13.2f}{v['max_changes_per_10s']:9.2f}"
                     f"{v['clips_over_1_per_10s']:8d}{100 * v['accuracy']:8.1f}%"
                     f"{v['followed']:>5d}/{v['pairs']:<3d}{v['within_0.5s']:8d}"
                     f"{v['median_delay_s']:9.2f}{v['max_delay_s']:7.2f}"
                     f"{v['recognised_within_0.5s']:>12d}/{v['recognised_pairs']:<6d}"
                     f"{100 * v['other_unknown']:14.1f}%")
    if result['sweep']:
        lines.append('sweep (smoothed): unknown threshold, switch_rate_hz evidence_interval_s '
                     'hysteresis -> '
                     'changes/10 s, max/clip, accuracy, followed <= 0.5 s, median delay s, '
                     'recognised <= 0.5 s, other -> unknown')
        for entry in result['sweep']:
            v, f = entry['summary']['smoothed'], entry['filter']
            lines.append(f"  {entry['unknown_threshold']:.3f} "
                         f"{f['switch_rate_hz']:6.3g} {f['evidence_interval_s']:6.3g} "
                         f"{f['hysteresis']:5.3g} -> "
                         f"{v['changes_per_10s']:6.2f} {v['max_changes_per_10s']:6.2f} "
                         f"{100 * v['accuracy']:6.1f}% {v['within_0.5s']:3d}/{v['pairs']:<3d}"
                         f"{v['median_delay_s']:6.2f} recognised "
                         f"{v['recognised_within_0.5s']}/{v['recognised_pairs']} "
                         f"{100 * v['other_unknown']:.1f}%")
        chosen = choose(result)
        lines.append('the rule (docs/studies/label_subjects.md) picks: ' + (
            'the defaults (none follows more changes within 0.5 s)' if chosen is None else
            f"unknown_target {chosen['unknown_target']} (threshold "
            f"{chosen['unknown_threshold']:.3f}), switch_rate_hz "
            f"{chosen['filter']['switch_rate_hz']:g}, evidence_interval_s "
            f"{chosen['filter']['evidence_interval_s']:g}, hysteresis "
            f"{chosen['filter']['hysteresis']:g}"))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run the label benchmark; print the tables; write --json."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', default='models/h_te_cmu.pt')
    parser.add_argument('--split', default='test', choices=('train', 'val', 'test'),
                        help='recordings replayed (choose filter settings on val)')
    parser.add_argument('--switch-rate-hz', type=float,
                        default=LabelFilterConfig.switch_rate_hz)
    parser.add_argument('--evidence-interval-s', type=float,
                        default=LabelFilterConfig.evidence_interval_s)
    parser.add_argument('--segment-s', type=float, default=5.0,
                        help='seconds of each recording in a two-action clip')
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    parser.add_argument('--max-seconds', type=float, default=0.0,
                        help='replay at most this much of each recording (0: all)')
    parser.add_argument('--sweep-rates-hz', type=float, nargs='*', default=[],
                        help='also score the filter at these switch rates ...')
    parser.add_argument('--sweep-intervals-s', type=float, nargs='*', default=[],
                        help='... and evidence intervals (every combination)')
    parser.add_argument('--sweep-hysteresis', type=float, nargs='*',
                        default=[LabelFilterConfig.hysteresis], help='... and hysteresis')
    parser.add_argument('--sweep-unknown-targets', type=float, nargs='*', default=[],
                        help="... at the thresholds that turn these shares of the split's "
                             "'other' frames unknown (default: the checkpoint's threshold)")
    parser.add_argument('--hysteresis', type=float, default=LabelFilterConfig.hysteresis)
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    cpu.use_cpu(1)
    ckpt = checkpoint.load(args.checkpoint)
    if ckpt.classifier is None:
        raise SystemExit(f'{args.checkpoint}: no action classifier (run motionte classifier)')
    sweep = [LabelFilterConfig(r, i, h) for r in args.sweep_rates_hz
             for i in args.sweep_intervals_s for h in args.sweep_hysteresis]
    result = run(ckpt, args.split, LabelFilterConfig(args.switch_rate_hz,
                                                     args.evidence_interval_s, args.hysteresis),
                 args.segment_s, data=data_arguments(training_config(ckpt).data, args),
                 max_seconds=args.max_seconds, sweep=sweep,
                 sweep_unknown_targets=args.sweep_unknown_targets)
    result['checkpoint'] = args.checkpoint
    result['chosen'] = choose(result) if sweep else None
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
