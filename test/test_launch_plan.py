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

"""What the launch files start (motionte_ros/ros/launch_plan.py), tested without `launch`."""

import ast
from pathlib import Path

from ament_index_python.packages import get_package_prefix
from motionte_ros.ros import launch_plan as plan
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config'


def _defaults(table=plan.PREDICT_ARGUMENTS, **values):
    arg = {name: default for name, default, _, _ in table}
    arg.update(values)
    return arg


@pytest.mark.parametrize('table', [plan.PREDICT_ARGUMENTS, plan.DEMO_ARGUMENTS])
def test_every_argument_is_described_and_its_default_is_a_choice(table):
    names = [name for name, *_ in table]
    assert len(names) == len(set(names))
    for name, default, description, choices in table:
        assert len(description) > 20, name  # what --show-args prints
        assert choices is None or default in choices, name
    for required in ('use_sim_time', 'input_type', 'params_file', 'namespace', 'log_level',
                     'autostart', 'rviz', 'model', 'input_topic'):
        assert required in names


def test_the_launch_files_declare_the_tables_and_predict_starts_no_replay():
    predict = (REPO / 'launch' / 'predict.launch.py').read_text()
    demo = (REPO / 'launch' / 'demo.launch.py').read_text()
    assert 'plan.PREDICT_ARGUMENTS' in predict and 'plan.DEMO_ARGUMENTS' in demo
    assert 'replay_node' not in predict and 'demo_plans' not in predict
    for text in (predict, demo):
        ast.parse(text)  # valid Python (they import launch, not installable here)


def test_the_predictor_waits_for_the_launch_and_gets_every_argument():
    node = plan.predictor_plan(_defaults(), CONFIG)
    assert node.lifecycle and node.executable == 'predictor_node'
    assert node.name == plan.PREDICTOR_NAME and node.namespace == ''
    assert node.parameters == (str(CONFIG / 'predict.yaml'),
                               {'use_sim_time': False, 'autostart': False})
    assert node.arguments == ('--ros-args', '--log-level', 'info')
    node = plan.predictor_plan(_defaults(
        model='/m.pt', input_topic='/tracker/bodies', input_type='kinect_markers',
        namespace='robot1', use_sim_time='true', log_level='debug',
        params_file=str(CONFIG / 'predict.yaml')), CONFIG)
    assert node.namespace == 'robot1' and node.arguments[-1] == 'debug'
    assert node.parameters[1] == {'use_sim_time': True, 'autostart': False,
                                  'model_path': '/m.pt', 'input_topic': '/tracker/bodies',
                                  'input_type': 'kinect_markers'}
    from motionte_ros.ros.predictor_node import PARAMETERS
    assert set(node.parameters[1]) - {'use_sim_time'} <= set(PARAMETERS)
    # The params file's node key applies in any namespace.
    assert f'/**/{plan.PREDICTOR_NAME}' in yaml.safe_load((CONFIG / 'predict.yaml').read_text())


def test_bad_arguments_start_nothing(tmp_path):
    with pytest.raises(plan.LaunchPlanError, match='input_type'):
        plan.predictor_plan(_defaults(input_type='bodies'), CONFIG)
    with pytest.raises(plan.LaunchPlanError, match='log_level'):
        plan.predictor_plan(_defaults(log_level='loud'), CONFIG)
    with pytest.raises(plan.LaunchPlanError, match='params_file'):
        plan.predictor_plan(_defaults(params_file=str(tmp_path / 'none.yaml')), CONFIG)


def test_the_demo_replays_only_on_its_own_topic():
    predictor_arg, nodes = plan.demo_plans(_defaults(plan.DEMO_ARGUMENTS), CONFIG)
    replay, evaluator = nodes
    assert replay.executable == 'replay_node' and evaluator.executable == 'evaluator_node'
    assert replay.parameters[1]['topic'] == 'skeletons' == predictor_arg['input_topic']
    assert evaluator.parameters[1]['skeleton_topic'] == 'skeletons'
    assert replay.parameters[1]['wait_for_subscribers'] == 2  # predictor (once active), evaluator
    assert replay.parameters[1]['loop'] is True
    assert set(predictor_arg) == {name for name, *_ in plan.PREDICT_ARGUMENTS}
    # A live tracker topic is refused, before any node starts.
    with pytest.raises(plan.LaunchPlanError, match='predict.launch.py input_topic'):
        plan.demo_plans(_defaults(plan.DEMO_ARGUMENTS, input_topic='/tracker/bodies'), CONFIG)
    predictor_arg, nodes = plan.demo_plans(_defaults(
        plan.DEMO_ARGUMENTS, replay_topic='demo/skeletons', evaluate='false',
        recording='/data/walk.bvh', use_sim_time='true', namespace='robot1', loop='false'),
        CONFIG)
    (replay,) = nodes
    assert replay.parameters[1] == {'use_sim_time': True, 'topic': 'demo/skeletons',
                                    'wait_for_subscribers': 1, 'loop': False,
                                    'files': ['/data/walk.bvh']}
    assert predictor_arg['input_topic'] == 'demo/skeletons' and replay.namespace == 'robot1'


