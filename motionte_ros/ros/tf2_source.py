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
listener spins on a thread of its own, so a lookup that waits (at most
`timeout_s`) inside the node's input callback sees /tf arrive meanwhile.
"""

from typing import Optional

from motionte_ros.online.frames import RigidTransform, TransformSource
from motionte_ros.ros import conversions as conv
from rclpy.duration import Duration
from rclpy.time import Time

try:
    import tf2_ros
    TF2_MISSING = ''
except ImportError as e:  # not on any registry: only in a ROS 2 distro's install
    tf2_ros = None
    TF2_MISSING = f'tf2_ros is not importable ({e})'


class Tf2Source(TransformSource):
    """Transforms from /tf and /tf_static, looked up at each frame's stamp."""

    def __init__(self, node, timeout_s: float, cache_s: float = 10.0):
        """Listen to /tf on a thread of its own; raise ValueError without tf2_ros."""
        if tf2_ros is None:
            raise ValueError(f'fixed_frame without static_transform_child needs tf2: '
                             f'{TF2_MISSING}; set the static_transform_* parameters for a '
                             'fixed camera')
        self._buffer = tf2_ros.Buffer(cache_time=Duration(seconds=cache_s), node=node)
        self._listener = tf2_ros.TransformListener(self._buffer, None, spin_thread=True)
        self._timeout = Duration(seconds=timeout_s)
        # source frame -> (the transform's numbers, RigidTransform): the quaternion
        # conversion (scipy, ~0.13 ms) runs only when the transform changed.
        self._last: dict = {}

    def lookup(self, target_frame: str, source_frame: str,
               stamp_ns: int) -> Optional[RigidTransform]:
        """Return the transform at `stamp_ns`, waiting up to the timeout; None if none."""
        if target_frame == source_frame:
            return RigidTransform.identity(target_frame)
        try:
            msg = self._buffer.lookup_transform(target_frame, source_frame,
                                                Time(nanoseconds=stamp_ns),
                                                timeout=self._timeout)
        except tf2_ros.TransformException:
            return None
        t, q = msg.transform.translation, msg.transform.rotation
        key = (msg.header.frame_id, t.x, t.y, t.z, q.x, q.y, q.z, q.w)
        last = self._last.get(source_frame)
        if last is None or last[0] != key:
            last = self._last[source_frame] = (key, conv.transform_from_msg(msg))
        return last[1]
