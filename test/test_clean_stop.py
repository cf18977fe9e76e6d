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

"""A stop is silent: predictor processes with input flowing get SIGINT or SIGTERM, exit 0."""

import contextlib
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from motionte_ros.body import skeleton  # noqa: E402, I100
from motionte_ros.msg import MotionForecast, Skeleton  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, QoSReliabilityPolicy  # noqa: E402
from ros_helpers import ros_context  # noqa: E402

TOPIC = '/stop_test/skeletons'
BODIES = 10
RATE_HZ = 120.0
# (node name, signal): SIGINT as a launch or a terminal sends it, SIGTERM as a
# supervisor does; each a few times, while frames of 10 bodies arrive at 120 Hz.
STOPS = (('stop_a', signal.SIGINT), ('stop_b', signal.SIGTERM), ('stop_c', signal.SIGINT),
         ('stop_d', signal.SIGTERM), ('stop_e', signal.SIGINT), ('stop_f', signal.SIGTERM))
NOISE = ('FATAL', 'Traceback', 'Exception in', 'NoneType', 'ERROR')


@pytest.fixture(scope='module')
def model_path(tiny_checkpoint):
    return tiny_checkpoint


def _restore_sigint():
    """In the child: SIGINT as in a terminal (a non-interactive parent may ignore it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextlib.contextmanager
def _predictor(model_path, name, log_path):
    """Run a predictor in a session of its own (signals reach it only from the test)."""
    out = open(log_path, 'wb')
    proc = subprocess.Popen(
        [sys.executable, '-m', 'motionte_ros.ros.predictor_node', '--ros-args',
         '-r', f'__node:={name}', '-p', f'model_path:={model_path}',
         '-p', f'input_topic:={TOPIC}'],
        stdout=out, stderr=subprocess.STDOUT, env=dict(os.environ), start_new_session=True,
        preexec_fn=_restore_sigint)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        out.close()


def test_sigint_and_sigterm_with_input_flowing_exit_0_without_a_fatal_line(tmp_path, model_path):
    logs = {name: tmp_path / f'{name}.log' for name, _ in STOPS}
    with contextlib.ExitStack() as stack:
        procs = {name: stack.enter_context(_predictor(model_path, name, logs[name]))
                 for name, _ in STOPS}
        context = stack.enter_context(ros_context())
        node = rclpy.create_node('stop_test', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        pub = node.create_publisher(Skeleton, TOPIC, QoSProfile(
            depth=100, reliability=QoSReliabilityPolicy.RELIABLE))
        forecasts = {name: [] for name in procs}
        for name in procs:
            node.create_subscription(MotionForecast, f'/{name}/forecast',
                                     forecasts[name].append, 10)
        pose = skeleton.rest_pose_m() + [0.0, 0.0, 0.9]
        tick = [0]

        def publish_for(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                stamp = node.get_clock().now().nanoseconds
                wave = 0.05 * np.sin(tick[0] / 20.0)
                for body in range(BODIES):
                    pub.publish(conv.skeleton_to_msg(stamp, 'world', f'b{body}',
                                                     skeleton.JOINT_NAMES, pose + wave + body))
                tick[0] += 1
                executor.spin_once(timeout_sec=1.0 / RATE_HZ)

        deadline = time.monotonic() + 90.0
        while time.monotonic() < deadline and not all(forecasts.values()):
            assert all(p.poll() is None for p in procs.values()), \
                {n: logs[n].read_text()[-2000:] for n, p in procs.items() if p.poll() is not None}
            publish_for(0.5)
        assert all(forecasts.values()), {n: len(f) for n, f in forecasts.items()}
        for name, signum in STOPS:  # one after the other, input flowing all along
            publish_for(0.3)
            procs[name].send_signal(signum)
        codes = {}
        for name, proc in procs.items():
            end = time.monotonic() + 20.0
            while proc.poll() is None and time.monotonic() < end:
                publish_for(0.1)
            codes[name] = proc.poll()
        executor.shutdown()
        node.destroy_node()
    for name, signum in STOPS:
        text = logs[name].read_text()
        assert codes[name] == 0, (name, signum, codes[name], text[-3000:])
        assert not [w for w in NOISE if w in text], (name, signum, text[-3000:])
