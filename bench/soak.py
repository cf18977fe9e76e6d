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
Endurance: four replayed bodies at 60 Hz through the predictor for `--minutes`.

The real graph (replay, predictor, evaluator; same config files as the demo
and the launch file) runs as separate processes over DDS.  This script
listens to the skeletons, the forecasts and the predictor's diagnostics,
samples every node's resident memory (/proc/PID/status VmRSS), and checks:
no crash; each node's RSS after warm-up flat within 5%; every skeleton sent
either accepted or a counted drop; every forecast the predictor counts
received.  Prints a table and writes --json.  Run it from a sourced
environment (. .venv/env.sh); not part of the test suite.
"""

import argparse
import json
import os
from pathlib import Path
import sys
import tempfile
import time

from motionte_ros import paths
from motionte_ros.memory import process_memory_mb
from motionte_ros.msg import MotionForecast, Skeleton
from motionte_ros.tools import demo
import rclpy
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray  # noqa: I100  (a ROS message, like the above)

BODIES = 4
FPS = 60.0
SPACING_M = 1.5


def cpu_s(pid: int) -> float:
    """Return the CPU time (user + system) a process has used, in seconds."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main(argv=None) -> int:
    """Run the soak; return 0 when every check passes."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--warmup-minutes', type=float, default=None,
                        help='RSS before this is ignored (default: 20%% of the run, <= 2 min)')
    parser.add_argument('--model', type=Path, default=None)
    parser.add_argument('--json', type=Path, default=None)
    parser.add_argument('--out-dir', type=Path, default=Path(tempfile.mkdtemp(prefix='soak_')))
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    warmup_s = 60 * (args.warmup_minutes if args.warmup_minutes is not None
                     else min(2.0, 0.2 * args.minutes))
    model = args.model or paths.shipped_model()
    if model is None:
        from motionte_ros.training.tiny import make_tiny_checkpoint
        model = make_tiny_checkpoint(args.out_dir / 'tiny_synthetic.pt')
    clip = paths.find_file('recordings/07_05.amc')
    offsets = ', '.join(f'0.0, {SPACING_M * b}, 0.0' for b in range(BODIES))
    # The replay is a reliable source; a best-effort predictor input (the
    # sensor_data default, depth 5) would lose frames uncounted on a busy CPU.
    files = ', '.join([str(clip)] * BODIES)
    body_ids = ', '.join(repr(str(b)) for b in range(BODIES))
    extra = {'predictor_node': ['input_qos:=reliable'],
             'replay_node': [f'files:=[{files}]', f'body_ids:=[{body_ids}]',
                             f'offsets_m:=[{offsets}]', f'publish_fps:={FPS}']}
    rclpy.init()
    node = rclpy.create_node('motionte_soak')
    qos = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
    seen = {'skeletons': 0, 'forecasts': 0, 'diagnostics': None}
    # raw=True: counted, never deserialised, so the probe keeps up on a busy CPU.
    node.create_subscription(Skeleton, 'skeletons',
                             lambda m: seen.__setitem__('skeletons', seen['skeletons'] + 1), qos,
                             raw=True)
    node.create_subscription(MotionForecast, 'motion_predictor/forecast',
                             lambda m: seen.__setitem__('forecasts', seen['forecasts'] + 1), qos,
                             raw=True)

    def on_diagnostics(msg):
        for status in msg.status:
            if status.name.endswith(': predictor'):
                seen['diagnostics'] = {kv.key: kv.value for kv in status.values}
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    # The probe subscribes too: the replay waits for predictor, evaluator and this node.
    extra['replay_node'].append('wait_for_subscribers:=3')
    processes = demo.start_graph(None, Path(model), args.out_dir, extra, show=False)
    replay = processes['replay_node']
    started = time.monotonic()
    while not replay.saw('playing') and time.monotonic() - started < 120:
        if any(p.proc.poll() is not None for p in processes.values()):
            break
        rclpy.spin_once(node, timeout_sec=0.1)
    if not replay.saw('playing'):
        print(f'the replay never started; logs in {args.out_dir / "logs"}', file=sys.stderr)
        for p in processes.values():
            p.stop()
        return 1
    play_start = time.monotonic()
    samples = []   # (s since start, {node: rss MiB})
    next_sample = play_start
    crashed = []
    while time.monotonic() - play_start < 60 * args.minutes:
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() >= next_sample:
            crashed = [n for n, p in processes.items() if p.proc.poll() is not None]
            if crashed:
                break
            samples.append((time.monotonic() - play_start,
                            {n: process_memory_mb(p.proc.pid)['rss_mb']
                             for n, p in processes.items()}))
            next_sample += 5.0
    elapsed_s = time.monotonic() - play_start
    cpu = {n: cpu_s(p.proc.pid) for n, p in processes.items() if p.proc.poll() is None}
    # Stop the replay first, then let the last forecasts and the predictor's
    # next diagnostics (1 Hz) arrive, so the counts compare exactly.
    codes = {'replay_node': replay.stop()}
    settle = time.monotonic()
    while time.monotonic() - settle < 2.5:
        rclpy.spin_once(node, timeout_sec=0.05)
    codes.update({name: p.stop() for name, p in processes.items() if name != 'replay_node'})
    diag = seen['diagnostics'] or {}
    node.destroy_node()
    rclpy.try_shutdown()

    rss = {}
    for name in processes:
        after = [s[1][name] for s in samples if s[0] >= warmup_s]
        if after:
            rss[name] = {'after_warmup_mb': after[0], 'end_mb': after[-1],
                         'min_mb': min(after), 'max_mb': max(after),
                         'spread_pct': 100.0 * (max(after) - min(after)) / min(after)}
    drops = sum(int(v) for k, v in diag.items() if k.startswith('drop/'))
    resets = {k: int(v) for k, v in diag.items() if k.startswith('reset_')}
    accepted = int(diag.get('frames_accepted', 0))
    predictor_forecasts = int(diag.get('forecasts', 0))
    checks = {
        'no_crash': not crashed and all(c == 0 for c in codes.values()),
        'rss_flat_5pct': bool(rss) and all(r['spread_pct'] <= 5.0 for r in rss.values()),
        'frames_accounted': seen['skeletons'] == accepted + drops,
        'forecasts_received': predictor_forecasts == seen['forecasts'],
    }
    result = {
        'minutes': elapsed_s / 60.0, 'bodies': BODIES, 'fps': FPS, 'model': str(model),
        'skeletons_received': seen['skeletons'], 'frames_accepted': accepted,
        'frames_dropped': drops, 'resets': resets, 'predictor_forecasts': predictor_forecasts,
        'forecasts_received': seen['forecasts'],
        'skeleton_rate_hz': seen['skeletons'] / elapsed_s,
        'forecast_rate_hz': seen['forecasts'] / elapsed_s,
        'inference_ms_p50': diag.get('inference_ms_p50'),
        'inference_ms_p99': diag.get('inference_ms_p99'),
        'input_to_publish_ms_p99': diag.get('input_to_publish_ms_p99'),
        'cpu_pct': {n: 100.0 * c / elapsed_s for n, c in cpu.items()},
        'rss': rss, 'exit_codes': codes, 'crashed': crashed, 'checks': checks,
        'rss_samples': samples}
    print(f'soak: {elapsed_s / 60:.2f} min, {BODIES} bodies at {FPS:g} Hz, model {model}')
    print(f'{"node":16s} {"RSS warm MiB":>12s} {"end":>8s} {"min":>8s} {"max":>8s} '
          f'{"spread %":>8s} {"CPU %":>6s} {"exit":>5s}')
    for name in processes:
        r = rss.get(name, {})
        print(f'{name:16s} {r.get("after_warmup_mb", float("nan")):12.1f} '
              f'{r.get("end_mb", float("nan")):8.1f} {r.get("min_mb", float("nan")):8.1f} '
              f'{r.get("max_mb", float("nan")):8.1f} {r.get("spread_pct", float("nan")):8.2f} '
              f'{result["cpu_pct"].get(name, float("nan")):6.1f} {codes[name]:5d}')
    print(f'skeletons received {seen["skeletons"]} ({result["skeleton_rate_hz"]:.1f} Hz), '
          f'accepted {accepted}, dropped {drops}, resets {resets}')
    print(f'forecasts: predictor counted {predictor_forecasts}, received {seen["forecasts"]} '
          f'({result["forecast_rate_hz"]:.1f} Hz); inference p50/p99 '
          f'{result["inference_ms_p50"]}/{result["inference_ms_p99"]} ms')
    print('checks: ' + ', '.join(f'{k} {"ok" if v else "FAIL"}' for k, v in checks.items()))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
    return 0 if all(checks.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
