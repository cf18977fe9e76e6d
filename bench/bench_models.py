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
Speed of the temporal encoders on the CPU: one window, batches, and training.

    python bench/bench_models.py [--threads 2] [--json out/bench_models.json]

For each model: the median latency of one window (B = 1, inference mode),
the throughput of batched inference (windows/s) and of training steps
(forward, backward and an SGD step with input dropout, windows/s).  Models
have their default (paper) sizes: 100 -> 100 frames of 24 joints;
`--output-dct-coefficients 20` times them with a DCT output head instead, and
`--configs config/train_h_te_modern.yaml ...` times the models those training
configs build (the shipped model's: 10 -> 100 frames, DCT head, gate).
"""

import argparse
import statistics
import sys
import time

from motionte_ros import cpu
from motionte_ros.body import skeleton
from motionte_ros.config import load_yaml, write_json
from motionte_ros.models import registry
from motionte_ros.training.train import prediction_loss, TrainConfig
import torch

TARGETS = {'single_ms': 0.3, 'batched_windows_per_s': 20000, 'train_windows_per_s': 5000}


def _timed(fn, repeats: int):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def bench(name: str, batch: int, train_batch: int, repeats: int,
          model_config: dict = None) -> dict:
    """Return the latency and throughputs of model `name` (registry config overrides)."""
    model = registry.build(name, model_config).eval()
    frames = model.input_frames
    one = 0.1 * torch.randn(1, frames, skeleton.NUM_JOINTS, 3)
    many = 0.1 * torch.randn(batch, frames, skeleton.NUM_JOINTS, 3)
    with torch.inference_mode():
        _timed(lambda: model(one), 50)  # warm-up
        single = _timed(lambda: model(one), repeats)
        model(many)
        batched = _timed(lambda: model(many), max(3, repeats // 200))
    model.train()
    opt = torch.optim.SGD(model.parameters(), lr=1e-3, momentum=0.9)
    x = 0.1 * torch.randn(train_batch, frames, skeleton.NUM_JOINTS, 3)
    y = 0.1 * torch.randn(train_batch, model.output_frames, skeleton.NUM_JOINTS, 3)

    def step():
        loss = prediction_loss(model(x), y, x[:, -1:], 0.0)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    step()
    steps = _timed(step, max(3, repeats // 200))
    return {'model': name, 'model_config': dict(model_config or {}), 'input_frames': frames,
            'parameters': sum(p.numel() for p in model.parameters()),
            'single_ms': 1000 * statistics.median(single),
            'single_p90_ms': 1000 * sorted(single)[int(0.9 * len(single))],
            'batched_windows_per_s': batch / statistics.median(batched),
            'train_windows_per_s': train_batch / statistics.median(steps)}


def main(argv=None) -> int:
    """Run the benchmark, print a table and optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--threads', type=int, default=2, help='CPU threads (torch)')
    parser.add_argument('--batch', type=int, default=1000, help='windows per batched call')
    parser.add_argument('--train-batch', type=int, default=400, help='windows per step')
    parser.add_argument('--repeats', type=int, default=1000, help='single-window calls')
    parser.add_argument('--models', nargs='+', default=list(registry.TEMPORAL_ENCODERS))
    parser.add_argument('--output-dct-coefficients', type=int, default=0,
                        help='DCT output head of K coefficients (0: output frames)')
    parser.add_argument('--configs', nargs='+', default=[],
                        help='time the models these training YAMLs build instead')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    cpu.use_cpu(args.threads)
    overrides = ({'residual': True, 'output_dct_coefficients': args.output_dct_coefficients}
                 if args.output_dct_coefficients else {})
    specs = [(m, overrides) for m in args.models]
    if args.configs:
        trains = [load_yaml(TrainConfig, path) for path in args.configs]
        specs = [(t.model, dict(t.model_config)) for t in trains]
    rows = [bench(m, args.batch, args.train_batch, args.repeats, config)
            for m, config in specs]
    print(f'{args.threads} CPU threads ({torch.get_num_threads()} in use); targets: '
          f"H-TE single < {TARGETS['single_ms']} ms, batched >= "
          f"{TARGETS['batched_windows_per_s']}/s, training >= "
          f"{TARGETS['train_windows_per_s']}/s")
    print(f"{'model':8} {'frames in':>9} {'params':>10} {'1 window ms':>12} {'p90 ms':>8} "
          f"{'batched win/s':>14} {'train win/s':>12}")
    for r in rows:
        print(f"{r['model']:8} {r['input_frames']:9d} {r['parameters']:10d} "
              f"{r['single_ms']:12.3f} "
              f"{r['single_p90_ms']:8.3f} {r['batched_windows_per_s']:14.0f} "
              f"{r['train_windows_per_s']:12.0f}")
    if args.json:
        write_json(args.json, {'threads': args.threads, 'batch': args.batch,
                               'train_batch': args.train_batch, 'targets': TARGETS,
                               'results': rows})
    return 0


if __name__ == '__main__':
    sys.exit(main())
