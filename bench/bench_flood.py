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
A real body beside floods: its forecast rate, latency and the node's RSS, over real DDS.

Each scenario starts a fresh predictor node process (the shipped model,
default parameters) and streams one real body at 60 Hz from this process,
stamped at publish time; after a warm-up the attack runs beside it for the
measured seconds.  Scenarios: `baseline` (no attack), `body_ids` (new
body_ids at 1 kHz, max_bodies 10), `name_churn` (10,000-joint messages with
new joint names each, 20 Hz) and `rate` (one more body at 1 kHz).  Reported:
the real body's forecasts per second and their ratio to the baseline of the
same run, latency (forecast received minus the frame's stamp) p50 and p99,
the node's RSS and peak RSS at the end, and the node's drop counters.

    . .venv/env.sh && python bench/bench_flood.py --json build/bench_flood.json
"""

import argparse
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

from motionte_ros.config import write_json
import numpy as np

SCENARIOS = ('baseline', 'body_ids', 'name_churn', 'rate')
RATES_HZ = {'baseline': 0.0, 'body_ids': 1000.0, 'name_churn': 20.0, 'rate': 1000.0}
REAL_HZ = 60.0


def _attack(scenario: str, count: int, stamp_ns: int) -> list:
    """Return `count` serialized Skeleton messages of the attack (built before it starts)."""
    from motionte_ros.body import skeleton
    from motionte_ros.ros import conversions as conv
    from rclpy.serialization import serialize_message
    names, pose = skeleton.JOINT_NAMES, skeleton.rest_pose_m() + [3.0, 0.0, 0.9]
    if scenario == 'body_ids':
        return [serialize_message(conv.skeleton_to_msg(stamp_ns, 'world', f'flood{i}', names,
                                                       pose)) for i in range(count)]
    if scenario == 'rate':  # one body, a frame every millisecond
        return [serialize_message(conv.skeleton_to_msg(stamp_ns + i * 1_000_000, 'world',
                                                       'fast', names, pose))
                for i in range(count)]
    msg = conv.skeleton_to_msg(stamp_ns, 'world', 'churn', names + ('x',) * 9976,
                               np.vstack([pose, np.zeros((9976, 3))]))
    out = []
    for i in range(count):  # 10,000 joint names, new in every message
        msg.joint_names = list(names) + [f'j{i}_{k}' for k in range(9976)]
        out.append(serialize_message(msg))
    return out


def run_scenario(model_path: Path, scenario: str, duration_s: float, warmup_s: float) -> dict:
    """Run one node process beside one real body and one attack; return its figures."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy
    from diagnostic_msgs.msg import DiagnosticArray
    from motionte_ros.body import skeleton
    from motionte_ros.memory import process_memory_mb
    from motionte_ros.msg import MotionForecast, Skeleton
    from motionte_ros.ros import conversions as conv

    args = [sys.executable, '-m', 'motionte_ros.ros.predictor_node', '--ros-args',
            '-p', f'model_path:={model_path}', '-p', 'input_topic:=/bench/skeletons']
    node_proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node('flood_bench')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    pub = node.create_publisher(Skeleton, '/bench/skeletons', qos_profile_sensor_data)
    latencies_ms, diagnostics, window = [], {}, {'start': None, 'end': None}

    def on_forecast(msg):
        now_ns = node.get_clock().now().nanoseconds
        if msg.body_id == 'real' and window['start'] is not None and window['end'] is None:
            latencies_ms.append((now_ns - conv.time_to_ns(msg.header.stamp)) / 1e6)

    def on_diagnostics(msg):
        for status in msg.status:
            if status.name.endswith('predictor'):
                diagnostics.update({kv.key: kv.value for kv in status.values})

    reliable = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
    node.create_subscription(MotionForecast, '/motion_predictor/forecast', on_forecast,
                             reliable)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    rate_hz = RATES_HZ[scenario]
    attack = _attack(scenario, int(rate_hz * duration_s), node.get_clock().now().nanoseconds)
    amp = np.random.default_rng(0).uniform(0.02, 0.1, size=(24, 3))
    rest = skeleton.rest_pose_m() + [0.0, 0.0, 0.9]
    sent = {'real': 0, 'attack': 0}
    try:
        deadline = time.monotonic() + 60.0
        while pub.get_subscription_count() == 0 or not diagnostics:
            executor.spin_once(timeout_sec=0.05)
            assert time.monotonic() < deadline, 'the predictor node did not come up'
            assert node_proc.poll() is None, 'the predictor node exited'
        start_s = time.monotonic()
        attack_start_s = start_s + warmup_s
        end_s = attack_start_s + duration_s
        while True:
            real_due_s = start_s + sent['real'] / REAL_HZ
            attack_due_s = (attack_start_s + sent['attack'] / rate_hz
                            if rate_hz and sent['attack'] < len(attack) else math.inf)
            due_s = min(real_due_s, attack_due_s)
            if due_s > end_s:
                break
            if window['start'] is None and due_s >= attack_start_s:
                window['start'] = time.monotonic()
            wait_s = due_s - time.monotonic()
            if wait_s > 0:
                executor.spin_once(timeout_sec=wait_s)
            elif attack_due_s < real_due_s:
                pub.publish(attack[sent['attack']])
                sent['attack'] += 1
            else:
                pose = rest + amp * np.sin(2 * np.pi * 0.8 * time.monotonic())
                pub.publish(conv.skeleton_to_msg(node.get_clock().now().nanoseconds, 'world',
                                                 'real', skeleton.JOINT_NAMES, pose))
                sent['real'] += 1
        window['end'] = time.monotonic()
        memory = process_memory_mb(node_proc.pid)
        diag_deadline = time.monotonic() + 1.5  # one more diagnostics message
        while time.monotonic() < diag_deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
        node_proc.send_signal(signal.SIGTERM)
        node_proc.wait(timeout=20)
    lat = np.array(latencies_ms)
    measured_s = window['end'] - window['start']
    return {
        'scenario': scenario, 'attack_hz': rate_hz, 'attack_messages': sent['attack'],
        'measured_s': measured_s,
        'real_forecast_hz': lat.size / measured_s,
        'p50_ms': float(np.percentile(lat, 50)) if lat.size else math.nan,
        'p99_ms': float(np.percentile(lat, 99)) if lat.size else math.nan,
        'node_rss_mb': memory['rss_mb'], 'node_peak_rss_mb': memory['peak_rss_mb'],
        'drops': {k: int(v) for k, v in diagnostics.items() if k.startswith('drop/')},
        'bodies_evicted': int(diagnostics.get('bodies_evicted', 0)),
        'node_exit_code': node_proc.returncode,
    }


def main(argv=None) -> int:
    """Run every scenario; print a table and optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', default='', help='checkpoint (default: the shipped one)')
    parser.add_argument('--duration-s', type=float, default=10.0, help='seconds of attack')
    parser.add_argument('--warmup-s', type=float, default=2.0, help='real body alone first')
    parser.add_argument('--scenarios', default=','.join(SCENARIOS), help=','.join(SCENARIOS))
    parser.add_argument('--json', type=Path, help='write the results here')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    scenarios = args.scenarios.split(',')
    unknown = sorted(set(scenarios) - set(SCENARIOS))
    if unknown:
        parser.error(f'--scenarios: unknown {unknown}; choose from {SCENARIOS}')
    with tempfile.TemporaryDirectory() as tmp:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_latency import _model_path
        model_path = _model_path(args.model, Path(tmp))
        results = [run_scenario(model_path, s, args.duration_s, args.warmup_s)
                   for s in scenarios]
    baseline = next((r for r in results if r['scenario'] == 'baseline'), None)
    for r in results:
        r['rate_vs_baseline'] = (r['real_forecast_hz'] / baseline['real_forecast_hz']
                                 if baseline and baseline['real_forecast_hz'] else math.nan)
    print(f'model: {model_path}; a real body at {REAL_HZ:g} Hz beside each attack, '
          f'{args.duration_s:g} s')
    print(f'{"scenario":10s} {"attack Hz":>9s} {"sent":>6s} {"real Hz":>7s} {"vs base":>7s} '
          f'{"p50 ms":>7s} {"p99 ms":>7s} {"RSS MB":>7s} {"peak MB":>7s}  drops')
    for r in results:
        drops = ', '.join(f'{k[5:]} {v}' for k, v in sorted(r['drops'].items()))
        print(f'{r["scenario"]:10s} {r["attack_hz"]:9.0f} {r["attack_messages"]:6d} '
              f'{r["real_forecast_hz"]:7.1f} {r["rate_vs_baseline"]:7.0%} {r["p50_ms"]:7.2f} '
              f'{r["p99_ms"]:7.2f} {r["node_rss_mb"]:7.0f} {r["node_peak_rss_mb"]:7.0f}  '
              f'{drops or "-"}; evicted {r["bodies_evicted"]}')
    if args.json:
        write_json(args.json, {'model': str(model_path), 'duration_s': args.duration_s,
                               'results': results})
    return 0


if __name__ == '__main__':
    sys.exit(main())
