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


"""The node benchmarks that docs/predictor.md shows run, shortened, and write their JSON."""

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
