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
What the launch files start, as plain data: arguments, nodes, parameters, RViz.

launch/predict.launch.py and launch/demo.launch.py only turn these plans into
launch_ros actions, so every decision (which nodes, which parameters, which
topic the replay may use, whether RViz can start) is made here and tested
without `launch`, which is not installable everywhere.
"""

from dataclasses import dataclass
from pathlib import Path
import signal
from typing import Callable, Dict, List, Optional, Tuple

PACKAGE = 'motionte_ros'
PREDICTOR_NAME = 'motion_predictor'
BOOL = ('true', 'false')
LOG_LEVELS = ('debug', 'info', 'warn', 'error', 'fatal')
INPUT_TYPES = ('', 'skeleton', 'kinect_markers', 'pose_array')  # '' = the params file's
MARKERS_TOPIC = 'motion_predictor/markers'  # relative: resolved in the launch's namespace

# (name, default, description, choices or None): what `--show-args` prints.
PREDICT_ARGUMENTS: Tuple[Tuple[str, str, str, Optional[Tuple[str, ...]]], ...] = (
    ('model', '', 'checkpoint (.pt); empty: model_path of the params file (the shipped '
     'model)', None),
    ('input_topic', '', 'topic of the live tracker the predictor subscribes to; empty: '
     'input_topic of the params file (skeletons, relative to namespace)', None),
    ('input_type', '', "message type of input_topic; empty: the params file's (skeleton)",
     INPUT_TYPES),
    ('params_file', '', 'predictor parameters (ros__parameters YAML); empty: the '
     "package's config/predict.yaml", None),
    ('namespace', '', 'namespace of every node (e.g. robot1); topics are relative to it', None),
    ('use_sim_time', 'false', 'every node takes its time from /clock', BOOL),
    ('log_level', 'info', 'log level of every node', LOG_LEVELS),
    ('autostart', 'true', 'configure and activate the predictor (lifecycle transitions '
     'driven by this launch); false: leave it unconfigured for a lifecycle manager', BOOL),
    ('rviz', 'false', 'also start rviz2 with config/predict.rviz (refused before any node '
     'starts where rviz2 is not installed)', BOOL),
)
DEMO_ARGUMENTS = PREDICT_ARGUMENTS + (
    ('recording', '', 'motion file or rosbag2 folder to replay; empty: the files of '
     'replay.yaml (the shipped CMU clip)', None),
    ('replay_topic', 'skeletons', 'topic the replay publishes and the predictor and evaluator '
     'read (relative to namespace); never a live tracker topic', None),
    ('evaluate', 'true', 'also score the forecasts live (evaluator node)', BOOL),
    ('loop', 'true', 'replay the recording again when it ends; false: play it once, then the '
     'replay exits 0 and the demo shuts down (exit status 0)', BOOL),
)
REPLAY_NAME = 'motionte_replay'


class LaunchPlanError(ValueError):
    """A launch argument combination that must not start any node."""


@dataclass(frozen=True)
class NodePlan:
    """One node to start: what launch_ros.actions.Node / LifecycleNode take."""

    executable: str
    name: str
    namespace: str
    parameters: tuple          # params files (str paths) and override dicts, in order
    arguments: tuple = ()      # command-line arguments (the --ros-args part)
    package: str = PACKAGE
    lifecycle: bool = False    # a managed node: the launch drives its transitions


def is_true(value: str) -> bool:
    """Return the boolean of a launch argument value ('true', '1', 'yes', 'on')."""
    return value.strip().lower() in ('true', '1', 'yes', 'on')


def check_arguments(arg: Dict[str, str], table=PREDICT_ARGUMENTS):
    """Raise LaunchPlanError naming the argument whose value is not one of its choices."""
    for name, _, _, choices in table:
        if choices is not None and arg.get(name, '') not in choices:
            raise LaunchPlanError(f'{name}:={arg.get(name)!r} is not one of {choices}')


def _common(arg: Dict[str, str]) -> Tuple[dict, tuple]:
    """Return the overrides every node gets (use_sim_time) and its --ros-args."""
    return ({'use_sim_time': is_true(arg['use_sim_time'])},
            ('--ros-args', '--log-level', arg['log_level']))


def predictor_plan(arg: Dict[str, str], config_dir: Path) -> NodePlan:
    """Return the predictor: a lifecycle node that waits for the launch (autostart false)."""
    check_arguments(arg)
    common, ros_args = _common(arg)
    params_file = arg['params_file'] or str(config_dir / 'predict.yaml')
    if not Path(params_file).is_file():
        raise LaunchPlanError(f'params_file:={params_file}: no such file')
    overrides = dict(common, autostart=False)  # the launch (or a manager) drives it
    if arg['model']:
        overrides['model_path'] = arg['model']
    if arg['input_topic']:
        overrides['input_topic'] = arg['input_topic']
    if arg['input_type']:
        overrides['input_type'] = arg['input_type']
    return NodePlan('predictor_node', PREDICTOR_NAME, arg['namespace'],
                    (params_file, overrides), ros_args, lifecycle=True)


def demo_plans(arg: Dict[str, str], config_dir: Path) -> Tuple[Dict[str, str], List[NodePlan]]:
    """
    Return the predictor's arguments and the replay (+ evaluator) of the demo graph.

    The replay publishes on `replay_topic` only.  A live tracker topic
    (`input_topic`) is refused: the replayed body would be injected into the
    tracker's topic, which other nodes of the robot read.
    """
    check_arguments(arg, DEMO_ARGUMENTS)
    if arg['input_topic']:
        raise LaunchPlanError(
            f'input_topic:={arg["input_topic"]} names a live tracker topic, which the demo '
            'never replays into; for a live tracker use predict.launch.py input_topic:=...; '
            'to move the demo, set replay_topic:=...')
    topic = arg['replay_topic']
    if not topic:
        raise LaunchPlanError('replay_topic must not be empty')
    common, ros_args = _common(arg)
    evaluate = is_true(arg['evaluate'])
    replay = dict(common, topic=topic, wait_for_subscribers=2 if evaluate else 1,
                  loop=is_true(arg['loop']))
    if arg['recording']:
        replay['files'] = [arg['recording']]
    plans = [NodePlan('replay_node', REPLAY_NAME, arg['namespace'],
                      (str(config_dir / 'replay.yaml'), replay), ros_args)]
    if evaluate:
        plans.append(NodePlan('evaluator_node', 'motionte_evaluator', arg['namespace'],
                              (str(config_dir / 'evaluator.yaml'),
                               dict(common, skeleton_topic=topic)), ros_args))
    predictor_arg = {name: arg[name] for name, *_ in PREDICT_ARGUMENTS}
    predictor_arg.update(input_topic=topic, input_type='skeleton')
    return predictor_arg, plans


def check_rviz(find_prefix: Callable[[str], str]):
    """Raise LaunchPlanError if rviz2 is not installed (`find_prefix` raises for it)."""
    try:
        find_prefix('rviz2')
    except Exception as e:  # noqa: B902 - PackageNotFoundError or a broken index
        raise LaunchPlanError(
            'rviz:=true but rviz2 is not installed (apt install ros-$ROS_DISTRO-rviz2); '
            'no node was started') from e


def rviz_plan(arg: Dict[str, str], config_dir: Path, out_dir: Path,
              find_prefix: Callable[[str], str]) -> NodePlan:
    """
    Return rviz2 with config/predict.rviz resolved in the namespace; refuse if absent.

    `find_prefix` is ament_index_python.packages.get_package_prefix (raises
    when rviz2 is not installed).  RViz display topics are absolute, so the
    config is written to `out_dir` with the namespace put in.
    """
    check_rviz(find_prefix)
    common, ros_args = _common(arg)
    template = (config_dir / 'predict.rviz').read_text()
    out_dir.mkdir(parents=True, exist_ok=True)
    config = out_dir / f'predict_{arg["namespace"].strip("/").replace("/", "_")}.rviz'
    config.write_text(rviz_config_text(template, arg['namespace']))
    return NodePlan('rviz2', 'rviz2', arg['namespace'], (common,),
                    ('-d', str(config)) + ros_args, package='rviz2')


def rviz_config_text(template: str, namespace: str) -> str:
    """Return config/predict.rviz with its marker topic inside `namespace`."""
    topic = '/' + '/'.join(p for p in (namespace.strip('/'), MARKERS_TOPIC) if p)
    lines = template.splitlines(keepends=True)
    out = []
    for line in lines:
        key, sep, value = line.partition('Value: ')
        if sep and value.strip().endswith(MARKERS_TOPIC):
            line = f'{key}{sep}{topic}\n'
        out.append(line)
    return ''.join(out)


# ---------------------------------------------------------------- shutdown rules
#
# The launch files' event handlers call these with what the event says and
# whether the launch is already shutting down (LaunchContext.is_shutdown), and
# carry the decision out: log, emit Shutdown, or fail the launch (an exception
# in a launch coroutine: launch shuts down and LaunchService.run() returns 1).

# A failed transition: configure returned FAILURE, or any transition raised
# (rclpy: errorprocessing, then unconfigured).  cleaningup -> unconfigured is
# a deliberate cleanup (a lifecycle manager), not a failure.
FAILED_TO_UNCONFIGURED = ('configuring', 'errorprocessing')


@dataclass(frozen=True)
class ExitDecision:
    """What a launch does about an event: log it, shut down, fail (non-zero exit)."""

    level: str = ''         # 'info' or 'error'; '' logs nothing
    message: str = ''
    shutdown: bool = False  # emit Shutdown(reason=message)
    failed: bool = False    # end the launch with a non-zero status (implies shutdown)


def _exit_code_text(returncode: int) -> str:
    """Return 'exit code 1' or 'exit code -9 (SIGKILL)'."""
    if returncode < 0:
        try:
            return f'exit code {returncode} ({signal.Signals(-returncode).name})'
        except ValueError:
            pass
    return f'exit code {returncode}'


def on_required_exit(name: str, returncode: int, launch_shutting_down: bool,
                     done: str = 'exited') -> ExitDecision:
    """
    Decide what the exit of a required node means for the launch.

    While the launch shuts down (Ctrl-C, or a shutdown already decided)
    nothing: a second Shutdown would fail the launch.  Status 0 otherwise
    (the predictor's shutdown transition, a replay that is `done`): shut the
    launch down, exit status 0.  Any other status (it died: SIGKILL, a crash,
    a start-up error): ERROR with the code, and the launch fails.
    """
    if launch_shutting_down:
        return ExitDecision()
    if returncode == 0:
        return ExitDecision('info', f'{name} {done}: shutting the launch down', shutdown=True)
    return ExitDecision('error', f'{name} (a required node) died with '
                        f'{_exit_code_text(returncode)}: shutting the launch down '
                        '(launch exit status 1)', shutdown=True, failed=True)


def on_predictor_transition(start_state: str, goal_state: str,
                            launch_shutting_down: bool) -> ExitDecision:
    """Decide whether a lifecycle transition of the predictor ends the launch (autostart)."""
    if (launch_shutting_down or goal_state != 'unconfigured'
            or start_state not in FAILED_TO_UNCONFIGURED):
        return ExitDecision()
    how = ('failed to configure' if start_state == 'configuring'
           else 'raised in a transition (errorprocessing)')
    return ExitDecision('error', f'{PREDICTOR_NAME} {how} and is unconfigured (see its error '
                        'above): shutting the launch down (launch exit status 1)',
                        shutdown=True, failed=True)
