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
The package's own protocol: CMU data at 60 Hz, standard body, subject-disjoint test.

`motionte benchmark ours --checkpoint models/h_te_*.pt out/models/gru_cmu.pt
out/models/simlpe_cmu.pt [--config config/bench_ours.yaml] --json J --png P`

Every model is a `motionte train` checkpoint scored by evaluate.run, the
same code as `motionte evaluate`: MPJPE (mm, 23 joints, root excluded) at
80 ... 1000 ms on fixed, seeded windows of the test subjects (05, 09, 131),
averaged per action then over actions, with the zero- and constant-velocity
baselines always beside them.  The benchmark adds the issue's targets: the
best H-TE ahead of the GRU baseline from 320 ms on, and the best temporal
encoder (S-TE, C-TE or H-TE, any variant) ahead of the siMLPe-style
baseline at 560 and 1000 ms.
"""

import argparse
from typing import Any, Dict, Optional, Sequence

from motionte_ros.cli import report_user_error, user_errors
from motionte_ros.config import from_dict, load_yaml, write_json
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
from motionte_ros.training import evaluate
import numpy as np


def _best(results: Dict[str, Any], labels: Sequence[str]) -> Optional[str]:
    if not labels:
        return None
    return min(labels, key=lambda n: np.mean(list(results['models'][n]['average'].values())))


def targets(results: Dict[str, Any], model_names: Dict[str, str]) -> Dict[str, Any]:
    """
    Check the issue's targets on scored results; `model_names[label]` is a registry name.

    'met' and the margins (mm, positive = ahead) are those of the best
    candidate by its mean over horizons; 'met_by' lists every candidate
    (any H-TE, or any temporal encoder) that meets the target.
    """
    of = (lambda *kinds: [label for label, m in model_names.items() if m in kinds])
    horizons = results['config']['horizons_ms']
    avg = (lambda label: results['models'][label]['average'])
    gru, simlpe = _best(results, of('gru')), _best(results, of('simlpe'))
    encoders = of(*registry.TEMPORAL_ENCODERS)
    out: Dict[str, Any] = {'best_h_te': _best(results, of('h_te')),
                           'best_temporal_encoder': _best(results, encoders),
                           'gru': gru, 'simlpe': simlpe}
    checks = (('h_te_ahead_of_gru_from_320ms', of('h_te'), gru,
               [h for h in horizons if h >= 320]),
              ('best_te_ahead_of_simlpe_at_560_1000ms', encoders, simlpe,
               [h for h in horizons if h in (560, 1000)]))
    for key, candidates, baseline, late in checks:
        if not candidates or baseline is None:
            continue
        best = _best(results, candidates)
        ahead = (lambda label: all(avg(label)[h] < avg(baseline)[h] for h in late))
        out[key] = {'candidate': best, 'baseline': baseline, 'met': ahead(best),
                    'margin_mm': {h: avg(baseline)[h] - avg(best)[h] for h in late},
                    'met_by': [label for label in candidates if ahead(label)]}
    return out


def run(checkpoint_paths: Sequence, config: evaluate.EvalConfig = evaluate.EvalConfig(),
        progress: bool = False, windows=None, fps: Optional[float] = None) -> Dict[str, Any]:
    """Score the checkpoints and baselines with evaluate.run and check the targets."""
    results = evaluate.run(checkpoint_paths, config, windows=windows, fps=fps,
                           progress=progress)
    model_names = {label: checkpoint.read_raw(path)['model_name']
                   for label, path in results['checkpoints'].items()}
    model_names.update({name: name for name in registry.BASELINES})
    results['protocol'] = 'ours'
    results['model_names'] = model_names
    results['targets'] = targets(results, model_names)
    return results


def format_targets(found: Dict[str, Any]) -> str:
    """Return one line per target: met or not, with the margins in mm."""
    lines = []
    for key, value in found.items():
        if isinstance(value, dict):
            margins = ', '.join(f'{h} ms {m:+.1f}' for h, m in value['margin_mm'].items())
            lines.append(f"target {key}: {value['candidate']} vs {value['baseline']}: "
                         f"{'met' if value['met'] else 'NOT met'} (margin mm: {margins}); "
                         f"met by: {', '.join(value['met_by']) or 'none'}")
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte benchmark ours --checkpoint A.pt [B.pt ...] [--json J] [--png P]`."""
    parser = argparse.ArgumentParser(prog='motionte benchmark ours',
                                     description=__doc__.split('\n')[1])
    parser.add_argument('--checkpoint', nargs='+', required=True, help='checkpoint files')
    parser.add_argument('--config', help='evaluation YAML (evaluate.EvalConfig fields)')
    parser.add_argument('--json', help='write the results to this JSON file')
    parser.add_argument('--png', help='write the error-against-horizon figure here')
    args = parser.parse_args(argv)
    config = load_yaml(evaluate.EvalConfig, args.config) if args.config else \
        evaluate.EvalConfig()
    try:
        results = run(args.checkpoint, config, progress=True)
    except user_errors() as e:
        return report_user_error('motionte benchmark ours', e)
    from motionte_ros.data.dataset import DataConfig
    data = from_dict(DataConfig, results['config']['data'], where='data')
    print(f"ours: CMU at {data.fps:g} Hz, standard body, split {results['config']['split']} "
          f'(test subjects {list(data.test_subjects)})')
    print(evaluate.format_table(results))
    print(format_targets(results['targets']))
    if args.json:
        write_json(args.json, results)
    if args.png:
        from motionte_ros.training import plots
        plots.plot_error_vs_horizon({n: r['average'] for n, r in results['models'].items()},
                                    args.png, title='ours: CMU, 60 Hz, standard body')
    return 0
