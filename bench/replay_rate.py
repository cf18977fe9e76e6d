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
Replay timing over `--seconds` (10): published rate against requested, stamps against time.

Runs the replay node (the shipped 120 Hz CMU clip, looped without a gap so
the window is continuous) at each `--rate-scales`, receives its Skeleton
messages in this process over DDS, and reports the received rate, its error
against fps x rate_scale (the requirement: within 2%), and how far the
stamps advanced against the recording time played.  Prints a table, writes
--json.  Run from a sourced environment (. .venv/env.sh).
"""

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from motionte_ros import paths
from motionte_ros.msg import Skeleton
from motionte_ros.tools import demo
import numpy as np
import rclpy
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

FPS = 120.0


def measure(node, rate_scale: float, seconds: float, log: Path) -> dict:
    """Run one replay at `rate_scale`; return the rate and stamp figures."""
    received = []   # (monotonic s, stamp ns)
    sub = node.create_subscription(
        Skeleton, 'skeletons', lambda m: received.append(
            (time.monotonic(), m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec)),
        QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE))
    clip = paths.find_file('recordings/07_05.amc')
    cmd = demo.node_command('replay_node') + [
        '--ros-args', '--params-file', str(paths.config_file('replay.yaml')),
        '-p', f'files:=[{clip}]', '-p', 'loop_gap_s:=0.0', '-p', f'rate_scale:={rate_scale}',
        '-p', 'wait_for_subscribers:=1']
    with log.open('w') as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 60
            while not received and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
            # Skip the first half second (discovery, start-up catch-up), then measure.
            settle = time.monotonic() + 0.5
            while time.monotonic() < settle:
                rclpy.spin_once(node, timeout_sec=0.01)
            first = len(received)
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.01)
            window = np.array(received[first:])
        finally:
            proc.send_signal(signal.SIGTERM)
            code = proc.wait(timeout=20)
            node.destroy_subscription(sub)
    wall_s = window[-1, 0] - window[0, 0]
    stamp_s = (window[-1, 1] - window[0, 1]) / 1e9
    # Slope of message count against receive time: a late first or last
    # message (the probe shares the CPU) does not bias it.
    rate = float(np.polyfit(window[:, 0] - window[0, 0], np.arange(len(window)), 1)[0])
    requested = FPS * rate_scale
    return {'rate_scale': rate_scale, 'requested_hz': requested, 'received_hz': rate,
            'rate_error_pct': 100.0 * (rate - requested) / requested, 'messages': len(window),
            'wall_s': wall_s, 'stamp_span_s': stamp_s,
            'stamp_vs_recording_pct': 100.0 * (stamp_s - wall_s * rate_scale)
            / (wall_s * rate_scale),
            'stamp_step_ms': float(np.median(np.diff(window[:, 1]))) / 1e6, 'exit_code': code}


def main(argv=None) -> int:
    """Measure every rate scale; return 0 when each is within 2% and exited cleanly."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--rate-scales', type=float, nargs='+', default=[1.0, 0.5, 2.0])
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    rclpy.init()
    node = rclpy.create_node('motionte_replay_rate')
    log_dir = Path('build') / 'bench'
    log_dir.mkdir(parents=True, exist_ok=True)
    rows = [measure(node, scale, args.seconds, log_dir / f'replay_rate_{scale:g}.log')
            for scale in args.rate_scales]
    node.destroy_node()
    rclpy.try_shutdown()
    print(f'{"rate_scale":>10s} {"requested Hz":>12s} {"received Hz":>11s} {"error %":>8s} '
          f'{"stamps vs recording %":>21s} {"step ms":>8s} {"exit":>4s}')
    for r in rows:
        print(f'{r["rate_scale"]:10g} {r["requested_hz"]:12.1f} {r["received_hz"]:11.2f} '
              f'{r["rate_error_pct"]:8.2f} {r["stamp_vs_recording_pct"]:21.2f} '
              f'{r["stamp_step_ms"]:8.3f} {r["exit_code"]:4d}')
    if args.json:
        args.json.write_text(json.dumps({'seconds': args.seconds, 'rows': rows}, indent=1))
    ok = all(abs(r['rate_error_pct']) <= 2.0 and r['exit_code'] == 0 for r in rows)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
