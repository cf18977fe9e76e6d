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
Time of one `Predictor.step` for 1 and 10 bodies, without ROS: resampling, model, outputs.

    python bench/bench_predictor_step.py [--model PATH] [--blend off] \
        --json out/bench_predictor_step.json

Every body gets one new frame at 30 Hz before each step, as from a tracker.
Each case runs twice: as a tight loop (warm caches: the pure core's own
cost) and with the process asleep for --idle-ms before each frame, as the
node sleeps between frames, which is what the node's inference sees.  One
body is also timed asleep and then, before its frame, busy for 2 ms (a
clock that slows down when idle speeds up again) or running one untimed
forward pass of the model (which reloads what the sleep lost from the
caches): which of the two removes the idle penalty tells its cause.  Not
the node's latency (bench/bench_latency.py).  Classification and bottleneck
features are on, as in the node's defaults; one torch thread.
"""

import argparse
import statistics
import sys
import time

from motionte_ros import cpu, paths
from motionte_ros.body import skeleton
from motionte_ros.config import write_json
from motionte_ros.models import checkpoint
from motionte_ros.online.predictor import Predictor, PredictorConfig
import numpy as np
import torch

NS_PER_FRAME = 33_333_333  # 30 Hz


def _spin(seconds: float) -> None:
    """Keep the core busy for `seconds`."""
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        pass


def time_steps(loaded, bodies: int, steps: int, idle_s: float = 0.0,
               after_wake: str = 'nothing', blend: bool = True) -> dict:
    """
    Return the median and p90 ms of `steps` steps of `bodies` bodies after a full window.

    `after_wake` runs after the sleep, before the frame, untimed: 'nothing',
    'spin 2 ms' or 'one forward pass'.
    """
    model = loaded.model
    blank_window = torch.zeros(1, model.input_frames, model.num_joints, 3)
    before_frame = {
        'nothing': lambda: None,
        'spin 2 ms': lambda: _spin(2e-3),
        'one forward pass': lambda: model.forward_with_features(blank_window, dropout=False),
    }[after_wake]
    predictor = Predictor(loaded, PredictorConfig(classify=loaded.classifier is not None,
                                                  feature_layers=('bottleneck',), blend=blend))
    rng = np.random.default_rng(0)
    poses = skeleton.rest_pose_m() + rng.normal(scale=0.02, size=(bodies, 24, 3))
    stamp_ns = 1_700_000_000_000_000_000
    times_s, inference_s, add_s = [], [], []
    for i in range(60 + steps):  # 2 s of warm-up fills every window
        if idle_s and i >= 60:
            time.sleep(idle_s)
            with torch.inference_mode():
                before_frame()
        stamp_ns += NS_PER_FRAME
        added = time.perf_counter()
        for b in range(bodies):
            pose = poses[b] + 0.05 * np.sin(0.2 * i + b)
            predictor.add_frame(str(b), stamp_ns, 'world', skeleton.JOINT_NAMES, pose,
                                now_ns=stamp_ns)
        start = time.perf_counter()
        outputs = predictor.step(stamp_ns)
        if i >= 60:
            assert len(outputs) == bodies
            times_s.append(time.perf_counter() - start)
            add_s.append(start - added)
            inference_s.append(predictor.last_inference_s)
    ordered = sorted(times_s)
    return {'bodies': bodies, 'steps': steps, 'idle_ms': 1e3 * idle_s, 'after_wake': after_wake,
            'step_ms_median': 1e3 * statistics.median(times_s),
            'step_ms_p90': 1e3 * ordered[int(0.9 * len(ordered))],
            'inference_ms_median': 1e3 * statistics.median(inference_s),
            'add_frames_ms_median': 1e3 * statistics.median(add_s), 'blend': blend}


def main(argv=None) -> int:
    """Time the steps, print a table and optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', default='', help='checkpoint (default: the shipped one)')
    parser.add_argument('--steps', type=int, default=300, help='timed steps per case')
    parser.add_argument('--idle-ms', type=float, default=16.7,
                        help='sleep before each frame in the second run of each case')
    parser.add_argument('--blend', choices=('on', 'off'), default='on',
                        help="the Predictor's per-body expert blend (default on, as the node)")
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    cpu.use_cpu(1)
    path = args.model or paths.shipped_model()
    if not path:
        print('no shipped model: pass --model PATH', file=sys.stderr)
        return 1
    loaded = checkpoint.load(path)
    blend = args.blend == 'on'
    rows = [time_steps(loaded, bodies, args.steps, idle_ms / 1e3, blend=blend)
            for bodies in (1, 10) for idle_ms in (0.0, args.idle_ms)]
    if args.idle_ms:
        rows += [time_steps(loaded, 1, args.steps, args.idle_ms / 1e3, after_wake, blend)
                 for after_wake in ('spin 2 ms', 'one forward pass')]
    print(f'model: {path}, 1 torch thread, blend {args.blend}; idle: ms asleep before each '
          'frame (0: warm caches)')
    print(f"{'bodies':>6} {'idle ms':>7} {'then, untimed':>16} {'step ms':>8} {'p90 ms':>7} "
          f"{'of it inference ms':>19} {'add_frame ms':>13}")
    for r in rows:
        print(f"{r['bodies']:6d} {r['idle_ms']:7.1f} {r['after_wake']:>16} "
              f"{r['step_ms_median']:8.3f} {r['step_ms_p90']:7.3f} "
              f"{r['inference_ms_median']:19.3f} {r['add_frames_ms_median']:13.3f}")
    if args.json:
        write_json(args.json, {'model': str(path), 'results': rows})
    return 0


if __name__ == '__main__':
    sys.exit(main())
