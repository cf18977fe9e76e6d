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

"""Shared test set-up: DDS isolation, CPU threads and fixtures."""

import os
from pathlib import Path

import pytest

# Isolate this run's DDS traffic before anything imports rclpy: a domain of
# its own and localhost-only discovery, so two runs on one machine never
# hear each other.  Child processes inherit the environment.
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', str(Path(__file__).resolve().parents[1]
                                         / 'build' / 'ros_log'))
os.environ.setdefault('MPLBACKEND', 'Agg')


def pytest_configure(config):
    """Register the markers: `slow` tests run in CI (scripts/test.sh runs everything)."""
    config.addinivalue_line('markers', 'slow: a smoke test of a minute or more; CI runs it')


@pytest.fixture(scope='session')
def tiny_checkpoint(tmp_path_factory):
    """Return the path of a tiny H-TE checkpoint trained on synthetic motion (seconds)."""
    from motionte_ros.training.tiny import make_tiny_checkpoint
    return make_tiny_checkpoint(tmp_path_factory.mktemp('tiny_checkpoint') / 'h_te_tiny.pt')


@pytest.fixture(scope='session')
def shipped_shape_checkpoint(tmp_path_factory):
    """Return a tiny H-TE checkpoint with the shipped model's window: 10 frames in, 100 out."""
    from motionte_ros.training.tiny import make_tiny_checkpoint
    from motionte_ros.training.tiny import SHIPPED_INPUT_FRAMES, SHIPPED_OUTPUT_FRAMES
    return make_tiny_checkpoint(tmp_path_factory.mktemp('shipped_shape') / 'h_te_tiny_in10.pt',
                                SHIPPED_INPUT_FRAMES, SHIPPED_OUTPUT_FRAMES)


@pytest.fixture(autouse=True)
def _denormals_restored():
    """
    Turn flush-to-zero off again after each test.

    Commands under test call cpu.use_cpu, which sets it for the whole
    process; hypothesis refuses to draw floats while subnormals are flushed.
    """
    yield
    import torch
    torch.set_flush_denormal(False)
