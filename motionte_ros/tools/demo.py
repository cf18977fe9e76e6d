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
The one-command demo: replay, predictor and evaluator as separate processes over DDS.

Starts the three installed node executables with the same config files as
launch/predict.launch.py (share/motionte_ros/config/*.yaml), plays the
shipped CMU clip (or the recording or bag given) for `--duration-s`,
prints the live forecast error per horizon and the action labels as they
come, stops every node with SIGTERM and checks that each exited with 0,
then draws forecast against truth and the error curve into a PNG.
No rclpy here: the evaluator node observes the graph and writes a JSON
report, which this module reads.
"""

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import Dict, List, Optional, Tuple

from motionte_ros import paths
from motionte_ros.data.readers import RecordingOptions

NODES = ('predictor_node', 'evaluator_node', 'replay_node')
CONFIGS = {'predictor_node': 'predict.yaml', 'evaluator_node': 'evaluator.yaml',
           'replay_node': 'replay.yaml'}
SHOWN = ('error body', 'action body', 'ERROR', 'WARN', 'Traceback', 'cannot start',
         'frame rate')


def _prefixes() -> List[Path]:
    return [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]


def node_command(node: str) -> List[str]:
    """Return the command of an installed node executable (lib/motionte_ros/<node>)."""
    for prefix in _prefixes():
        candidate = prefix / 'lib' / 'motionte_ros' / node
        if candidate.is_file():
            return [sys.executable, str(candidate)]
    return [sys.executable, '-m', f'motionte_ros.ros.{node}']


class _Process:
    """One node process whose merged output is logged to a file and filtered to stdout."""

    def __init__(self, name: str, args: List[str], log_path: Path, env: Dict[str, str],
                 show: bool = True):
        self.name = name
        self.show = show
        self.log_path = log_path
        self.lines: List[str] = []
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     env=env, text=True, bufsize=1)
        self._thread = threading.Thread(target=self._pump, daemon=True)
        self._thread.start()

    def _pump(self):
        with self.log_path.open('w') as log:
            for line in self.proc.stdout:
                log.write(line)
                log.flush()
                self.lines.append(line)
                if self.show and any(key in line for key in SHOWN):
                    print(f'[{self.name}] {_short(line)}', flush=True)

    def saw(self, text: str) -> bool:
        """Return True if the process has printed `text`."""
        return any(text in line for line in self.lines)

    def stop(self, timeout_s: float = 20.0) -> int:
        """Send SIGTERM, wait, and return the exit code (-9 if it had to be killed)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                self._thread.join(timeout=5)
                return -9
        self._thread.join(timeout=5)
        return self.proc.returncode


def _short(line: str) -> str:
    """Drop rcutils' '[INFO] [stamp] [node]: ' prefix."""
    line = line.rstrip()
    head, sep, rest = line.partition(']: ')
    return rest if sep and head.startswith('[') else line


def start_graph(source: Optional[str], model: Path, out_dir: Path,
                extra: Optional[Dict[str, List[str]]] = None,
                show: bool = True,
                recording: RecordingOptions = RecordingOptions()) -> Dict[str, _Process]:
    """
    Start predictor, evaluator and replay (which waits for the other two to subscribe).

    `extra` adds `name:=value` parameter overrides per node (e.g. for bench/soak.py);
    `recording` becomes the replay's fps and asf_path parameters.
    """
    config = paths.config_file('predict.yaml').parent
    env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    overrides = {
        'predictor_node': [f'model_path:={model}'],
        'evaluator_node': [f'report_path:={out_dir / "report.json"}'],
        'replay_node': ['wait_for_subscribers:=2']
        + ([f'files:=[{Path(source).resolve()}]'] if source else [])
        + ([f'fps:={float(recording.fps)!r}'] if recording.fps > 0 else [])
        + ([f'asf_path:={Path(recording.asf_path).resolve()}'] if recording.asf_path else []),
    }
    for node, values in (extra or {}).items():
        overrides[node] += values
    (out_dir / 'logs').mkdir(parents=True, exist_ok=True)
    processes = {}
    for node in NODES:
        args = node_command(node) + ['--ros-args']
        if (config / CONFIGS[node]).is_file():
            args += ['--params-file', str(config / CONFIGS[node])]
        for value in overrides[node]:
            args += ['-p', value]
        processes[node] = _Process(node.replace('_node', ''), args,
                                   out_dir / 'logs' / f'{node}.log', env, show)
    return processes


def run(source: Optional[str], duration_s: float, out_dir: Path,
        model: Optional[Path] = None,
        recording: RecordingOptions = RecordingOptions()) -> int:
    """Run the graph for `duration_s` of replay; print, stop, check and plot; return 0 if ok."""
    out_dir.mkdir(parents=True, exist_ok=True)
    report_path = out_dir / 'report.json'
    report_path.unlink(missing_ok=True)
    model = model or paths.shipped_model()
    if model is None:
        from motionte_ros.training.tiny import make_tiny_checkpoint
        model = out_dir / 'tiny_synthetic.pt'
        print('no shipped model in share/motionte_ros/models: training the tiny synthetic '
              f'test model into {model} (its errors mean nothing)', flush=True)
        make_tiny_checkpoint(model)
    print(f'model {model}\nsource {source or "config/replay.yaml files (shipped CMU clip)"}'
          f'\nROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", "0")}', flush=True)
    processes = start_graph(source, Path(model), out_dir, recording=recording)
    replay = processes['replay_node']
    started = time.monotonic()
    ok = True
    try:
        while not replay.saw('playing') and time.monotonic() - started < 90:
            if any(p.proc.poll() is not None for p in processes.values()):
                break
            if processes['predictor_node'].saw('configure failed'):
                break  # alive but unconfigured (bad model or parameter): nothing will play
            time.sleep(0.1)
        if replay.saw('playing'):
            print(f'replay started after {time.monotonic() - started:.1f} s; running '
                  f'{duration_s:g} s', flush=True)
            end = time.monotonic() + duration_s
            while time.monotonic() < end and all(p.proc.poll() is None
                                                 for p in processes.values()):
                time.sleep(0.1)
        else:
            print('the replay never started playing (see the logs)', flush=True)
            ok = False
    finally:
        codes = {name: processes[name].stop() for name in ('replay_node', 'predictor_node',
                                                           'evaluator_node')}
    print('exit codes: ' + ', '.join(f'{n} {c}' for n, c in codes.items()))
    if any(codes.values()):
        ok = False
        print(f'a node did not exit cleanly; logs in {out_dir / "logs"}')
    if not report_path.is_file():
        print('no evaluator report was written')
        return 1
    report = json.loads(report_path.read_text())
    print(summary_table(report))
    scored = any(m['counts'] and min(m['counts']) > 0
                 for models in report['bodies'].values() for m in models.values())
    if not scored:
        print('no forecast was scored at every horizon')
        ok = False
    if report['last_matched']:
        png = plot_report(report, out_dir / 'demo.png')
        print(f'figure: {png}')
    return 0 if ok else 1


def summary_table(report: dict) -> str:
    """Return the final errors per body and horizon as a text table."""
    lines = []
    for body, models in report['bodies'].items():
        for model, m in models.items():
            horizons = m['horizons_ms']
            lines.append(f'body {body}: live MPJPE, pose_mm root-relative, global_mm in the '
                         f'fixed frame (pelvis included)')
            lines.append(f'  {"horizon (ms)":>26s} ' + ' '.join(f'{h:7.0f}' for h in horizons))
            for name, key in ((f'{model} pose_mm', 'mean_error_mm'),
                              ('zero_velocity pose_mm', 'baseline_error_mm'),
                              (f'{model} global_mm', 'global_error_mm'),
                              ('zero_velocity global_mm', 'global_baseline_mm')):
                if key not in m:
                    continue
                lines.append(f'  {name:>26s} '
                             + ' '.join('      -' if v is None else f'{v:7.1f}' for v in m[key]))
            lines.append(f'  {"forecasts scored":>26s} '
                         + ' '.join(f'{c:7d}' for c in m['counts']))
            lines.append(f'  forecasts {m["forecasts"]}, scored at every frame {m["completed"]}, '
                         f'dropped {m["dropped"]} (the body was reset {m["resets"]} times: '
                         f'loop wraps)')
    for body, (label, confidence, count) in report.get('actions', {}).items():
        lines.append(f'body {body} action: {label} ({confidence:.2f}), {count} estimates')
    counts = report['counts']
    lines.append(f'received {counts["skeletons"]} skeletons, {counts["forecasts"]} forecasts, '
                 f'{counts["actions"]} action estimates')
    return '\n'.join(lines)


def plot_report(report: dict, path: Path, panels: int = 6) -> Path:
    """Draw forecast against truth (side view, several horizons) and the error curve."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    from motionte_ros.body import skeleton
    import numpy as np
    body, matched = next(iter(report['last_matched'].items()))
    forecast = np.array(matched['forecast_m'])     # (K, J, 3)
    truth = np.array(matched['truth_m'])           # (K, J, 3)
    period_ms = matched['frame_period_ns'] / 1e6
    frames = np.unique(np.linspace(0, forecast.shape[0] - 1, panels).round().astype(int))
    figure = Figure(figsize=(2.0 * len(frames), 6.5))
    grid = figure.add_gridspec(2, len(frames), height_ratios=[1.3, 1.0])
    reach = 1.1
    for column, k in enumerate(frames):
        ax = figure.add_subplot(grid[0, column])
        for pose, colour, label in ((truth[k], 'black', 'truth'),
                                    (forecast[k], 'tab:red', 'forecast')):
            pose = pose.copy()
            pose[:, :2] -= pose[0, :2]   # root-relative, as scored
            for j, parent in enumerate(skeleton.PARENTS):
                if parent >= 0:
                    ax.plot(pose[[parent, j], 0], pose[[parent, j], 2], color=colour,
                            linewidth=1.4, label=label if j == 1 else None)
        ax.set_xlim(-reach / 2, reach / 2)
        ax.set_ylim(truth[..., 2].min() - 0.05, truth[..., 2].max() + 0.05)
        ax.set_aspect('equal')
        ax.set_title(f'+{(k + 1) * period_ms:.0f} ms', fontsize=9)
        ax.tick_params(labelsize=6)
        if column == 0:
            ax.set_ylabel('Z (m), side view X-Z, root-relative')
            ax.legend(fontsize=7, loc='lower left')
    ax = figure.add_subplot(grid[1, :])
    for model, m in report['bodies'][body].items():
        ms = (np.arange(len(m['frame_error_mm'])) + 1) * m['frame_period_ns'] / 1e6
        for key, label, style in (('frame_error_mm', model, '-'),
                                  ('frame_baseline_mm', 'zero_velocity', '--')):
            values = np.array([np.nan if v is None else v for v in m[key]], dtype=float)
            ax.plot(ms, values, style, label=f'{label} pose_mm')
        for key, label, style in (('global_error_mm', model, 'o-'),
                                  ('global_baseline_mm', 'zero_velocity', 's--')):
            if key in m:
                values = np.array([np.nan if v is None else v for v in m[key]], dtype=float)
                ax.plot(m['horizons_ms'], values, style, label=f'{label} global_mm')
    ax.set_xlabel('forecast horizon (ms)')
    ax.set_ylabel('live MPJPE (mm): pose_mm root-relative, global_mm fixed frame')
    ax.grid(True, alpha=0.3)
    ax.legend()
    figure.suptitle(f'body {body}: forecast against truth, and the running error', fontsize=11)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    return path


def check_source(source: Optional[str], recording: RecordingOptions) -> Tuple[str, bool]:
    """
    Read a motion file as the replay will, before any node starts.

    Returns ('', tracker) if it reads (printing its frame rate and where that
    came from; tracker: a camera tracker's recording, with per-joint
    confidence), else (the one-line error, naming --fps or --asf where one
    helps, False).  A rosbag2 folder or no source (the shipped clip) is left
    to the replay.
    """
    from motionte_ros.tools import bag
    from motionte_ros.data.readers import describe_rate, read_user_recording
    if recording.asf_path and not Path(recording.asf_path).is_file():
        return f'--asf {recording.asf_path} not found', False
    if source is None or bag.is_bag(Path(source)):
        return '', False
    try:
        read = read_user_recording(source, recording)
    except (OSError, ValueError) as e:
        return str(e), False
    print(f'{source}: {read.num_frames} frames, {describe_rate(read)}', flush=True)
    return '', read.confidence is not None


def main(argv=None) -> int:
    """Run the demo: `python -m motionte_ros.tools.demo [RECORDING_OR_BAG] [--duration-s 10]`."""
    from motionte_ros.data.readers import add_recording_options, recording_options
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n')[1])
    parser.add_argument('source', nargs='?', default=None,
                        help='motion file or rosbag2 folder (default: the shipped CMU clip)')
    parser.add_argument('--duration-s', type=float, default=10.0, help='replay time')
    parser.add_argument('--out-dir', type=Path, default=Path('build') / 'demo')
    parser.add_argument('--model', type=Path, default=None,
                        help='checkpoint (default: the shipped model for the source: '
                             'models/h_te_tracker.pt for a camera tracker recording)')
    add_recording_options(parser)
    args = parser.parse_args(argv)
    if args.source and not Path(args.source).exists():
        print(f'demo: {args.source} not found', file=sys.stderr)
        return 2
    if args.model and not args.model.is_file():
        print(f'demo: --model {args.model} not found', file=sys.stderr)
        return 2
    recording = recording_options(args)
    problem, tracker = check_source(args.source, recording)
    if problem:
        print(f'demo: {problem}', file=sys.stderr)
        return 2
    model = args.model or paths.shipped_model(tracker=tracker)
    return run(args.source, args.duration_s, args.out_dir.resolve(), model, recording)


if __name__ == '__main__':
    sys.exit(main())
