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
What every node shares: its read-only parameters and the one `main`.

`main` spins until SIGINT or SIGTERM and reports start-up errors.
"""

import os
import signal
import sys
import threading
from typing import Any, Callable, Optional, Sequence, Tuple, Type

from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


EXECUTOR_ENV = 'MOTIONTE_EXECUTOR'  # single (default) or events: see docs/node.md
EXECUTORS = ('single', 'events')
SPIN_SLICE_S = 0.1  # the longest a stop request waits for the spin loop to see it

_stop_requested = threading.Event()


def declare_read_only(node: Node, parameters: Sequence[Tuple[str, Any, str]]) -> Tuple[str, ...]:
    """Declare (name, default, description) parameters read-only on `node`; return the names."""
    for name, default, description in parameters:
        node.declare_parameter(name, default, ParameterDescriptor(
            description=description, read_only=True))
    return tuple(name for name, _, _ in parameters)


def request_stop(*_):
    """
    Ask run_node's spin loop to end once the callback now running has returned.

    The SIGINT and SIGTERM handlers (and a node's own exit, e.g. the
    predictor's shutdown transition) only ask: shutting the context down
    inside a callback (as rclpy's handlers would) destroys the node under
    it, and what it then publishes raises inside the executor.
    """
    _stop_requested.set()


def make_executor(context=None, default: str = 'single') -> Executor:
    """
    Return the executor named by $MOTIONTE_EXECUTOR, else `default`: `single` or `events`.

    `events` is rclpy.experimental.EventsExecutor, the predictor's default
    (lower latency, measured: bench/bench_latency.py --executors single,events,
    docs/node.md); `single` is rclpy's SingleThreadedExecutor.
    """
    choice = os.environ.get(EXECUTOR_ENV, '') or default
    if choice == 'single':
        return SingleThreadedExecutor(context=context)
    if choice == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    raise ValueError(f'{EXECUTOR_ENV}={choice!r} is not one of {EXECUTORS}')


def spin(executor: Executor):
    """
    Spin `executor` until its context shuts down or request_stop() is called.

    Spun in slices of SPIN_SLICE_S: the EventsExecutor's spin() blocks in
    C++, where the Python signal handlers never get to run, and between two
    slices no callback is running.
    """
    while executor.context.ok() and not _stop_requested.is_set():
        executor.spin_once(timeout_sec=SPIN_SLICE_S)


def run_node(make_node: Callable[[], Node], name: str,
             startup_errors: Tuple[Type[BaseException], ...] = (ValueError,),
             args=None, on_exit: Optional[Callable[[Node], None]] = None,
             executor_name: str = 'single') -> int:
    """
    Create a node and spin it; return 0 after SIGINT or SIGTERM, 1 if it cannot start.

    SIGINT and SIGTERM (what a background process gets, since it ignores
    SIGINT) are handled in Python by request_stop: the spin loop ends between
    two callbacks, then the executor stops, the node is destroyed and the
    context shut down, in that order, so no callback runs on a destroyed node
    or publishes into a shut-down context (rclpy's own handlers shut the
    context down at once, under a running callback; its SIGTERM handler let a
    process that had imported torch die of the signal, status 143).  A
    shutdown of the context from elsewhere during start-up, or KeyboardInterrupt,
    is a clean stop too.  `startup_errors` raised
    while the node is being made are printed as one line naming the node;
    anything else is a bug and propagates.  `on_exit` runs before the node is
    destroyed (e.g. to write a report).  `executor_name`: make_executor's
    default ($MOTIONTE_EXECUTOR overrides it).
    """
    _stop_requested.clear()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, request_stop)
    node: Optional[Node] = None
    executor: Optional[Executor] = None
    try:
        executor = make_executor(default=executor_name)
        node = make_node()
        executor.add_node(node)
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as e:  # noqa: B902 (sorted below: clean stop, start-up error or bug)
        if not rclpy.ok():
            return 0
        if node is not None or not isinstance(e, startup_errors):
            raise
        print(f'[{name}] cannot start: {e}', file=sys.stderr, flush=True)
        return 1
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
        # Stopped: a stop request now (a launch or a test that saw the node end by
        # itself) must not kill the exiting interpreter, which restores the default
        # handlers (death by the signal) for every handler but SIG_IGN.
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)
    return 0
