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
Latency of Monte-Carlo dropout uncertainty against one deterministic forward pass.

    python bench/bench_mc_dropout.py --checkpoint models/h_te_cmu.pt [--json PATH]

For B bodies, times the deterministic forecast and N stochastic passes run
as one batched forward of B x N windows (models/uncertainty.py, as the
predictor calls it), on the CPU with the given threads.  Median and 90th
percentile over `--repeats` runs after warm-up, in milliseconds.
"""

import argparse
import json
from pathlib import Path
import sys
import tempfile
import time

from motionte_ros import cpu
from motionte_ros.models import checkpoint
from motionte_ros.models.uncertainty import mc_dropout_predict
import numpy as np
import torch


def _time_ms(function, repeats: int, warmup: int = 3):
    for _ in range(warmup):
        function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(1000.0 * (time.perf_counter() - start))
    return float(np.median(times)), float(np.percentile(times, 90))


def run(checkpoint_path, samples=(8, 32), bodies=(1, 4), threads: int = 1,
        repeats: int = 30) -> dict:
    """Return median and p90 latency (ms) of the forecast and of N MC passes per body count."""
    cpu.use_cpu(threads)
    ckpt = checkpoint.load(checkpoint_path)
    model = ckpt.model.eval()
    rows = []
    with torch.inference_mode():
        for b in bodies:
            x = torch.randn(b, ckpt.input_frames, 24, 3) * 0.1
            median, p90 = _time_ms(lambda: model(x), repeats)
            rows.append({'bodies': b, 'passes': 0, 'median_ms': median, 'p90_ms': p90})
            for n in samples:
                median, p90 = _time_ms(lambda: mc_dropout_predict(model, x, n), repeats)
                rows.append({'bodies': b, 'passes': n, 'median_ms': median, 'p90_ms': p90})
    parameters = sum(p.numel() for p in model.parameters())
    return {'checkpoint': str(checkpoint_path), 'model': ckpt.model_name,
            'parameters': int(parameters), 'threads': threads, 'repeats': repeats,
            'torch': torch.__version__, 'rows': rows}


def main(argv=None) -> int:
    """Print the latency table; optionally write it as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', help='checkpoint to time (default: a tiny H-TE)')
    parser.add_argument('--samples', type=int, nargs='+', default=[8, 32])
    parser.add_argument('--bodies', type=int, nargs='+', default=[1, 4])
    parser.add_argument('--threads', type=int, default=1)
    parser.add_argument('--repeats', type=int, default=30)
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    path = args.checkpoint
    if path is None:
        from motionte_ros.training.tiny import make_tiny_checkpoint
        path = make_tiny_checkpoint(Path(tempfile.mkdtemp()) / 'tiny.pt')
    result = run(path, args.samples, args.bodies, args.threads, args.repeats)
    print(f"{result['model']} ({result['parameters']} parameters), {result['threads']} "
          f"CPU thread(s), median of {result['repeats']}:")
    print(f"{'bodies':>6} {'MC passes':>9} {'median ms':>10} {'p90 ms':>8} {'x forecast':>10}")
    base = {r['bodies']: r['median_ms'] for r in result['rows'] if r['passes'] == 0}
    for r in result['rows']:
        print(f"{r['bodies']:6d} {r['passes'] or '-':>9} {r['median_ms']:10.2f} "
              f"{r['p90_ms']:8.2f} {r['median_ms'] / base[r['bodies']]:10.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
