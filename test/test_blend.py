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

"""The per-body expert blend: how fast it leaves a wrong model and comes back to a right one."""

from motionte_ros.body import skeleton
from motionte_ros.models import checkpoint
from motionte_ros.online.blend import BlendConfig, ExpertBlend, EXPERTS
from motionte_ros.online.predictor import Predictor, PredictorConfig
import numpy as np
import pytest

J, K = 24, 60
FPS = 60.0
PERIOD_NS = int(round(1e9 / FPS))
T0_NS = 1_700_000_000_000_000_000
VELOCITY_MPS = np.array([1.0, 0.2, 0.0])


SWING_M, SWING_HZ = 0.1, 1.0
PHASE = np.linspace(0, 2 * np.pi, J, endpoint=False)[:, None]


def _walk(t_s):
    """Return the rest pose walking at VELOCITY_MPS, its limbs swinging, (..., 24, 3)."""
    t = np.asarray(t_s, dtype=float)[..., None, None]
    swing = SWING_M * np.sin(2 * np.pi * SWING_HZ * t + PHASE) * (np.arange(J) > 0)[:, None]
    return skeleton.rest_pose_m() + np.array([0.0, 0.0, 0.9]) + t * VELOCITY_MPS + swing


def _velocity(t_s):
    """Return the joints' velocity (24, 3) at time t_s."""
    w = 2 * np.pi * SWING_HZ
    swing = SWING_M * w * np.cos(w * t_s + PHASE) * (np.arange(J) > 0)[:, None]
    return VELOCITY_MPS + swing


def _stream(blend, seconds, model_bias_m, start_s=0.0):
    """
    Stream a walk into `blend`; the model forecasts it off by model_bias_m(t) metres.

    Return (times_s, weights (n, E, K)) of each forecast made.
    """
    future_s = np.arange(1, K + 1) / FPS
    times, weights = [], []
    for i in range(int(seconds * FPS)):
        t = start_s + i / FPS
        stamp = T0_NS + int(round(t * 1e9))
        blend.observe(stamp, _walk(t), np.ones(J, dtype=bool))
        model = _walk(t + future_s) + model_bias_m(t)
        weights.append(blend.weights())
        times.append(t)
        blend.remember(stamp, model.astype(np.float32), _walk(t).astype(np.float32),
                       _velocity(t).astype(np.float32))
    return np.array(times), np.array(weights)


def _first(times_s, condition):
    hits = np.flatnonzero(condition)
    return times_s[hits[0]] if len(hits) else np.inf


def test_the_blend_leaves_a_wrong_model_within_a_second_and_comes_back_when_it_is_right():
    blend = ExpertBlend(BlendConfig(), K, PERIOD_NS, J)
    model, cv = EXPERTS.index('model'), EXPERTS.index('constant_velocity')
    # Nothing scored yet: the model alone.
    np.testing.assert_array_equal(blend.weights()[model], np.ones(K))
    # 0-3 s the model is exact; 3-6 s it is 0.6 m off (worse than constant velocity at
    # every horizon); 6-9 s exact again.
    bias = lambda t: 0.6 if 3.0 <= t < 6.0 else 0.0  # noqa: E731
    times, weights = _stream(blend, 9.0, bias)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=1e-5)
    near, far = 4, K - 1   # 83 ms and 1 s ahead
    # The model is exact, constant velocity misses the limbs' swing, zero velocity the walk.
    settled = weights[(times > 2.5) & (times < 3.0)]
    assert np.all(settled[:, model] > 0.5)
    assert np.all(settled[:, EXPERTS.index('zero_velocity')] < 0.05)
    # Wrong model: constant velocity takes over within about a second, and the right
    # model is back as soon; a horizon's first score of a change comes that horizon later.
    for k in (near, far):
        within_s = 1.0 + (k + 1) / FPS
        left = _first(times, (times >= 3.0) & (weights[:, cv, k] > weights[:, model, k]))
        assert left - 3.0 < within_s, (k, left)
        back = _first(times, (times >= 6.0) & (weights[:, model, k] > 0.5))
        assert back - 6.0 < within_s, (k, back)
    # Where constant velocity is far better (near), the wrong model all but vanishes.
    assert _first(times, (times >= 3.0) & (weights[:, model, near] < 0.05)) - 3.0 < 1.0


def test_a_wrong_model_keeps_its_share_and_is_back_sooner():
    # Fixed share: however wrong the model, it keeps about share / 3 of the weight, so
    # it is back within 0.7 s of being right again 83 ms ahead (Hedge on the discounted
    # mean loss took it to 1e-3 and back in 0.92 s).
    blend = ExpertBlend(BlendConfig(), K, PERIOD_NS, J)
    bias = lambda t: 0.6 if 3.0 <= t < 6.0 else 0.0  # noqa: E731
    times, weights = _stream(blend, 9.0, bias)
    model, near = EXPERTS.index('model'), 4
    floor = blend.share / len(EXPERTS)
    assert np.all(weights[(times >= 3.0) & (times < 6.0), model] > 0.9 * floor)
    assert weights[(times >= 4.0) & (times < 6.0), model, near].max() < 1.5 * floor
    back = _first(times, (times >= 6.0) & (weights[:, model, near] > 0.5))
    assert back - 6.0 < 0.7, back


