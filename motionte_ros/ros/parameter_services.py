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
A node's parameter services on a thread of their own, refusing oversized requests.

rclpy reads a request into Python objects before any callback sees it: a
SetParameters of 10^5 entries took seconds, and on the node's own executor
no input was forecast meanwhile (the body fell to 3.7 Hz for 9.5 s).  Here the
six services (`<node>/set_parameters`, ...) are rclpy's own ParameterService,
served by a hidden helper node spun on its own thread, so reading such a
request delays no input callback; and a request of more than
MAX_REQUEST_ENTRIES entries is refused at once (one result saying so) instead
of being applied entry by entry.
"""

import threading

from rcl_interfaces.msg import ListParametersResult, SetParametersResult
from rcl_interfaces.srv import (DescribeParameters, GetParameters, GetParameterTypes,
                                ListParameters, SetParameters, SetParametersAtomically)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter_service import ParameterService

MAX_REQUEST_ENTRIES = 1000  # parameters (or names) of one request; the predictor has ~40
SPIN_SLICE_S = 0.1

_ENTRIES = {  # service type -> the request's list field
    DescribeParameters: 'names', GetParameters: 'names', GetParameterTypes: 'names',
    ListParameters: 'prefixes', SetParameters: 'parameters',
    SetParametersAtomically: 'parameters'}


def refusal(srv_type, entries: int):
    """Return the response of `srv_type` to a request of `entries` (too many) entries."""
    reason = (f'a request of {entries} entries is refused: at most {MAX_REQUEST_ENTRIES} '
              'entries per request')
    response = srv_type.Response()
    if srv_type is SetParameters:
        response.results = [SetParametersResult(successful=False, reason=reason)]
    elif srv_type is SetParametersAtomically:
        response.result = SetParametersResult(successful=False, reason=reason)
    elif srv_type is ListParameters:
        response.result = ListParametersResult()
    return response  # Describe/Get/GetTypes: empty, as rclpy answers an unknown name


class _ServiceHost:
    """What ParameterService needs of a node: the owner's parameters, the helper's services."""

    def __init__(self, owner: Node, helper: Node):
        self._owner, self._helper = owner, helper

    def get_name(self) -> str:
        """Return the owner's full name: the services get absolute names under it."""
        return self._owner.get_fully_qualified_name()

    def create_service(self, srv_type, name, callback, **kwargs):
        """Create the service on the helper node, refusing oversized requests first."""
        field = _ENTRIES[srv_type]

        def bounded(request, response):
            entries = len(getattr(request, field))
            if entries > MAX_REQUEST_ENTRIES:
                return refusal(srv_type, entries)
            return callback(request, response)
        return self._helper.create_service(srv_type, name, bounded, **kwargs)

    def __getattr__(self, name):
        return getattr(self._owner, name)  # get_parameter, set_parameters_atomically, ...


class ParameterServices:
    """Serve `owner`'s parameter services from a helper node on a thread of its own."""

    def __init__(self, owner: Node):
        """Start serving; `owner` must be made with start_parameter_services=False."""
        self.node = Node(f'_{owner.get_name()}_parameters', namespace=owner.get_namespace(),
                         context=owner.context, use_global_arguments=False,
                         start_parameter_services=False, enable_rosout=False)
        self._host = _ServiceHost(owner, self.node)  # ParameterService keeps a weak reference
        self._service = ParameterService(self._host)
        self._executor = SingleThreadedExecutor(context=owner.context)
        self._executor.add_node(self.node)
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._spin, name='parameter_services',
                                        daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            while self._executor.context.ok() and not self._stopping.is_set():
                self._executor.spin_once(timeout_sec=SPIN_SLICE_S)
        except ExternalShutdownException:
            pass
        except Exception:  # noqa: B902 - after a shutdown: a clean stop; else a bug
            if self._executor.context.ok() and not self._stopping.is_set():
                raise

    def stop(self):
        """Stop the thread and destroy the helper node (idempotent)."""
        if self._stopping.is_set():
            return
        self._stopping.set()
        self._thread.join(timeout=2 * SPIN_SLICE_S + 1.0)
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
