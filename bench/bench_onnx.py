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
ONNX Runtime against torch as the node's inference backend: forecasts, start-up, latency, RSS.

Exports the checkpoint's model (forecast and every feature layer the node
publishes, dynamic batch) to ONNX, then measures, with one CPU thread each:
the largest difference between the two backends' forecasts and features on
real-shaped windows; start-up in fresh processes (import the runtime, load
the model, first forward pass; wall and CPU time, resident memory); and the
per-window latency of a batch of 1 and of 10, both backends interleaved in
one process.  Needs `pip install onnxruntime onnx onnxscript` (not a
requirement of the package: see docs/studies/onnx.md for the decision).

    . .venv/env.sh && python bench/bench_onnx.py --json build/bench_onnx.json
"""

import argparse
import json
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

# One fresh interpreter per backend: start-up as the node would pay it.
STARTUP_CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter(); c0 = time.process_time()
backend, model, onnx_path, frames = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
import numpy as np
x = np.zeros((1, frames, 24, 3), np.float32)
if backend == 'torch':
    import torch
    torch.set_num_threads(1)
    t_import = time.perf_counter()
    from motionte_ros.models import checkpoint
    net = checkpoint.load(model).model.eval()
    t_load = time.perf_counter()
    with torch.inference_mode():
        net.forward_with_features(torch.from_numpy(x), dropout=False)
else:
    import onnxruntime as ort
    t_import = time.perf_counter()
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    session = ort.InferenceSession(onnx_path, options, providers=['CPUExecutionProvider'])
    t_load = time.perf_counter()
    session.run(None, {'x': x})
t_first = time.perf_counter()
rss = [l for l in open('/proc/self/status') if l.startswith('VmRSS')][0].split()[1]
print(json.dumps({'import_s': t_import - t0, 'load_s': t_load - t_import,
                  'first_forward_s': t_first - t_load, 'total_s': t_first - t0,
                  'cpu_s': time.process_time() - c0, 'rss_mb': int(rss) / 1024}))
"""


def export(model_path: Path, onnx_path: Path, layers):
    """Export forecast + `layers` features to ONNX (batch dimension dynamic)."""
    import torch
    from motionte_ros.models import checkpoint
    loaded = checkpoint.load(model_path)
    net = loaded.model.eval()

    class Wrapped(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.net = net

        def forward(self, x):
            out, feats = self.net.forward_with_features(x, dropout=False)
            return (out,) + tuple(feats[name] for name in layers)

    x = torch.zeros(2, loaded.input_frames, 24, 3)
    torch.onnx.export(Wrapped(), (x,), str(onnx_path), input_names=['x'],
                      output_names=['forecast', *layers],
                      dynamic_axes={'x': {0: 'batch'}}, dynamo=False)
    return loaded


def main(argv=None) -> int:
    """Export, compare, time; print a table and optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', default='', help='checkpoint (default: the shipped one)')
    parser.add_argument('--calls', type=int, default=2000, help='timed calls per batch size')
    parser.add_argument('--startup-runs', type=int, default=3, help='fresh processes each')
    parser.add_argument('--json', type=Path, help='write the results here')
    args = parser.parse_args(argv)
    import onnxruntime as ort
    import torch
    from motionte_ros import paths
    torch.set_num_threads(1)
    model = Path(args.model) if args.model else paths.shipped_model()
    tmp = Path(tempfile.mkdtemp())
    onnx_path = tmp / 'model.onnx'
    loaded = export(model, onnx_path, tuple(dict.fromkeys(('bottleneck', loaded_feature(model)))))
    frames = loaded.input_frames
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    session = ort.InferenceSession(str(onnx_path), options, providers=['CPUExecutionProvider'])
    net = loaded.model.eval()
    rng = np.random.default_rng(0)
    result = {'model': str(model), 'onnxruntime': ort.__version__, 'torch': torch.__version__}
    # Same forecasts: random windows of the training scale (metres, root-relative).
    worst = {'forecast': 0.0, 'features': 0.0}
    for batch in (1, 3, 10):
        x = (rng.standard_normal((batch, frames, 24, 3)) * 0.3).astype(np.float32)
        with torch.inference_mode():
            out, feats = net.forward_with_features(torch.from_numpy(x), dropout=False)
        ort_out = session.run(None, {'x': x})
        worst['forecast'] = max(worst['forecast'], float(np.abs(ort_out[0] - out.numpy()).max()))
        worst['features'] = max(worst['features'], float(np.abs(
            ort_out[1] - feats['bottleneck'].numpy()).max()))
    result['max_abs_difference'] = worst
    # Per-window latency, interleaved so both see the same load.
    latency = {}
    for batch in (1, 10):
        x = (rng.standard_normal((batch, frames, 24, 3)) * 0.3).astype(np.float32)
        xt = torch.from_numpy(x)
        times = {'torch': [], 'onnxruntime': []}
        for _ in range(args.calls):
            start = time.perf_counter()
            with torch.inference_mode():
                net.forward_with_features(xt, dropout=False)
            times['torch'].append(time.perf_counter() - start)
            start = time.perf_counter()
            session.run(None, {'x': x})
            times['onnxruntime'].append(time.perf_counter() - start)
        latency[f'batch{batch}'] = {
            name: {'p50_ms': float(np.percentile(t, 50) * 1e3),
                   'p99_ms': float(np.percentile(t, 99) * 1e3)} for name, t in times.items()}
    result['latency'] = latency
    startup = {}
    for backend in ('torch', 'onnxruntime'):
        runs = []
        for _ in range(args.startup_runs):
            done = subprocess.run([sys.executable, '-c', STARTUP_CHILD, backend, str(model),
                                   str(onnx_path), str(frames)], check=True,
                                  capture_output=True, text=True)
            runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
        startup[backend] = {key: float(np.median([r[key] for r in runs])) for key in runs[0]}
    result['startup_median'] = startup
    print(f'model {model}: onnxruntime {ort.__version__}, torch {torch.__version__}')
    print(f'max |onnx - torch|: forecast {worst["forecast"]:.2e} m, '
          f'features {worst["features"]:.2e}')
    print(f'{"latency":10s} {"torch p50":>10s} {"ort p50":>8s} {"ratio":>6s} '
          f'{"torch p99":>10s} {"ort p99":>8s} {"ratio":>6s}')
    for key, row in latency.items():
        t, o = row['torch'], row['onnxruntime']
        print(f'{key:10s} {t["p50_ms"]:10.3f} {o["p50_ms"]:8.3f} '
              f'{o["p50_ms"] / t["p50_ms"]:6.2f} {t["p99_ms"]:10.3f} {o["p99_ms"]:8.3f} '
              f'{o["p99_ms"] / t["p99_ms"]:6.2f}')
    print(f'{"start-up":12s} {"import s":>8s} {"load s":>7s} {"first s":>7s} {"total s":>7s} '
          f'{"CPU s":>6s} {"RSS MB":>7s}')
    for backend, s in startup.items():
        print(f'{backend:12s} {s["import_s"]:8.2f} {s["load_s"]:7.3f} '
              f'{s["first_forward_s"]:7.3f} {s["total_s"]:7.2f} {s["cpu_s"]:6.2f} '
              f'{s["rss_mb"]:7.0f}')
    if args.json:
        from motionte_ros.config import write_json
        write_json(args.json, result)
    return 0


def loaded_feature(model: Path) -> str:
    """Return the encoder feature the checkpoint's classifier reads."""
    from motionte_ros.models import checkpoint
    return checkpoint.load(model).classifier_feature


if __name__ == '__main__':
    sys.exit(main())
