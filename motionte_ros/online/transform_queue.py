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
Input frames waiting for their transform into the fixed frame: hold, retry, drop.

A tf2 lookup never waits inside the input callback.  A frame whose
transform is not there yet (tf usually arrives a little after the camera
frame) is held, per body in arrival order, and retried on every later input
message and timer tick; it is dropped, and counted, once it has waited
`max_wait_s`, or when its body (or all bodies together) hold too many.  A
body whose frame has no transform holds only its own frames: the others are
transformed at once.  Every frame offered comes back exactly once, as ready
or as dropped with its reason.
"""

from collections import deque
from dataclasses import dataclass
from typing import Callable, Deque, Dict, Generic, Iterable, List, Optional, Tuple, TypeVar

NS_PER_S = 1_000_000_000
NO_TRANSFORM = 'no_transform'                  # waited max_wait_s, or waiting is off
TRANSFORM_QUEUE_FULL = 'transform_queue_full'  # its body or all bodies held too many
DROP_REASONS = (NO_TRANSFORM, TRANSFORM_QUEUE_FULL)

T = TypeVar('T')


@dataclass(frozen=True)
class TransformQueueConfig:
    """How long and how many input frames may wait for their transform."""

    max_wait_s: float = 0.05       # transform_timeout_s; 0: no wait, dropped at once
    max_held_per_body: int = 32    # about 0.5 s of a 60 Hz body
    max_held: int = 256            # all bodies together

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if not self.max_wait_s >= 0.0:
            raise ValueError('TransformQueueConfig: max_wait_s must be >= 0')
        if self.max_held_per_body < 1 or self.max_held < self.max_held_per_body:
            raise ValueError('TransformQueueConfig: max_held_per_body must be >= 1 and '
                             'max_held >= max_held_per_body')


@dataclass
class QueueResult(Generic[T]):
    """What one call released: frames ready (transformed) and frames dropped."""

    ready: List[Tuple[T, int]]    # (transformed frame, arrival_ns), in arrival order per body
    dropped: List[Tuple[T, str]]  # (frame as offered, reason)


class TransformQueue(Generic[T]):
    """Frames waiting for a transform, per body in arrival order; never waits itself."""

    def __init__(self, config: TransformQueueConfig, transform: Callable[[T], Optional[T]],
                 body_of: Callable[[T], str]):
        """Hold frames that `transform` (frame -> transformed frame, or None) cannot map yet."""
        self.config = config
        self._transform = transform
        self._body_of = body_of
        self._held: Dict[str, Deque[Tuple[T, int]]] = {}  # body -> (frame, arrival_ns)
        self._count = 0

    def held(self) -> int:
        """Return how many frames are waiting."""
        return self._count

    def process(self, frames: Iterable[Tuple[T, int]], now_ns: int) -> QueueResult:
        """Retry the held frames, then offer `frames` ((frame, arrival_ns)); return both."""
        result = QueueResult([], [])
        self._retry(now_ns, result)
        for frame, arrival_ns in frames:
            body = self._body_of(frame)
            if body in self._held:  # behind its own earlier frames, in order
                self._hold(body, frame, arrival_ns, result)
                continue
            transformed = self._transform(frame)
            if transformed is not None:
                result.ready.append((transformed, arrival_ns))
            elif self.config.max_wait_s > 0.0:
                self._hold(body, frame, arrival_ns, result)
            else:
                result.dropped.append((frame, NO_TRANSFORM))
        return result

    def clear(self) -> List[Tuple[T, str]]:
        """Drop every held frame (the node stops); return them with reason no_transform."""
        dropped = [(frame, NO_TRANSFORM) for queue in self._held.values()
                   for frame, _ in queue]
        self._held.clear()
        self._count = 0
        return dropped

    def _retry(self, now_ns: int, result: QueueResult):
        """Release each body's held frames from the oldest until one still has no transform."""
        max_wait_ns = self.config.max_wait_s * NS_PER_S
        for body in list(self._held):
            queue = self._held[body]
            while queue:
                frame, arrival_ns = queue[0]
                if now_ns - arrival_ns > max_wait_ns:
                    queue.popleft()
                    self._count -= 1
                    result.dropped.append((frame, NO_TRANSFORM))
                    continue
                transformed = self._transform(frame)
                if transformed is None:
                    break  # the later frames of this body wait behind it
                queue.popleft()
                self._count -= 1
                result.ready.append((transformed, arrival_ns))
            if not queue:
                del self._held[body]

    def _hold(self, body: str, frame: T, arrival_ns: int, result: QueueResult):
        """Queue `frame` behind its body's; make room by dropping the oldest if full."""
        queue = self._held.setdefault(body, deque())
        if len(queue) >= self.config.max_held_per_body:
            self._drop_oldest(body, body, result)
        elif self._count >= self.config.max_held:  # the body holding most gives way
            self._drop_oldest(max(self._held, key=lambda b: len(self._held[b])), body, result)
        queue.append((frame, arrival_ns))
        self._count += 1

    def _drop_oldest(self, body: str, holding: str, result: QueueResult):
        """Drop the oldest held frame of `body` (queue_full); `holding` keeps its queue."""
        queue = self._held[body]
        result.dropped.append((queue.popleft()[0], TRANSFORM_QUEUE_FULL))
        self._count -= 1
        if not queue and body != holding:
            del self._held[body]
