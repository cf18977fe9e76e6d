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
The bench scripts run, shortened, and write their JSON.

The node benchmarks that docs/node.md shows; and every script that reads
data, with `--data` and `--test-subjects` as `motionte evaluate` takes them
(data.dataset.add_data_arguments), on a small data root written here.
"""

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

BENCH = Path(__file__).resolve().parents[1] / 'bench'
# script, shortened arguments, keys its JSON must hold
CASES = [
    ('bench_startup.py', ['--runs', '1'], ('end_to_end_median', 'breakdown_median')),
    ('bench_lifecycle_cpu.py', ['--duration-s', '1.5'], ('states',)),
    ('bench_flood.py', ['--duration-s', '1.5', '--warmup-s', '0.5'], ('results',)),
    ('bench_latency.py', ['--duration-s', '1.5', '--warmup-s', '0.5', '--modes', 'callback',
                          '--executors', 'single,events'], ('runs',)),
    ('bench_onnx.py', ['--calls', '20', '--startup-runs', '1'], ('max_abs_difference',)),
]


@pytest.mark.slow
@pytest.mark.parametrize('script, args, keys', CASES, ids=[c[0] for c in CASES])
def test_bench_runs_shortened_and_writes_json(tmp_path, script, args, keys):
    out = tmp_path / 'bench.json'
    done = subprocess.run([sys.executable, str(BENCH / script), *args, '--json', str(out)],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    result = json.loads(out.read_text())
    missing = [k for k in keys if k not in result]
    assert not missing, (missing, sorted(result))
    if script == 'bench_onnx.py':
        assert result['max_abs_difference']['forecast'] < 1e-4  # same forecasts, metres


# script, its arguments besides --data/--test-subjects/--json ('CKPT': a checkpoint of the
# shipped model's shape), and how to read the recordings it scored from its JSON
DATA_CASES = [
    ('bench_labels.py', ['--checkpoint', 'CKPT', '--max-seconds', '2'],
     lambda r: [s['name'] for s in r['singles']]),
    ('bench_coverage.py', ['--checkpoint', 'CKPT', '--samples', '2', '--stride-frames', '30',
                           '--max-seconds', '3'],
     lambda r: [s['name'] for s in r['per_recording']]),
    ('bench_predictor_policies.py', ['--model', 'CKPT', '--stride', '30', '--starts', '2'],
     lambda r: [Path(t).stem for t in r['trials']]),
    ('bench_data.py', [], lambda r: [f'{s}_' for s in r['config']['test_subjects']]),
    ('up_axis_angles.py', [], lambda r: [row['trial'] for row in r['rows']]),
    ('bench_blend.py', ['--checkpoint', 'CKPT', '--skip-s', '0.5'],
     lambda r: list(r['runs'][0]['sets']['split test']['per_recording_mm'])),
]


@pytest.fixture(scope='module')
def small_data_root(tmp_path_factory):
    from test_doc_commands import write_data_root  # subjects 02 and 05 test, 35 validates
    return write_data_root(tmp_path_factory.mktemp('small_data'))


@pytest.mark.slow
@pytest.mark.parametrize('script, args, scored', DATA_CASES, ids=[c[0] for c in DATA_CASES])
def test_data_bench_takes_data_and_test_subjects_as_evaluate_does(
        tmp_path, small_data_root, shipped_shape_checkpoint, script, args, scored):
    out = tmp_path / 'bench.json'
    args = [str(shipped_shape_checkpoint) if a == 'CKPT' else a for a in args]
    # Subject 35 is the data root's validation subject: scored only because it is named.
    done = subprocess.run([sys.executable, str(BENCH / script), *args, '--data',
                           str(small_data_root), '--test-subjects', '35', '--json', str(out)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    names = scored(json.loads(out.read_text()))
    assert names and all('35_' in name for name in names), names
    missing = subprocess.run([sys.executable, str(BENCH / script), *args, '--data',
                              str(tmp_path / 'nowhere')], capture_output=True, text=True,
                             timeout=300, cwd=tmp_path)
    assert missing.returncode != 0 and 'nowhere' in missing.stderr, missing.stderr[-2000:]


def test_data_arguments_apply_the_root_and_move_test_subjects_out_of_validation(tmp_path):
    import argparse
    from motionte_ros.data.dataset import add_data_arguments, data_arguments, DataConfig
    parser = argparse.ArgumentParser()
    add_data_arguments(parser)
    args = parser.parse_args(['--data', str(tmp_path), '--test-subjects', '35', '16'])
    data = data_arguments({'val_subjects': ('01', '35'), 'fps': 30.0}, args)
    assert data == {'data_root': str(tmp_path), 'test_subjects': ('35', '16'),
                    'val_subjects': ('01',), 'fps': 30.0}
    assert DataConfig(**data).test_subjects == ('35', '16')
    assert data_arguments({'fps': 30.0}, parser.parse_args([])) == {'fps': 30.0}
    with pytest.raises(FileNotFoundError, match='--data .*nowhere: no such folder'):
        data_arguments({}, parser.parse_args(['--data', str(tmp_path / 'nowhere')]))
