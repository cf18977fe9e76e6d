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
Latency of the predictor node over real DDS: input published -> forecast received.

Starts the node as its own process and publishes Skeleton messages from this
one (best-effort sensor-data QoS, as a tracker would), stamped with the
publish time; each forecast carries the stamp of the newest frame it used, so
its receive time minus its stamp is the input-to-forecast latency (one
machine, one system clock).  Receipt is measured twice: when this
process's callback runs (p50 ... max), and when the middleware took the
sample in (`arrival_*`, the `received_timestamp` of rclpy's MessageInfo),
which leaves out the time this single-threaded process spends publishing the
rest of a burst before it gets to the callbacks.  Scenarios: one body at 60
Hz and ten bodies at 30 Hz (all ten published together, as a tracker does
per camera frame), for each inference mode (in the input callback, or in the
predict-rate timer), and the transport floor: a relay without a model in the
node's place (latency_floor_node.py).  Also reports the node's own inference
time and resident memory.

    . .venv/env.sh && python bench/bench_latency.py --json build/bench_latency.json
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

from motionte_ros.config import write_json
import numpy as np

SCENARIOS = ((1, 60.0), (10, 30.0))  # (bodies, Hz)
MODES = ('callback', 'timer', 'floor')  # floor: latency_floor_node.py, no model


def _model_path(arg: str, folder: Path) -> Path:
    """Return the model to time: the given one, the shipped one, or a default-size H-TE."""
    if arg:
        return Path(arg)
    from motionte_ros import paths
    found = paths.shipped_model()
    if found is not None:
        return found
    # Untrained weights time exactly like trained ones of the same size; written by
    # a child process so that this one never imports torch (see run_scenario).
    path = folder / 'h_te_default_size.pt'
    subprocess.run([sys.executable, '-c', 'import sys; '
                    'from motionte_ros.models import checkpoint, registry; '
                    'checkpoint.save(sys.argv[1], '
                    "registry.build('h_te', {}), fps=60.0)", str(path)], check=True)
    print(f'no shipped model: timing an untrained default-size H-TE ({path})')
    return path


def run_scenario(model_path: Path, mode: str, bodies: int, rate_hz: float, duration_s: float,
                 warmup_s: float, num_threads: int, executor_name: str = 'single',
                 node_params=()) -> dict:
    """Run one node process and one publisher; return latency percentiles and node figures."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy
    from diagnostic_msgs.msg import DiagnosticArray
    from motionte_ros.body import skeleton
    from motionte_ros.memory import process_memory_mb
    from motionte_ros.msg import MotionForecast, Skeleton
    from motionte_ros.ros import conversions as conv

    if mode == 'floor':  # the transport alone: a relay without a model
        args = [sys.executable, str(Path(__file__).with_name('latency_floor_node.py'))]
    else:
        args = [sys.executable, '-m', 'motionte_ros.ros.predictor_node', '--ros-args',
                '-p', f'model_path:={model_path}', '-p', 'input_topic:=/bench/skeletons',
                '-p', f'infer_on_input:={"true" if mode == "callback" else "false"}',
                '-p', f'num_threads:={num_threads}', '-p', f'predict_rate_hz:={rate_hz}']
        for param in node_params:
            args += ['-p', param]
    node_proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 env=dict(os.environ, MOTIONTE_EXECUTOR=executor_name))
    rclpy.init()
    node = rclpy.create_node('latency_bench')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    pub = node.create_publisher(Skeleton, '/bench/skeletons', qos_profile_sensor_data)
    reliable = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
    latencies_ms, arrivals_ms = [], []
    diagnostics = {}
    started = {'t': None}

    def on_forecast(msg, info):
        if started['t'] is not None and time.monotonic() - started['t'] > warmup_s:
            now_ns = node.get_clock().now().nanoseconds
            stamp_ns = conv.time_to_ns(msg.header.stamp)
            latencies_ms.append((now_ns - stamp_ns) / 1e6)
            if info['received_timestamp']:  # 0 where the middleware does not set it
                arrivals_ms.append((info['received_timestamp'] - stamp_ns) / 1e6)

    def on_diagnostics(msg):
        for status in msg.status:
            if status.name.endswith('predictor'):
                diagnostics.update({kv.key: kv.value for kv in status.values})

    node.create_subscription(MotionForecast, '/motion_predictor/forecast', on_forecast,
                             reliable)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    rng = np.random.default_rng(0)
    amp = rng.uniform(0.02, 0.1, size=(bodies, 24, 3))
    rest = skeleton.rest_pose_m() + [0.0, 0.0, 0.9]
    offsets = np.array([[2.0 * b, 0.0, 0.0] for b in range(bodies)])

    def publish_tick():
        t = time.monotonic()
        for b in range(bodies):
            pose = rest + offsets[b] + amp[b] * np.sin(2 * np.pi * 0.8 * t)
            msg = conv.skeleton_to_msg(node.get_clock().now().nanoseconds, 'world', str(b),
                                       skeleton.JOINT_NAMES, pose)
            pub.publish(msg)

    try:
        deadline = time.monotonic() + 60.0
        while pub.get_subscription_count() == 0 or not diagnostics:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() < deadline, 'the predictor node did not come up'
            assert node_proc.poll() is None, 'the predictor node exited'
        node.create_timer(1.0 / rate_hz, publish_tick)
        started['t'] = time.monotonic()
        end = started['t'] + warmup_s + duration_s
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        # This process publishes without importing torch, so the node shares no
        # torch library pages with it: the node's RSS is what it alone holds.
        memory = process_memory_mb(node_proc.pid, pss=True)
        diag_deadline = time.monotonic() + 1.5  # one more diagnostics message
        while time.monotonic() < diag_deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
        node_proc.send_signal(signal.SIGTERM)
        node_proc.wait(timeout=20)
    lat, arrival = np.array(latencies_ms), np.array(arrivals_ms)
    expected = bodies * rate_hz * duration_s
    inference_p50 = float(diagnostics.get('inference_ms_p50', 'nan'))
    p50 = float(np.percentile(lat, 50)) if lat.size else float('nan')
    return {
        'mode': mode, 'executor': executor_name, 'bodies': bodies, 'rate_hz': rate_hz,
        'forecasts': int(lat.size),
        'forecasts_expected': int(expected),
        'p50_ms': p50,
        'p90_ms': float(np.percentile(lat, 90)) if lat.size else float('nan'),
        'p99_ms': float(np.percentile(lat, 99)) if lat.size else float('nan'),
        'max_ms': float(lat.max()) if lat.size else float('nan'),
        'arrival_p50_ms': float(np.percentile(arrival, 50)) if arrival.size else float('nan'),
        'arrival_p99_ms': float(np.percentile(arrival, 99)) if arrival.size else float('nan'),
        'node_inference_p50_ms': inference_p50,
        'node_input_to_publish_p50_ms': float(diagnostics.get('input_to_publish_ms_p50',
                                                              'nan')),
        'node_input_to_publish_p99_ms': float(diagnostics.get('input_to_publish_ms_p99',
                                                              'nan')),
        'inference_share_of_p50': inference_p50 / p50 if lat.size else float('nan'),
        'node_forecasts_per_batch': (
            float(diagnostics['forecasts']) / float(diagnostics['batches'])
            if float(diagnostics.get('batches', 0)) else float('nan')),
        'node_rss_mb': memory['rss_mb'], 'node_peak_rss_mb': memory['peak_rss_mb'],
        'node_pss_mb': memory['pss_mb'],
        'node_exit_code': node_proc.returncode,
    }


def main(argv=None) -> int:
    """Run every scenario and mode; print a table and optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', default='', help='checkpoint (default: the shipped one)')
    parser.add_argument('--duration-s', type=float, default=10.0, help='measured seconds')
    parser.add_argument('--warmup-s', type=float, default=2.0, help='ignored first seconds')
    parser.add_argument('--num-threads', type=int, default=1, help="the node's torch threads")
    parser.add_argument('--modes', default=','.join(MODES), help='callback,timer,floor')
    parser.add_argument('--runs', type=int, default=1,
                        help='runs of every scenario (the spread between runs on a shared '
                        'machine is larger than within one)')
    parser.add_argument('--executors', default='single',
                        help="the node's executors to compare: single,events "
                        '($MOTIONTE_EXECUTOR of the node process)')
    parser.add_argument('--node-params', nargs='*', default=[], metavar='NAME:=VALUE',
                        help='more predictor parameters, e.g. blend:=false')
    parser.add_argument('--json', type=Path, help='write the results here')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    with tempfile.TemporaryDirectory() as tmp:
        model_path = _model_path(args.model, Path(tmp))
        results = [{**run_scenario(model_path, mode, bodies, rate, args.duration_s,
                                   args.warmup_s, args.num_threads, executor,
                                   args.node_params), 'run': run}
                   for run in range(args.runs)
                   for mode in args.modes.split(',') for bodies, rate in SCENARIOS
                   for executor in args.executors.split(',')]
    header = (f'{"run":>3s} {"mode":9s} {"exec":6s} {"bodies":>6s} {"Hz":>5s} {"n":>6s} '
              f'{"p50 ms":>7s} '
              f'{"p90 ms":>7s} {"p99 ms":>7s} {"max ms":>7s} {"arr p50":>7s} {"arr p99":>7s} '
              f'{"infer ms":>8s} {"share":>6s} {"RSS MB":>7s}')
    print(f'model: {model_path}, node torch threads: {args.num_threads}')
    print(header)
    for r in results:
        print(f'{r["run"]:3d} {r["mode"]:9s} {r["executor"]:6s} {r["bodies"]:6d} '
              f'{r["rate_hz"]:5.0f} '
              f'{r["forecasts"]:6d} {r["p50_ms"]:7.2f} {r["p90_ms"]:7.2f} {r["p99_ms"]:7.2f} '
              f'{r["max_ms"]:7.2f} {r["arrival_p50_ms"]:7.2f} {r["arrival_p99_ms"]:7.2f} '
              f'{r["node_inference_p50_ms"]:8.2f} '
              f'{r["inference_share_of_p50"]:6.0%} {r["node_rss_mb"]:7.0f}')
    summary = _median_over_runs(results)
    if args.runs > 1:
        print(f'median over {args.runs} runs:')
        for key, r in summary.items():
            print(f'    {key}: p50 {r["p50_ms"]:.2f} ms, p99 {r["p99_ms"]:.2f} ms '
                  f'(p99 of the runs {r["p99_ms_min"]:.2f}-{r["p99_ms_max"]:.2f}); '
                  f'at arrival p50 {r["arrival_p50_ms"]:.2f}, p99 {r["arrival_p99_ms"]:.2f}')
    if args.json:
        write_json(args.json, {'model': str(model_path), 'num_threads': args.num_threads,
                               'runs': args.runs, 'results': results,
                               'median_over_runs': summary})
    return 0


def _median_over_runs(results) -> dict:
    """Per mode and scenario: the median p50 and p99 over the runs, and the p99 range."""
    grouped = {}
    for r in results:
        grouped.setdefault(f'{r["mode"]} {r["executor"]} {r["bodies"]}x{r["rate_hz"]:.0f}Hz',
                           []).append(r)
    summary = {}
    for key, runs in grouped.items():
        p99 = [r['p99_ms'] for r in runs]
        median = (lambda key: float(np.median([r[key] for r in runs])))
        summary[key] = {'p50_ms': median('p50_ms'), 'p99_ms': float(np.median(p99)),
                        'p99_ms_min': float(min(p99)), 'p99_ms_max': float(max(p99)),
                        'arrival_p50_ms': median('arrival_p50_ms'),
                        'arrival_p99_ms': median('arrival_p99_ms'), 'runs': len(runs)}
    return summary


if __name__ == '__main__':
    sys.exit(main())