def test_a_lower_rate_leaves_more_slowly_and_a_longer_memory_comes_back_more_slowly():
    bias = lambda t: 0.2 if 2.0 <= t < 4.0 else 0.0  # noqa: E731
    leave, back = {}, {}
    for name, config in (('default', BlendConfig()),
                         ('long memory', BlendConfig(memory_s=4.0)),
                         ('low rate', BlendConfig(learning_rate=0.25))):
        times, weights = _stream(ExpertBlend(config, K, PERIOD_NS, J), 7.0, bias)
        leave[name] = _first(times, (times >= 2.0) & (weights[:, 0, 4] < 0.2))
        back[name] = _first(times, (times >= 4.0) & (weights[:, 0, 4] > 0.5))
    assert leave['default'] < leave['low rate']
    assert back['default'] < back['long memory']
    # learning_rate 0: the share alone, which takes the weights to equal ones.
    blend = ExpertBlend(BlendConfig(learning_rate=0.0), K, PERIOD_NS, J)
    times, weights = _stream(blend, 6.0, bias)
    np.testing.assert_allclose(weights[-1], 1.0 / len(EXPERTS), atol=0.01)


@pytest.mark.parametrize('field, value', [('learning_rate', -1.0), ('learning_rate', np.nan),
                                          ('memory_s', 0.0), ('sample_interval_s', 0.0)])
def test_bad_config_is_rejected_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        BlendConfig(**{field: value})


@pytest.fixture(scope='module')
def loaded(tiny_checkpoint):
    return checkpoint.load(tiny_checkpoint)


def _feed_walk(predictor, seconds, body='b', start_s=0.0):
    """Stream the walk at 60 Hz; return [(t_s, BodyOutput)] of each forecast."""
    outs = []
    for i in range(int(seconds * FPS)):
        t = start_s + i / FPS
        stamp = T0_NS + int(round(t * 1e9))
        predictor.add_frame(body, stamp, 'world', skeleton.JOINT_NAMES, _walk(t))
        outs += [(t, out) for out in predictor.step(stamp)]
    return outs


def _error_m(outs, after_s, k):
    """Mean per-joint error of forecast frame k of forecasts made after after_s."""
    future_s = (k + 1) / FPS
    return np.mean([np.linalg.norm(out.forecast_m[k] - _walk(t + future_s), axis=-1).mean()
                    for t, out in outs if t >= after_s])


def test_the_predictor_publishes_the_blend_and_its_weights(loaded):
    K_out = loaded.output_frames
    plain = _feed_walk(Predictor(loaded, PredictorConfig(blend=False)), 4.0)
    mixed = _feed_walk(Predictor(loaded, PredictorConfig()), 4.0)
    assert all(out.blend is None for _, out in plain)
    # The first forecast, nothing scored: the model alone, weights (E, K) of it.
    first = mixed[0][1]
    assert first.blend.weights.shape == (len(EXPERTS), K_out)
    np.testing.assert_array_equal(first.blend.weights[0], 1.0)
    np.testing.assert_allclose(first.forecast_m, plain[0][1].forecast_m, atol=1e-6)
    # The published forecast is the experts' forecasts weighted.
    for _, out in mixed[::20]:
        experts = out.blend.experts_m(np.arange(1, K_out + 1) / loaded.fps)
        np.testing.assert_allclose(
            out.forecast_m, np.einsum('ekjc,ek->kjc', experts, out.blend.weights), atol=1e-5)
        np.testing.assert_array_equal(experts[0], out.blend.model_m)
    # A walk: the model holds the pelvis, constant velocity nearly right; the blend finds it.
    last = mixed[-1][1].blend.weights
    np.testing.assert_allclose(last.sum(axis=0), 1.0, rtol=1e-5)
    assert np.all(last.argmax(axis=0) == EXPERTS.index('constant_velocity'))
    assert _error_m(mixed, 2.0, 4) < 0.5 * _error_m(plain, 2.0, 4)
    assert _error_m(mixed, 2.0, K_out - 1) < 0.8 * _error_m(plain, 2.0, K_out - 1)


def test_a_reset_restarts_the_bodys_blend(loaded):
    predictor = Predictor(loaded, PredictorConfig())
    _feed_walk(predictor, 3.0)
    # A gap longer than max_gap_s resets the body: the model alone again.
    after = _feed_walk(predictor, 0.5, start_s=4.0)
    np.testing.assert_array_equal(after[0][1].blend.weights[0], 1.0)
