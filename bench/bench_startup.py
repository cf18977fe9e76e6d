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
Start-up of the predictor node: process start -> node active -> first forecast.

End to end (`--runs` fresh node processes, autostart): this process
publishes one body at 60 Hz and records, from the node process's start, when
the node logs that it is active (its own clock), when its input subscription
is seen here (DDS discovery on top), and when the first forecast arrives; and
the node's CPU time (user + system) when it is active.  Breakdown (fresh
interpreters, in order, as the node pays them): interpreter start, import
torch, import rclpy and the messages, every other import of the node
module, node creation, checkpoint load, the rest of configure, activate, and
the first forward pass; wall and CPU time of each.

    . .venv/env.sh && python bench/bench_startup.py --json build/bench_startup.json
"""

import argparse
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import threading
import time

from motionte_ros.config import write_json
import numpy as np

TOPIC = '/bench/startup_skeletons'
ACTIVE_LINE = 'active: forecasting'

# The node's start-up phase by phase, in a fresh interpreter (argv: spawn time, model).
BREAKDOWN_CHILD = r"""
import json, sys, time
marks = [('interpreter', time.time() - float(sys.argv[1]), None)]
def mark(name, t0=[time.perf_counter(), time.process_time()]):
    now = (time.perf_counter(), time.process_time())
    marks.append((name, now[0] - t0[0], now[1] - t0[1]))
    t0[:] = now
mark('-')
import torch
mark('import torch')
import rclpy, rclpy.lifecycle
from motionte_ros.msg import Skeleton, MotionForecast
from diagnostic_msgs.msg import DiagnosticArray
from visualization_msgs.msg import MarkerArray
mark('import rclpy + messages')
from motionte_ros.ros import predictor_node
from motionte_ros.models import checkpoint
from motionte_ros.body import skeleton
from rclpy.parameter import Parameter
mark('other imports (node module)')
rclpy.init()
node = predictor_node.PredictorNode(parameter_overrides=[
    Parameter('autostart', value=False), Parameter('model_path', value=sys.argv[2])])
mark('rclpy.init + node creation')
loaded = checkpoint.load(sys.argv[2])
mark('checkpoint load')
node.trigger_configure()
mark('configure (loads again, cached)')
node.trigger_activate()
mark('activate')
import numpy as np
p = node.predictor
now = node.get_clock().now().nanoseconds
for i in range(p.input_frames + 6):
    p.add_frame('b', now - (30 - i) * 16_666_667, 'world', skeleton.JOINT_NAMES,
                skeleton.rest_pose_m() + [0, 0, 0.9], now_ns=now)
assert p.step(now)
mark('first forward pass')
print(json.dumps([m for m in marks if m[0] != '-']))
node.destroy_node()
rclpy.shutdown()
"""


def cpu_s(pid: int) -> float:
    """Return the user + system CPU seconds of process `pid` so far."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def end_to_end(model: str, timeout_s: float = 120.0) -> dict:
    """Start one node process under 60 Hz input; return its start-up times (s from start)."""
    import rclpy
    from motionte_ros.body import skeleton
    from motionte_ros.msg import MotionForecast, Skeleton
    from motionte_ros.ros import conversions as conv
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy

    rclpy.init()
    node = rclpy.create_node('startup_bench')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    pub = node.create_publisher(Skeleton, TOPIC, qos_profile_sensor_data)
    first = {}
    node.create_subscription(
        MotionForecast, '/motion_predictor/forecast',
        lambda msg: first.setdefault('forecast', time.time()),
        QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE))
    pose = skeleton.rest_pose_m() + [0.0, 0.0, 0.9]
    node.create_timer(1 / 60, lambda: pub.publish(conv.skeleton_to_msg(
        node.get_clock().now().nanoseconds, 'world', '0', skeleton.JOINT_NAMES,
        pose + 0.01 * np.sin(time.monotonic()))))
    args = [sys.executable, '-m', 'motionte_ros.ros.predictor_node', '--ros-args',
            '-p', f'input_topic:={TOPIC}']
    if model:
        args += ['-p', f'model_path:={model}']
    env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
    start = time.time()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=env)
    log = []

    def pump():
        for line in proc.stdout:
            log.append(line)
            if ACTIVE_LINE in line and 'active_log' not in first:
                stamp = re.search(r'\[(\d+\.\d+)\]', line)
                first['active_log'] = float(stamp.group(1)) if stamp else time.time()
                first['active_cpu_s'] = cpu_s(proc.pid)
    threading.Thread(target=pump, daemon=True).start()
    try:
        deadline = start + timeout_s
        while 'forecast' not in first:
            executor.spin_once(timeout_sec=0.002)
            if 'seen' not in first and pub.get_subscription_count() > 0:
                first['seen'] = time.time()
            assert time.time() < deadline and proc.poll() is None, ''.join(log[-20:])
        forecast_cpu = cpu_s(proc.pid)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    return {'active_s': first['active_log'] - start,
            'subscription_seen_s': first['seen'] - start,
            'first_forecast_s': first['forecast'] - start,
            'discovery_s': first['seen'] - first['active_log'],
            'active_cpu_s': first['active_cpu_s'], 'first_forecast_cpu_s': forecast_cpu}


def breakdown(model: str) -> list:
    """Run the phase-by-phase child once; return [(phase, wall_s, cpu_s)]."""
    from motionte_ros import paths
    model = model or str(paths.shipped_model())
    done = subprocess.run([sys.executable, '-c', BREAKDOWN_CHILD, repr(time.time()), model],
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    """Measure, print the tables, optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', default='', help='checkpoint (default: the shipped one)')
    parser.add_argument('--runs', type=int, default=3, help='fresh processes of each kind')
    parser.add_argument('--json', type=Path, help='write the results here')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    load = os.getloadavg()[0]
    runs = [end_to_end(args.model) for _ in range(args.runs)]
    phases = [breakdown(args.model) for _ in range(args.runs)]
    e2e = {key: float(np.median([r[key] for r in runs])) for key in runs[0]}
    names = [name for name, _, _ in phases[0]]
    table = []
    for i, name in enumerate(names):
        wall = float(np.median([p[i][1] for p in phases]))
        cpu = [p[i][2] for p in phases if p[i][2] is not None]
        table.append({'phase': name, 'wall_s': wall,
                      'cpu_s': float(np.median(cpu)) if cpu else None})
    total = sum(r['wall_s'] for r in table)
    print(f'host load average (1 min) at start: {load:.1f} on {os.cpu_count()} CPUs')
    print(f'end to end, median of {args.runs} node processes (s from process start):')
    for key, value in e2e.items():
        print(f'    {key:24s} {value:7.2f}')
    print(f'{"phase":34s} {"wall s":>7s} {"share":>6s} {"CPU s":>6s}')
    for r in table:
        cpu = f'{r["cpu_s"]:6.2f}' if r['cpu_s'] is not None else '     -'
        print(f'{r["phase"]:34s} {r["wall_s"]:7.2f} {r["wall_s"] / total:6.1%} {cpu}')
    print(f'{"total (to the first forecast)":34s} {total:7.2f}')
    if args.json:
        write_json(args.json, {'load_average_1min': load, 'cpus': os.cpu_count(),
                               'runs': runs, 'end_to_end_median': e2e,
                               'breakdown_median': table, 'breakdown_total_s': total})
    return 0


if __name__ == '__main__':
    sys.exit(main())
