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

"""The transform queue: frames wait for tf off the callback, per body; none lost uncounted."""

from collections import Counter

from hypothesis import given, settings
from hypothesis import strategies as st
from motionte_ros.online.transform_queue import (NO_TRANSFORM, TRANSFORM_QUEUE_FULL,
                                                 TransformQueue, TransformQueueConfig)
import pytest

MS = 1_000_000


class Tf:
    """A transform source by frame id: known frames map, others have no transform yet."""

    def __init__(self, *known):
        self.known = set(known)
        self.lookups = 0

    def __call__(self, frame):
        self.lookups += 1
        body, stamp, frame_id = frame
        return (body, stamp, 'world') if frame_id in self.known else None


def _queue(tf, **config):
    return TransformQueue(TransformQueueConfig(**config), tf, lambda frame: frame[0])


def test_a_frame_with_its_transform_is_ready_at_once():
    result = _queue(Tf('cam')).process([(('a', 1, 'cam'), 5)], now_ns=5)
    assert result.ready == [(('a', 1, 'world'), 5)] and result.dropped == []


def test_without_waiting_a_frame_without_transform_is_dropped_at_once():
    queue = _queue(Tf(), max_wait_s=0.0)
    result = queue.process([(('a', 1, 'cam'), 0)], now_ns=0)
    assert result.dropped == [(('a', 1, 'cam'), NO_TRANSFORM)] and queue.held() == 0


def test_a_held_frame_is_released_in_order_with_its_arrival_once_tf_arrives():
    tf = Tf()
    queue = _queue(tf, max_wait_s=0.05)
    assert queue.process([(('a', 1, 'cam'), 0)], now_ns=0).ready == []
    # Its next frame waits behind it without a lookup of its own.
    lookups = tf.lookups
    assert queue.process([(('a', 2, 'cam'), 10 * MS)], now_ns=10 * MS).ready == []
    assert tf.lookups == lookups + 1 and queue.held() == 2  # only the oldest is retried
    tf.known.add('cam')
    result = queue.process([(('a', 3, 'cam'), 20 * MS)], now_ns=20 * MS)
    assert result.ready == [(('a', 1, 'world'), 0), (('a', 2, 'world'), 10 * MS),
                            (('a', 3, 'world'), 20 * MS)]
    assert queue.held() == 0


def test_a_frame_waits_at_most_max_wait_then_is_dropped_and_counted():
    queue = _queue(Tf(), max_wait_s=0.05)
    queue.process([(('a', 1, 'cam'), 0), (('a', 2, 'cam'), 40 * MS)], now_ns=40 * MS)
    result = queue.process([], now_ns=60 * MS)  # a timer tick: the first waited 60 ms
    assert result.dropped == [(('a', 1, 'cam'), NO_TRANSFORM)] and queue.held() == 1
    assert queue.process([], now_ns=91 * MS).dropped == [(('a', 2, 'cam'), NO_TRANSFORM)]
    assert queue.held() == 0


def test_a_body_without_transform_does_not_delay_the_others():
    queue = _queue(Tf('cam'), max_wait_s=0.05)
    frames = [(('lost', k, 'nowhere'), k * MS) for k in range(3)]
    frames += [(('good', k, 'cam'), k * MS) for k in range(3)]
    result = queue.process(frames, now_ns=3 * MS)
    assert [f for f, _ in result.ready] == [('good', k, 'world') for k in range(3)]
    assert queue.held() == 3 and result.dropped == []


def test_a_full_body_drops_its_own_oldest_frame_not_another_bodys():
    queue = _queue(Tf(), max_wait_s=1.0, max_held_per_body=2, max_held=4)
    queue.process([(('b', 0, 'x'), 0)], now_ns=0)
    result = queue.process([(('a', k, 'x'), 0) for k in range(3)], now_ns=0)
    assert result.dropped == [(('a', 0, 'x'), TRANSFORM_QUEUE_FULL)] and queue.held() == 3


def test_when_all_bodies_hold_the_maximum_the_body_holding_most_gives_way():
    queue = _queue(Tf(), max_wait_s=1.0, max_held_per_body=3, max_held=4)
    queue.process([(('a', k, 'x'), 0) for k in range(3)] + [(('b', 0, 'x'), 0)], now_ns=0)
    result = queue.process([(('c', 0, 'x'), 0)], now_ns=0)
    assert result.dropped == [(('a', 0, 'x'), TRANSFORM_QUEUE_FULL)] and queue.held() == 4
    assert sorted(f for f, _ in queue.clear()) == [('a', 1, 'x'), ('a', 2, 'x'),
                                                   ('b', 0, 'x'), ('c', 0, 'x')]
    assert queue.held() == 0


def test_config_refuses_bad_bounds():
    with pytest.raises(ValueError, match='max_wait_s'):
        TransformQueueConfig(max_wait_s=-1.0)
    with pytest.raises(ValueError, match='max_held'):
        TransformQueueConfig(max_held_per_body=8, max_held=4)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from('abc'), st.sampled_from(['cam', 'nowhere']),
                          st.integers(0, 30), st.booleans()), max_size=60),
       st.integers(1, 4), st.integers(0, 4))
def test_every_frame_comes_back_once_ready_or_dropped_and_each_body_in_order(
        steps, per_body, extra):
    """Any input, any tf timing: each frame is ready or dropped once; a body's ready in order."""
    tf = Tf()
    queue = _queue(tf, max_wait_s=0.02, max_held_per_body=per_body, max_held=per_body + extra)
    now_ns, seen, ready = 0, Counter(), []
    for stamp, (body, frame_id, advance_ms, tf_arrives) in enumerate(steps):
        now_ns += advance_ms * MS
        if tf_arrives:
            tf.known.add('cam')
        result = queue.process([((body, stamp, frame_id), now_ns)], now_ns)
        ready += [f for f, _ in result.ready]
        seen.update((f[0], f[1]) for f, _ in result.ready)
        seen.update((f[0], f[1]) for f, _ in result.dropped)
        assert queue.held() <= per_body + extra
    seen.update((f[0], f[1]) for f, _ in queue.clear())
    assert seen == Counter((body, stamp) for stamp, (body, *_) in enumerate(steps))
    for body in 'abc':
        stamps = [s for b, s, _ in ready if b == body]
        assert stamps == sorted(stamps)
