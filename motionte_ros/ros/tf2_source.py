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
The tf2 transform source: tf2_ros.Buffer + TransformListener, lookups at the message stamp.

tf2_ros ships with every ROS 2 distro but is on no Python registry, so it is
imported where available; `TF2_MISSING` says why not otherwise.  The
listener has a node of its own (`<predictor>_tf_listener`, in the predictor's
namespace and context), spun by an executor on a thread of its own, so the
predictor's executor never runs tf callbacks and the predictor never waits
for tf: a lookup answers at once, and a frame whose transform is not there
yet waits in motionte_ros.online.transform_queue.  `close` stops the thread
and destroys the node; a context shut down by SIGINT/SIGTERM ends its spin
quietly.
"""

import threading
from typing import Optional

from motionte_ros.online.frames import RigidTransform, TransformSource
from motionte_ros.ros import conversions as conv
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, ShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.time import Time

try:
    import tf2_ros
    TF2_MISSING = ''
except ImportError as e:  # not on any registry: only in a ROS 2 distro's install
    tf2_ros = None
    TF2_MISSING = f'tf2_ros is not importable ({e})'

JOIN_TIMEOUT_S = 2.0


class Tf2Source(TransformSource):
    """Transforms from /tf and /tf_static, looked up at each frame's stamp without waiting."""

    def __init__(self, node: Node, cache_s: float = 10.0):
        """Listen to /tf on a node and thread of its own; raise ValueError without tf2_ros."""
        if tf2_ros is None:
            raise ValueError(f'fixed_frame without static_transform_child needs tf2: '
                             f'{TF2_MISSING}; set the static_transform_* parameters for a '
                             'fixed camera')
        name = f'{node.get_name()}_tf_listener'
        # Its own name and namespace before the global ones (a launch's __node:= remap
        # names the predictor); the global /tf remaps still apply.
        self._node = Node(name, namespace=node.get_namespace(), context=node.context,
                          cli_args=['--ros-args', '-r', f'__node:={name}',
                                    '-r', f'__ns:={node.get_namespace()}'],
                          start_parameter_services=False, enable_rosout=False)
        self._buffer = tf2_ros.Buffer(cache_time=Duration(seconds=cache_s))
        self._listener = tf2_ros.TransformListener(self._buffer, self._node, spin_thread=False)
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, name=name, daemon=True)
        self._thread.start()
        # source frame -> (the transform's numbers, RigidTransform): the quaternion
        # conversion (scipy, ~0.13 ms) runs only when the transform changed.
        self._last: dict = {}

    def _spin(self):
        """Run the listener's callbacks until close() or the context's shutdown."""
        try:
            self._executor.spin()
        except (ExternalShutdownException, ShutdownException):
            pass  # SIGINT/SIGTERM or close(): a clean stop

    def lookup(self, target_frame: str, source_frame: str,
               stamp_ns: int) -> Optional[RigidTransform]:
        """Return the transform at `stamp_ns` if the buffer has it now; None otherwise."""
        if target_frame == source_frame:
            return RigidTransform.identity(target_frame)
        try:
            msg = self._buffer.lookup_transform(target_frame, source_frame,
                                                Time(nanoseconds=stamp_ns))
        except tf2_ros.TransformException:
            return None
        t, q = msg.transform.translation, msg.transform.rotation
        key = (msg.header.frame_id, t.x, t.y, t.z, q.x, q.y, q.z, q.w)
        last = self._last.get(source_frame)
        if last is None or last[0] != key:
            last = self._last[source_frame] = (key, conv.transform_from_msg(msg))
        return last[1]

    def close(self):
        """Stop the listener's thread and destroy its node (idempotent)."""
        if self._node is None:
            return
        self._executor.shutdown(timeout_sec=JOIN_TIMEOUT_S)
        self._thread.join(timeout=JOIN_TIMEOUT_S)
        self._listener.unregister()
        self._node.destroy_node()
        self._node = None
