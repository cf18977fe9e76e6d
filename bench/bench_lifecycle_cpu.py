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
CPU time of the predictor node per lifecycle state, under 60 Hz input.

Starts the node (autostart false) in its own process and, from this one,
publishes one body at 60 Hz throughout while it drives the node through
unconfigured -> inactive -> active -> inactive over ~/change_state; in each
state the node's CPU time (user + system, /proc/<pid>/stat) is read over
`--duration-s` seconds and the forecasts received are counted.  Inactive
should cost what unconfigured costs (a 1 Hz diagnostics timer), far below
active.

    . .venv/env.sh && python bench/bench_lifecycle_cpu.py --json build/bench_lifecycle_cpu.json
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from motionte_ros.config import write_json
import numpy as np

TOPIC = '/bench/skeletons'


def cpu_s(pid: int) -> float:
    """Return the user + system CPU seconds of process `pid` so far."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def run(model: str, duration_s: float, rate_hz: float) -> list:
    """Drive the node through its states under input; return one row per state."""
    import rclpy
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from motionte_ros.body import skeleton
    from motionte_ros.msg import MotionForecast, Skeleton
    from motionte_ros.ros import conversions as conv
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy

    args = [sys.executable, '-m', 'motionte_ros.ros.predictor_node', '--ros-args',
            '-p', 'autostart:=false', '-p', f'input_topic:={TOPIC}']
    if model:
        args += ['-p', f'model_path:={model}']
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init()
    node = rclpy.create_node('lifecycle_cpu_bench')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    pub = node.create_publisher(Skeleton, TOPIC, qos_profile_sensor_data)
    forecasts = []
    node.create_subscription(MotionForecast, '/motion_predictor/forecast',
                             lambda msg: forecasts.append(1),
                             QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE))
    client = node.create_client(ChangeState, '/motion_predictor/change_state')
    amp = np.random.default_rng(0).uniform(0.02, 0.1, size=(24, 3))

    def tick():
        t = time.monotonic()
        pose = skeleton.rest_pose_m() + [0.0, 0.0, 0.9] + amp * np.sin(2 * np.pi * 0.8 * t)
        pub.publish(conv.skeleton_to_msg(node.get_clock().now().nanoseconds, 'world', '0',
                                         skeleton.JOINT_NAMES, pose))

    def spin_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.005)

    def change(transition_id):
        request = ChangeState.Request()
        request.transition.id = transition_id
        future = client.call_async(request)
        deadline = time.monotonic() + 120.0
        while not future.done():
            executor.spin_once(timeout_sec=0.01)
            assert time.monotonic() < deadline, 'change_state did not answer'
        assert future.result().success, f'transition {transition_id} failed'

    def measure(state):
        spin_for(1.0)  # let the transition settle (discovery, first forward pass)
        before, seen, start = cpu_s(proc.pid), len(forecasts), time.monotonic()
        spin_for(duration_s)
        wall = time.monotonic() - start
        used = cpu_s(proc.pid) - before
        return {'state': state, 'wall_s': wall, 'cpu_s': used, 'cpu_share': used / wall,
                'forecasts': len(forecasts) - seen}

    rows = []
    try:
        assert client.wait_for_service(timeout_sec=120.0), 'the node did not come up'
        node.create_timer(1.0 / rate_hz, tick)
        rows.append(measure('unconfigured'))
        change(Transition.TRANSITION_CONFIGURE)
        rows.append(measure('inactive'))
        change(Transition.TRANSITION_ACTIVATE)
        rows.append(measure('active'))
        change(Transition.TRANSITION_DEACTIVATE)
        rows.append(measure('inactive (after active)'))
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    return rows


def main(argv=None) -> int:
    """Measure, print a table, optionally write JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--model', default='', help='checkpoint (default: the shipped one)')
    parser.add_argument('--duration-s', type=float, default=10.0, help='seconds per state')
    parser.add_argument('--rate-hz', type=float, default=60.0, help='input rate')
    parser.add_argument('--json', type=Path, help='write the results here')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rows = run(args.model, args.duration_s, args.rate_hz)
    active = next(r for r in rows if r['state'] == 'active')['cpu_s']
    print(f'{"state":24s} {"wall s":>7s} {"CPU s":>7s} {"CPU %":>6s} {"vs active":>9s} '
          f'{"forecasts":>9s}')
    for r in rows:
        r['ratio_to_active'] = r['cpu_s'] / active if active else float('nan')
        print(f'{r["state"]:24s} {r["wall_s"]:7.1f} {r["cpu_s"]:7.2f} {r["cpu_share"]:6.1%} '
              f'{r["ratio_to_active"]:9.3f} {r["forecasts"]:9d}')
    if args.json:
        write_json(args.json, {'rate_hz': args.rate_hz, 'duration_s': args.duration_s,
                               'model': args.model or 'shipped', 'states': rows})
    return 0


if __name__ == '__main__':
    sys.exit(main())
