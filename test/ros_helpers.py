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

"""Helpers for tests that use a real ROS graph: private contexts and node processes."""

import contextlib
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

REPO = Path(__file__).resolve().parents[1]


@contextlib.contextmanager
def ros_context():
    """Yield an initialised private rclpy Context, shut down afterwards."""
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)


def spin_until(executor, condition, timeout_s: float) -> bool:
    """Spin `executor` until `condition()` is true or `timeout_s` passes; return the result."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        executor.spin_once(timeout_sec=0.05)
    return bool(condition())


@contextlib.contextmanager
def node_process(args, log_path=None):
    """
    Run `python <args>` as a separate process; stop it with SIGTERM afterwards.

    A process started in the background by a non-interactive shell ignores
    SIGINT, so nodes must (and here do) stop on SIGTERM.  Yields the Popen.
    """
    out = open(log_path, 'wb') if log_path else subprocess.DEVNULL
    proc = subprocess.Popen([sys.executable, *map(str, args)], stdout=out,
                            stderr=subprocess.STDOUT, env=dict(os.environ))
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if log_path:
            out.close()