def test_rviz_is_refused_where_absent_and_follows_the_namespace(tmp_path, monkeypatch):
    arg = _defaults(rviz='true', namespace='robot1')
    with pytest.raises(plan.LaunchPlanError, match='rviz2 is not installed'):
        plan.rviz_plan(arg, CONFIG, tmp_path, get_package_prefix)  # not on this machine
    # A prefix that holds rviz2 in its ament index: the plan is made.
    prefix = tmp_path / 'prefix'
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'rviz2'
    marker.parent.mkdir(parents=True)
    marker.touch()
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    rviz = plan.rviz_plan(arg, CONFIG, tmp_path / 'rviz', get_package_prefix)
    assert rviz.package == 'rviz2' and rviz.namespace == 'robot1'
    text = Path(rviz.arguments[1]).read_text()
    assert 'Value: /robot1/motion_predictor/markers' in text
    assert 'Value: /motion_predictor/markers' not in text
    template = (CONFIG / 'predict.rviz').read_text()
    assert plan.rviz_config_text(template, '') == template
    assert len(plan.rviz_config_text(template, '/a/b').splitlines()) == len(template.splitlines())
    assert '/a/b/motion_predictor/markers' in plan.rviz_config_text(template, '/a/b')


# ------------------------------------------------------------- shutdown rules

@pytest.mark.parametrize('start', ['configuring', 'errorprocessing'])
def test_every_failed_transition_into_unconfigured_fails_the_launch(start):
    """Configure returning FAILURE, or any transition raising (errorprocessing)."""
    decision = plan.on_predictor_transition(start, 'unconfigured', launch_shutting_down=False)
    assert decision.shutdown and decision.failed and decision.level == 'error'
    assert plan.PREDICTOR_NAME in decision.message


@pytest.mark.parametrize('start, goal', [('cleaningup', 'unconfigured'),
                                         ('configuring', 'inactive'),
                                         ('activating', 'active'),
                                         ('errorprocessing', 'finalized')])
def test_other_transitions_leave_the_launch_running(start, goal):
    assert plan.on_predictor_transition(start, goal, False) == plan.ExitDecision()


def test_a_launch_already_shutting_down_emits_no_second_shutdown():
    """Ctrl-C: the predictor exits (0, or killed by the launch's escalation): nothing more."""
    for code in (0, 1, -2, -9, -15):
        assert plan.on_required_exit('motion_predictor', code, True) == plan.ExitDecision()
    assert plan.on_predictor_transition('configuring', 'unconfigured', True) == \
        plan.ExitDecision()


def test_a_node_ending_by_itself_with_0_shuts_the_launch_down_cleanly():
    decision = plan.on_required_exit('motionte_replay', 0, False, done='finished')
    assert decision == plan.ExitDecision(
        'info', 'motionte_replay finished: shutting the launch down', shutdown=True)


@pytest.mark.parametrize('code, text', [(-9, 'exit code -9 (SIGKILL)'), (1, 'exit code 1'),
                                        (-11, 'exit code -11 (SIGSEGV)'),
                                        (-99, 'exit code -99')])
def test_a_required_node_that_dies_is_an_error_with_its_code_and_fails_the_launch(code, text):
    decision = plan.on_required_exit('motion_predictor', code, False)
    assert decision.level == 'error' and decision.shutdown and decision.failed
    assert text in decision.message and 'motion_predictor' in decision.message


def test_the_launch_files_take_their_shutdown_rules_from_the_plan():
    """The handlers call launch_plan's decisions (through launch_actions), not their own."""
    actions = (REPO / 'motionte_ros' / 'ros' / 'launch_actions.py').read_text()
    for name in ('on_required_exit', 'on_predictor_transition', 'is_shutdown'):
        assert name in actions
    predict = (REPO / 'launch' / 'predict.launch.py').read_text()
    demo = (REPO / 'launch' / 'demo.launch.py').read_text()
    assert 'launch_actions.on_required_exit(plan.PREDICTOR_NAME)' in predict
    assert 'launch_actions.shutdown_when_unconfigured(predictor)' in predict
    assert "goal_state='unconfigured'" not in predict  # one path only, was handled here
    assert 'launch_actions.on_required_exit(' in demo
    for text in (predict, demo):
        assert 'Shutdown(' not in text  # every Shutdown comes from a decision
