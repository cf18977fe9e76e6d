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
The launch files' shutdown handlers: launch_plan's decisions turned into launch actions.

Imports `launch` and `launch_ros` (a ROS 2 distro only); the decisions
themselves are motionte_ros/ros/launch_plan.py, tested without them.
"""

from launch.actions import EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event import Event
from launch.event_handler import EventHandler
from launch.events import Shutdown
import launch.logging
from launch_ros.event_handlers import OnStateTransition
from motionte_ros.ros import launch_plan as plan

_logger = launch.logging.get_logger('motionte_ros.launch')


class RequiredNodeFailed(RuntimeError):
    """Raised while the launch handles LaunchFailed: it shuts down and run() returns 1."""


class LaunchFailed(Event):
    """The launch must end with a non-zero status (see carry_out)."""

    def __init__(self, message: str):
        """Carry the reason."""
        super().__init__()
        self.message = message


def _fail(context):
    raise RequiredNodeFailed(context.locals.event.message)


def carry_out(decision: plan.ExitDecision) -> list:
    """Log the decision at its level; return the actions that shut down or fail the launch."""
    if decision.level:
        getattr(_logger, decision.level)(decision.message)
    if decision.failed:
        # launch's one way to a non-zero status: an exception while it processes an
        # event (it logs it, shuts down with it as the reason, and run() returns 1).
        # Raised for an event of its own, so that every other handler of the event
        # being handled now (a ProcessExited: launch_testing's) still sees it.
        event = LaunchFailed(decision.message)
        return [RegisterEventHandler(EventHandler(matcher=lambda e: e is event,
                                                  entities=OpaqueFunction(function=_fail))),
                EmitEvent(event=event)]
    if decision.shutdown:
        return [EmitEvent(event=Shutdown(reason=decision.message))]
    return []


def on_required_exit(name: str, done: str = 'exited'):
    """Return an OnProcessExit `on_exit` callback: shut down (or fail) when `name` ends."""
    def on_exit(event, context):
        return carry_out(plan.on_required_exit(name, event.returncode, context.is_shutdown,
                                               done))
    return on_exit


def shutdown_when_unconfigured(predictor) -> OnStateTransition:
    """Return the handler that ends the launch when the predictor fails into unconfigured."""
    def decide(context):
        event = context.locals.event
        return carry_out(plan.on_predictor_transition(event.start_state, event.goal_state,
                                                      context.is_shutdown))
    return OnStateTransition(target_lifecycle_node=predictor, goal_state='unconfigured',
                             entities=[OpaqueFunction(function=decide)])
