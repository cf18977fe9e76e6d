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

"""A second process for the parameter-service attack: one SetParameters of N entries."""

import sys
import time

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
import rclpy


def main():
    """Build the request, print 'ready', send it on a line from stdin, print the answer."""
    service, entries = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node('parameter_flood')
    client = node.create_client(SetParameters, service)
    if not client.wait_for_service(timeout_sec=30.0):
        print('no service', flush=True)
        return 1
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=15.0)
    request = SetParameters.Request(parameters=[
        Parameter(name='markers_rate_hz', value=value) for _ in range(entries)])
    print('ready', flush=True)
    sys.stdin.readline()
    start = time.monotonic()
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=60.0)
    results = future.result().results if future.done() else None
    print(f'answered {None if results is None else len(results)} '
          f'{results[0].reason if results else ""!r} in {time.monotonic() - start:.1f} s',
          flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
