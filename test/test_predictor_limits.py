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

"""The pure predictor under floods: body ids, joint names, long strings (no ROS)."""

from motionte_ros.body import skeleton
from motionte_ros.models import checkpoint
from motionte_ros.online.predictor import ACCEPTED, Predictor, PredictorConfig
import numpy as np
import pytest

NAMES = skeleton.JOINT_NAMES
T0_NS = 1_700_000_000_000_000_000
MS = 1_000_000


@pytest.fixture(scope='module')
def loaded(tiny_checkpoint):
    return checkpoint.load(tiny_checkpoint)


def _stream(predictor, seconds, flood_hz=0, real=(('real', 0.0),)):
    """
    Stream real bodies at 60 Hz (id, start s) beside new body ids at flood_hz, 1 ms ticks.

    Return {real id: forecasts}; each real frame is forecast at once, as the node does.
    """
    pose = skeleton.rest_pose_m()
    rng = np.random.default_rng(0)
    forecasts = {body: 0 for body, _ in real}
    sent = {body: 0 for body, _ in real}
    flood_every_ms = 1000 / flood_hz if flood_hz else np.inf
    flooded = 0
    for t_ms in range(int(seconds * 1000)):
        now_ns = T0_NS + t_ms * MS
        while flood_hz and flooded * flood_every_ms <= t_ms:
            predictor.add_frame(f'flood{flooded}', now_ns, 'world', NAMES, pose, now_ns=now_ns)
            flooded += 1
        for body, start_s in real:
            due_ms = (start_s + sent[body] / 60) * 1000
            if due_ms > t_ms:
                continue
            sent[body] += 1
            moved = pose + 0.01 * rng.standard_normal((24, 3))
            if predictor.add_frame(body, now_ns, 'world', NAMES, moved, now_ns=now_ns) \
                    in (ACCEPTED, 'reset_gap'):
                forecasts[body] += len(predictor.step(now_ns, [body]))
        if t_ms % 17 == 0:
            predictor.forget_stale(now_ns)
    return forecasts


def test_a_body_id_flood_does_not_starve_a_steady_body(loaded):
    config = PredictorConfig(max_bodies=10, forecast_interval_s=1 / 60)
    baseline = _stream(Predictor(loaded, config), 3.0)['real']
    assert baseline > 0.9 * 3 * 60 - 20  # warm-up: 0.25 s
    predictor = Predictor(loaded, config)
    # 1 kHz of new ids (3,000), and a second real body that appears during the flood.
    flooded = _stream(predictor, 3.0, flood_hz=1000, real=(('real', 0.0), ('late', 1.0)))
    assert flooded['real'] >= 0.9 * baseline, (flooded, baseline)
    # The late body got its slot on its second frame and then forecast at its rate.
    assert flooded['late'] >= 0.9 * (2.0 * 60 - 20), flooded
    counts = predictor.counters()
    assert counts['drop/too_many_bodies'] >= 2900
    # Replacements are bounded: the burst of max_bodies, then max_new_bodies_hz.
    assert counts['evicted'] <= 10 + 10 * 3
    assert set(predictor.body_ids()) >= {'real', 'late'}


def test_established_bodies_are_kept_until_idle_and_replacements_are_rate_limited(loaded):
    predictor = Predictor(loaded, PredictorConfig(max_bodies=2, max_new_bodies_hz=5.0))
    pose = skeleton.rest_pose_m()

    def add(body, t_ms):
        t_ns = T0_NS + int(t_ms * MS)
        return predictor.add_frame(body, t_ns, 'w', NAMES, pose, now_ns=t_ns)
    for i in range(10):  # two established bodies (10 frames each)
        assert add('a', 20 * i) == ACCEPTED and add('b', 20 * i + 5) == ACCEPTED
    assert [add('c', 200 + k) for k in range(2)] == ['too_many_bodies'] * 2
    # 'a' idle for longer than max_gap_s (0.5 s) has lost its track record: replaceable.
    add('b', 600)
    assert add('c', 790) == ACCEPTED and predictor.body_ids() == ('b', 'c')
    # 'c' is not established yet; 'd' may replace it (a token left), 'e' not at once.
    assert add('d', 791) == 'too_many_bodies' and add('d', 792) == ACCEPTED
    assert predictor.body_ids() == ('b', 'd')
    assert add('e', 793) == 'too_many_bodies' and add('e', 794) == 'too_many_bodies'
    assert add('e', 794 + 200) == ACCEPTED  # 0.2 s later: a token at 5 Hz
    assert predictor.forget_stale(T0_NS + 3000 * MS) == ['a', 'c', 'd', 'b', 'e']
    assert predictor.last_stale == ('b', 'e')


def test_joint_counts_string_lengths_and_the_name_cache_are_bounded(loaded):
    predictor = Predictor(loaded, PredictorConfig())
    pose = skeleton.rest_pose_m()

    def add(body='b', frame_id='w', names=NAMES, positions=pose, t_ms=0):
        t_ns = T0_NS + t_ms * MS
        return predictor.add_frame(body, t_ns, frame_id, names, positions, now_ns=t_ns)
    many = NAMES + tuple(f'extra{i}' for i in range(10_000 - 24))
    assert add(names=many, positions=np.zeros((10_000, 3))) == 'too_many_joints'
    long_name = NAMES[:-1] + ('x' * 1_000_000,)
    assert add(names=long_name) == 'joint_name_too_long'
    assert add(frame_id='f' * 1_000_000) == 'bad_frame_id'
    assert add(body='b' * 257) == 'bad_body_id'
    assert add(frame_id='f' * 256, body='b' * 256, names=NAMES[:-1] + ('x' * 256,)) == ACCEPTED
    # Churn: 300 tuples of 256 new names each (the most a frame may have).
    positions = np.vstack([pose, np.zeros((256 - 24, 3))])
    for i in range(300):
        names = NAMES + tuple(f'churn{i}_{j}' for j in range(256 - 24))
        assert add(body='c', names=names, positions=positions, t_ms=10 * i) == ACCEPTED
    assert predictor.name_cache_bytes() <= PredictorConfig().max_name_cache_bytes
    assert 1 < len(predictor._names) < 300
    counts = predictor.counters()
    assert counts['drop/too_many_joints'] == 1 and counts['drop/joint_name_too_long'] == 1
    assert counts['drop/bad_frame_id'] == 1
