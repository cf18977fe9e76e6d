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

"""The pure online predictor against the model called directly, and its bad-input handling."""

import copy
import dataclasses
from pathlib import Path

from hypothesis import given, HealthCheck, settings, strategies as st
from motionte_ros.body import skeleton
from motionte_ros.data.preprocess import normalize
from motionte_ros.models import checkpoint
from motionte_ros.online.predictor import ACCEPTED, Predictor, PredictorConfig
import numpy as np
import pytest
import torch

torch.set_num_threads(1)

NAMES = skeleton.JOINT_NAMES
T0_NS = 1_700_000_000_000_000_000
FPS = 60.0


@pytest.fixture(scope='module')
def loaded(tiny_checkpoint):
    return checkpoint.load(tiny_checkpoint)


def _motion(t_s, seed=0):
    """Smooth motion (F, 24, 3) at times t_s (F,): rest pose, swinging joints, walking root."""
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.02, 0.1, size=(skeleton.NUM_JOINTS, 3))
    amp[0] = 0.0  # the pelvis follows the root exactly
    phase = rng.uniform(0, 2 * np.pi, size=(skeleton.NUM_JOINTS, 3))
    t = np.asarray(t_s)[:, None, None]
    pose = skeleton.rest_pose_m() + amp * np.sin(2 * np.pi * 0.7 * t + phase)
    root = np.stack([0.8 * t[:, 0, 0], 0.1 * t[:, 0, 0], 0.9 + 0 * t[:, 0, 0]], axis=1)
    return pose + root[:, None] + np.array([1.0, -2.0, 0.0])


def _linear(t_s):
    """Motion linear in time (F, 24, 3): linear interpolation reproduces it exactly."""
    t = np.asarray(t_s)[:, None, None]
    velocity = np.linspace(-0.2, 0.3, skeleton.NUM_JOINTS * 3).reshape(-1, 3)
    return skeleton.rest_pose_m() + velocity * t + np.array([0.5, 0.2, 0.0])


def _feed(predictor, positions, stamps_ns, body='b', frame='world', **kwargs):
    verdicts = [predictor.add_frame(body, int(s), frame, NAMES, p, **kwargs)
                for s, p in zip(stamps_ns, positions)]
    return verdicts


def _grid_ns(num, fps=FPS, start=T0_NS):
    return start + np.round(np.arange(num) * 1e9 / fps).astype(np.int64)


def _direct(model, window_m, mean_m=None):
    """Run the model on one raw window (T, 24, 3); return (K, 24, 3) with mean and root."""
    if mean_m is None:
        x, root_m, mean_m = normalize(window_m)
    else:
        x = window_m - window_m[:, :1] - mean_m
        root_m = window_m[:, 0]
    with torch.no_grad():
        out = model(torch.from_numpy(x[None].astype(np.float32)))[0].double().numpy()
    return out + mean_m + root_m[-1]


def test_forecast_equals_the_model_called_directly(loaded):
    predictor = Predictor(loaded, PredictorConfig(warmup='wait'))
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9)
    assert all(v == ACCEPTED for v in _feed(predictor, window[:99], stamps[:99]))
    assert predictor.step(int(stamps[98])) == []  # 99 frames: not a full window yet
    _feed(predictor, window[99:], stamps[99:])
    (out,) = predictor.step(int(stamps[-1]))
    assert out.stamp_ns == stamps[-1] and out.frame_id == 'world' and not out.padded
    assert out.forecast_m.shape == (loaded.output_frames, 24, 3)
    assert out.frame_period_ns == 16_666_667
    # The running mean over exactly these 100 frames is the offline trial mean.
    np.testing.assert_allclose(out.forecast_m, _direct(loaded.model, window), atol=1e-5)
    np.testing.assert_allclose(out.observed_m, window[-1])
    assert predictor.step(int(stamps[-1])) == []  # no new data, no new forecast


def test_irregular_stamps_are_resampled_to_the_model_rate(loaded):
    # 30 Hz with +-5 ms jitter; the motion is linear, so resampling is exact.
    rng = np.random.default_rng(1)
    raw_s = np.arange(60) / 30.0 + rng.uniform(-0.005, 0.005, size=60)
    stamps = T0_NS + np.round(raw_s * 1e9).astype(np.int64)
    predictor = Predictor(loaded, PredictorConfig(warmup='wait', mean_pose='window'))
    _feed(predictor, _linear(raw_s), stamps)
    (out,) = predictor.step(int(stamps[-1]))
    grid_s = raw_s[-1] + (np.arange(100) - 99) / FPS
    np.testing.assert_allclose(out.forecast_m, _direct(loaded.model, _linear(grid_s)),
                               atol=2e-5)


def test_missing_joints_are_zeroed_after_mean_subtraction(loaded):
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9, seed=2)
    missing = skeleton.JOINT_INDEX['left_hand']
    x, root_m, mean_m = normalize(window)
    x[:, missing] = 0.0
    mean_m[missing] = 0.0  # never observed: the running mean stays zero
    with torch.no_grad():
        out = loaded.model(torch.from_numpy(x[None].astype(np.float32)))[0].double().numpy()
    expected = out + mean_m + root_m[-1]

    confidence = np.ones(24, dtype=np.float32)
    confidence[missing] = 0.0
    nan_window = window.copy()
    nan_window[:, missing] = np.nan
    names = [n for n in NAMES if n != 'left_hand']
    results = []
    for kind in ('confidence', 'nan', 'absent'):
        predictor = Predictor(loaded, PredictorConfig(warmup='wait'))
        for s, pose, nan_pose in zip(stamps, window, nan_window):
            if kind == 'confidence':
                v = predictor.add_frame('b', int(s), 'w', NAMES, pose, confidence)
            elif kind == 'nan':
                v = predictor.add_frame('b', int(s), 'w', NAMES, nan_pose)
            else:
                v = predictor.add_frame('b', int(s), 'w', names, np.delete(pose, missing, 0))
            assert v == ACCEPTED
        (result,) = predictor.step(int(stamps[-1]))
        assert np.isnan(result.observed_m[missing]).all()
        results.append(result.forecast_m)
    for forecast in results:
        np.testing.assert_allclose(forecast, expected, atol=1e-5)


def test_warmup_policies(loaded):
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9, seed=3)
    wait = Predictor(loaded, PredictorConfig(warmup='wait'))
    pad = Predictor(loaded, PredictorConfig(warmup='pad', min_warmup_s=0.25,
                                            mean_pose='window', blend=False))
    for i in range(30):
        _feed(wait, window[i:i + 1], stamps[i:i + 1])
        _feed(pad, window[i:i + 1], stamps[i:i + 1])
        assert wait.step(int(stamps[i])) == []
        outputs = pad.step(int(stamps[i]))
        # 0.25 s at 60 Hz: the 16th frame (15 periods) is the first forecast.
        assert bool(outputs) == (i >= 15), i
    (out,) = outputs
    assert out.padded
    padded = np.concatenate([np.repeat(window[:1], 70, axis=0), window[:30]])
    np.testing.assert_allclose(out.forecast_m, _direct(loaded.model, padded), atol=1e-5)


def test_one_batch_for_all_due_bodies(loaded):
    stamps = _grid_ns(100)
    predictor = Predictor(loaded, PredictorConfig(warmup='wait'))
    windows = {b: _motion((stamps - T0_NS) / 1e9, seed=s) for s, b in enumerate('abc')}
    for i, s in enumerate(stamps):
        for b, w in windows.items():
            predictor.add_frame(b, int(s), 'world', NAMES, w[i])
    outputs = predictor.step(int(stamps[-1]))
    assert predictor.counters()['batches'] == 1
    assert sorted(o.body_id for o in outputs) == ['a', 'b', 'c']
    for out in outputs:
        np.testing.assert_allclose(out.forecast_m, _direct(loaded.model, windows[out.body_id]),
                                   atol=1e-5)


@pytest.mark.parametrize('mean_pose', ['running', 'window'])
def test_a_batch_of_different_bodies_equals_each_body_alone(loaded, mean_pose):
    # Full 60 Hz, jittered 30 Hz, a padded warm-up and a missing joint in one batch.
    rng = np.random.default_rng(4)
    jitter_s = np.arange(60) / 30.0 + rng.uniform(-0.004, 0.004, size=60)
    streams = {
        'full': (_grid_ns(120), 0),
        'jittered': (T0_NS + np.round(jitter_s * 1e9).astype(np.int64), 1),
        'warming_up': (_grid_ns(20), 2),
        'one_hand': (_grid_ns(110), 3),
    }
    config = PredictorConfig(warmup='pad', min_warmup_s=0.25, mean_pose=mean_pose,
                             root_motion='constant_velocity', feature_layers=('bottleneck',))
    confidence = np.ones(24)
    confidence[skeleton.JOINT_INDEX['right_hand']] = 0.0
    batched = Predictor(loaded, config)
    alone = {}
    for body, (stamps, seed) in streams.items():
        poses = _motion((stamps - T0_NS) / 1e9, seed=seed)
        conf = confidence if body == 'one_hand' else None
        alone[body] = Predictor(loaded, config)
        for predictor in (batched, alone[body]):
            for s, pose in zip(stamps, poses):
                assert predictor.add_frame(body, int(s), 'world', NAMES, pose, conf) == ACCEPTED
    now_ns = int(max(stamps[-1] for stamps, _ in streams.values()))
    outputs = {out.body_id: out for out in batched.step(now_ns)}
    assert batched.counters()['batches'] == 1 and sorted(outputs) == sorted(streams)
    for body, predictor in alone.items():
        (expected,) = predictor.step(now_ns)
        out = outputs[body]
        assert out.padded == expected.padded == (body == 'warming_up')
        np.testing.assert_allclose(out.forecast_m, expected.forecast_m, atol=1e-5)
        np.testing.assert_allclose(out.features['bottleneck'], expected.features['bottleneck'],
                                   atol=1e-5)
        np.testing.assert_array_equal(out.observed_m, expected.observed_m)


def test_root_is_extrapolated_at_constant_velocity(loaded):
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9, seed=4)  # root moves at (0.8, 0.1, 0) m/s
    outs = []
    for motion in ('held', 'constant_velocity'):
        predictor = Predictor(loaded, PredictorConfig(warmup='wait', root_motion=motion))
        _feed(predictor, window, stamps)
        outs.append(predictor.step(int(stamps[-1]))[0].forecast_m)
    k = np.arange(1, loaded.output_frames + 1)[:, None, None] / FPS
    expected = np.broadcast_to(k * np.array([0.8, 0.1, 0.0]), outs[0].shape)
    np.testing.assert_allclose(outs[1] - outs[0], expected, atol=1e-5)


def with_trajectory(loaded_checkpoint, tmp_path, sigma_m=0.05):
    """Return a copy of a checkpoint with a trajectory model fitted on walking arcs."""
    from motionte_ros.models import checkpoint, trajectory
    rng = np.random.default_rng(0)
    k = loaded_checkpoint.output_frames
    t = np.arange(10 + k) / FPS
    speed, rate = rng.uniform(0, 1.5, (300, 1)), rng.uniform(-1, 1, (300, 1))
    heading = rng.uniform(-np.pi, np.pi, (300, 1)) + rate * t
    xy = np.cumsum(speed[..., None] / FPS * np.stack([np.cos(heading), np.sin(heading)], -1), 1)
    roots = np.concatenate([xy, np.full(xy.shape[:2] + (1,), 0.9)], -1)
    rest = skeleton.rest_pose_m() - skeleton.rest_pose_m()[0]
    poses = trajectory.rotate_z(np.broadcast_to(rest, heading.shape + rest.shape),
                                heading[..., None])
    model = trajectory.fit(trajectory.TrajectoryConfig(pose=False), roots[:, :10],
                           poses[:, :10], roots[:, 10:], poses[:, 10:], fps=FPS)
    model.sigma_m = np.full((k, 3), sigma_m)
    blob = checkpoint.read_raw(loaded_checkpoint.path)
    blob['extra'] = dict(blob.get('extra') or {}, trajectory=model.to_extra())
    return checkpoint.load(checkpoint.write_raw(blob, tmp_path / 'with_trajectory.pt')), model


def test_the_learned_root_motion_is_the_default_and_adds_the_pelvis_spread(loaded, tmp_path):
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9, seed=4)  # walks at (0.8, 0.1, 0) m/s
    assert Predictor(loaded).root_motion == 'held'  # no trajectory model: the pelvis is held
    learned, model = with_trajectory(loaded, tmp_path)
    outs = {}
    for motion in ('learned', 'held'):
        predictor = Predictor(learned, PredictorConfig(
            warmup='wait', root_motion=motion, uncertainty_samples=4, adapt_uncertainty=False))
        assert predictor.root_motion == motion
        _feed(predictor, window, stamps)
        torch.manual_seed(0)
        outs[motion] = predictor.step(int(stamps[-1]))[0]
    # The pose about the root is the same; the pelvis goes where the trajectory model says.
    roots = window[-loaded.input_frames:, 0][None]
    centred = (window[-loaded.input_frames:] - window[-loaded.input_frames:, :1])[None]
    future, _ = model.predict(roots, centred)
    held = outs['held'].forecast_m - window[-1, 0]
    np.testing.assert_allclose(outs['learned'].forecast_m, held + future[0][:, None], atol=2e-4)
    # After 1 s the walker is 0.81 m on; the learned pelvis follows it (its fit data never
    # stepped sideways, this walker does a little), the held one does not.
    moved = outs['learned'].forecast_m[59, 0] - window[-1, 0]
    assert np.hypot(*(moved[:2] - [0.8, 0.1])) < 0.2
    # The published spread is the pose's and the pelvis's together.
    pose_sigma = outs['held'].uncertainty_m
    np.testing.assert_allclose(outs['learned'].uncertainty_m,
                               np.sqrt(pose_sigma ** 2 + 0.05 ** 2), rtol=1e-4)


def test_features_actions_and_uncertainty(loaded):
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9, seed=5)
    config = PredictorConfig(warmup='wait', feature_layers=('bottleneck', 'lower'),
                             classify=True, uncertainty_samples=8)
    predictor = Predictor(loaded, config)
    _feed(predictor, window, stamps)
    (out,) = predictor.step(int(stamps[-1]))
    x = torch.from_numpy(normalize(window)[0][None].astype(np.float32))
    with torch.no_grad():
        feats = loaded.model.features(x)
        probs = loaded.classifier.probabilities(feats[loaded.classifier_feature])[0].numpy()
    np.testing.assert_allclose(out.features['bottleneck'], feats['bottleneck'][0], atol=1e-5)
    assert out.features['lower'].shape == (feats['lower'].shape[1],)
    np.testing.assert_allclose(out.action_probabilities, probs, atol=1e-6)
    assert out.action_probabilities.sum() == pytest.approx(1.0, abs=1e-5)
    assert out.uncertainty_m.shape == out.forecast_m.shape
    assert np.all(np.isfinite(out.uncertainty_m)) and np.all(out.uncertainty_m >= 0)
    assert out.uncertainty_m.max() > 0
    # Uncertainty does not change the deterministic forecast.
    np.testing.assert_allclose(out.forecast_m, _direct(loaded.model, window), atol=1e-5)


def test_forecast_then_finish_gives_steps_outputs_with_labels_after_the_forecast(loaded):
    # Two bodies, every frame forecast and scored (the blend) as the node does it:
    # forecast(), publish, finish(), score_observations().
    stamps = _grid_ns(160)
    config = PredictorConfig(feature_layers=('bottleneck',), classify=True,
                             forecast_interval_s=1.0 / FPS)
    stepped, split = Predictor(loaded, config), Predictor(loaded, config)
    for i, stamp in enumerate(stamps):
        for predictor in (stepped, split):
            for seed, body in enumerate(('a', 'b')):
                _feed(predictor, _motion([(stamp - T0_NS) / 1e9], seed=seed), [stamp], body=body)
        expected = stepped.step(int(stamp))
        forecasts = split.forecast(int(stamp))
        if forecasts:  # a batch waits for its finish()
            with pytest.raises(RuntimeError, match='finish'):
                split.forecast(int(stamp))
        assert all(out.features == {} and out.action is None
                   and out.action_probabilities is None for out in forecasts)
        outputs = split.finish()
        assert split.finish() == []
        split.score_observations()
        assert [out.body_id for out in outputs] == [out.body_id for out in expected]
        for got, want, early in zip(outputs, expected, forecasts):
            assert got.forecast_m is early.forecast_m  # the one published, completed
            np.testing.assert_array_equal(got.forecast_m, want.forecast_m)
            np.testing.assert_array_equal(got.blend.weights, want.blend.weights)
            np.testing.assert_array_equal(got.features['bottleneck'],
                                          want.features['bottleneck'])
            np.testing.assert_array_equal(got.action_probabilities, want.action_probabilities)
            assert (got.action.label, got.action.confidence) == (want.action.label,
                                                                 want.action.confidence)
            np.testing.assert_array_equal(got.action.probabilities, want.action.probabilities)
    assert expected and expected[0].blend.weights[1:].max() > 0  # the experts were scored


def test_published_uncertainty_is_the_stored_calibration_applied_to_the_input(loaded):
    from motionte_ros.models import uncertainty
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9, seed=5)
    scale = np.linspace(2.0, 4.0, loaded.output_frames)
    extra = {uncertainty.CALIBRATION_KEY: {
        'scale_per_frame': {'8': scale.tolist()}, 'fps': FPS,
        'roughness': {'exponent': {'8': 0.5}, 'reference_per_s': {'8': 10.0},
                      'acceleration_floor_m_s2': 0.1, 'speed_floor_m_s': 0.02}}}
    calibrated = dataclasses.replace(loaded, extra=extra)
    predictor = Predictor(calibrated, PredictorConfig(warmup='wait', uncertainty_samples=8))
    _feed(predictor, window, stamps)
    torch.manual_seed(11)
    (out,) = predictor.step(int(stamps[-1]))
    x = torch.from_numpy(normalize(window)[0][None].astype(np.float32))
    torch.manual_seed(11)
    _, spread_m = uncertainty.mc_dropout_predict(loaded.model, x, 8)
    # sigma = s_t * spread / sqrt(3) * (r / 10 per s) ** 0.5, the same on every axis.
    r = float(uncertainty.input_roughness_per_s(x.numpy(), FPS)[0])
    expected = spread_m[0].numpy() / np.sqrt(3) * scale[:, None] * (r / 10.0) ** 0.5
    for axis in range(3):
        np.testing.assert_allclose(out.uncertainty_m[..., axis], expected, rtol=1e-3,
                                   atol=1e-6)


def test_each_bodys_sigma_adapts_to_its_own_errors_and_a_reset_restarts_it(loaded):
    from motionte_ros.online.interval_adaptation import IntervalAdaptationConfig
    fast = IntervalAdaptationConfig(gain_per_s=3.0)
    on = Predictor(loaded, PredictorConfig(uncertainty_samples=4, uncertainty_adaptation=fast))
    off = Predictor(loaded, PredictorConfig(uncertainty_samples=4, adapt_uncertainty=False))
    # Two jittering bodies (errors far beyond the tiny model's spread); 'kept' stops at the
    # gap, 'reset' goes on after it.
    stamps = np.concatenate([_grid_ns(240), _grid_ns(60, start=T0_NS + 5 * 10 ** 9)])
    poses = _motion((stamps - T0_NS) / 1e9, seed=1)
    poses[:, 1:] += np.random.default_rng(2).normal(0.0, 0.05, poses[:, 1:].shape)
    scales = {'kept': [], 'reset': []}
    for i, stamp in enumerate(stamps):
        outs = {}
        for predictor, name in ((on, 'on'), (off, 'off')):
            for body in ('kept', 'reset') if i < 240 else ('reset',):
                predictor.add_frame(body, int(stamp), 'world', NAMES, poses[i])
            torch.manual_seed(i)  # the same dropout masks for both predictors
            outs[name] = {o.body_id: o for o in predictor.step(int(stamp))}
        for body, out in outs['on'].items():
            # The published sigma is the stored calibration's times the body's scale.
            scale = out.uncertainty_scale  # (K,): one per forecast frame
            np.testing.assert_allclose(out.uncertainty_m, outs['off'][body].uncertainty_m
                                       * scale[:, None, None], rtol=1e-5)
            assert np.all(outs['off'][body].uncertainty_scale == 1.0)
            scales[body].append((int(stamp), float(scale.mean())))
    gap = T0_NS + 5 * 10 ** 9
    before = {body: [s for t, s in v if t < gap] for body, v in scales.items()}
    after = [s for t, s in scales['reset'] if t >= gap]
    # Starting from the stored calibration, the scale grows to its bound.
    for body in ('kept', 'reset'):
        assert before[body][0] == 1.0 and before[body][-1] == pytest.approx(fast.max_factor)
    assert after[0] == 1.0  # the gap reset this body's buffer and its scale ...
    current = on.uncertainty_scales()
    assert current['kept'] == pytest.approx(fast.max_factor)  # ... and not the other's
    assert set(current) == {'kept', 'reset'} and not off.uncertainty_scales()
    assert on.counters()['reset_gap'] == 1


def test_the_classifier_pools_a_bodys_recent_windows_and_a_reset_restarts_them(loaded):
    clf = copy.deepcopy(loaded.classifier)
    clf.config = dataclasses.replace(clf.config, history_s=1.0)
    pooling = dataclasses.replace(loaded, classifier=clf)
    feature = loaded.classifier_feature
    predictor = Predictor(pooling, PredictorConfig(classify=True, smooth_labels=False,
                                                   feature_layers=(feature,)))
    stamps = np.concatenate([_grid_ns(30), _grid_ns(30, start=T0_NS + 2 * 10 ** 9)])
    poses = _motion((stamps - T0_NS) / 1e9, seed=3)
    outs = []
    for stamp, pose in zip(stamps, poses):
        predictor.add_frame('b', int(stamp), 'world', NAMES, pose)
        outs += predictor.step(int(stamp))
    assert predictor.counters()['reset_gap'] == 1

    def probs(x):
        with torch.no_grad():
            return clf.probabilities(torch.from_numpy(np.float32(x))).numpy()
    before = [o for o in outs if o.stamp_ns < stamps[30]]
    after = [o for o in outs if o.stamp_ns >= stamps[30]]
    mean_before = np.mean([o.features[feature] for o in before], axis=0)
    np.testing.assert_allclose(before[-1].action_probabilities, probs(mean_before[None])[0],
                               atol=1e-5)
    # After the gap the history holds only the windows since the reset.
    np.testing.assert_allclose(after[0].action_probabilities,
                               probs(after[0].features[feature][None])[0], atol=1e-5)
    mean_after = np.mean([o.features[feature] for o in after], axis=0)
    np.testing.assert_allclose(after[-1].action_probabilities, probs(mean_after[None])[0],
                               atol=1e-5)


def test_config_that_does_not_fit_the_checkpoint_is_rejected(loaded):
    with pytest.raises(ValueError, match='no layers'):
        Predictor(loaded, PredictorConfig(feature_layers=('nope',)))
    with pytest.raises(ValueError, match='warmup must be one of'):
        PredictorConfig(warmup='sometimes')
    with pytest.raises(ValueError, match='uncertainty_samples'):
        PredictorConfig(uncertainty_samples=1)
    no_classifier = dataclasses.replace(loaded, classifier=None)
    with pytest.raises(ValueError, match='no action classifier'):
        Predictor(no_classifier, PredictorConfig(classify=True))


def test_gaps_replays_and_frame_changes_reset_the_buffer(loaded):
    predictor = Predictor(loaded, PredictorConfig(warmup='wait', max_gap_s=0.5))
    stamps = _grid_ns(100)
    window = _motion((stamps - T0_NS) / 1e9)
    _feed(predictor, window, stamps)
    assert len(predictor.step(int(stamps[-1]))) == 1
    later = int(stamps[-1] + 600_000_000)  # a 0.6 s gap
    assert predictor.add_frame('b', later, 'world', NAMES, window[0]) == 'reset_gap'
    assert predictor.step(later) == []  # the buffer restarted: one frame only
    assert predictor.add_frame('b', int(stamps[5]), 'world', NAMES, window[0]) \
        == 'reset_backwards'
    assert predictor.add_frame('b', int(stamps[6]), 'map', NAMES, window[0]) \
        == 'reset_frame_id'
    counters = predictor.counters()
    assert (counters['reset_gap'], counters['reset_backwards'],
            counters['reset_frame_id']) == (1, 1, 1)
    _feed(predictor, window[7:], stamps[7:], frame='map')
    assert predictor.step(int(stamps[-1])) == []  # 94 frames since the reset
    more = _grid_ns(10, start=int(stamps[-1]) + 16_666_667)
    _feed(predictor, window[:10], more, frame='map')
    (out,) = predictor.step(int(more[-1]))
    assert out.frame_id == 'map'


def test_bad_frames_are_dropped_and_counted(loaded):
    predictor = Predictor(loaded, PredictorConfig(max_future_s=0.5, max_input_rate_hz=250))
    pose = skeleton.rest_pose_m()
    now = T0_NS
    add = predictor.add_frame
    assert add('b', now, 'w', NAMES, pose, now_ns=now) == ACCEPTED
    assert add('b', now, 'w', NAMES, pose) == 'repeated_stamp'
    assert add('b', now + 1_000_000, 'w', NAMES, pose) == 'too_frequent'
    assert add('b', now + 1, 'w', (), np.zeros((0, 3))) == 'empty'
    assert add('b', now + 1, 'w', NAMES, pose[:23]) == 'length_mismatch'
    assert add('b', now + 1, 'w', NAMES, pose, np.ones(5)) == 'length_mismatch'
    assert add('b', now + 1, 'w', NAMES[:23] + ('pelvis',), pose) == 'duplicate_joint_names'
    assert add('b', now + 1, 'w', ['x'] * 1, pose[:1]) == 'unknown_joint_names'
    nan_root = pose.copy()
    nan_root[0] = np.nan
    assert add('b', now + 1, 'w', NAMES, nan_root) == 'root_missing'
    assert add('b', now + 1, 'w', NAMES, pose, np.r_[0.0, np.ones(23)]) == 'root_missing'
    assert add('b', 0, 'w', NAMES, pose) == 'bad_stamp'
    assert add('b', now + 2 * 10 ** 9, 'w', NAMES, pose, now_ns=now) == 'future_stamp'
    assert add('x' * 1000, now + 1, 'w', NAMES, pose) == 'bad_body_id'
    counters = predictor.counters()
    assert counters['accepted'] == 1
    assert counters['drop/length_mismatch'] == 2 and counters['drop/root_missing'] == 2
    assert sum(v for k, v in counters.items() if k.startswith('drop/')) == 12


def test_bodies_are_bounded_and_forgotten_when_stale(loaded):
    predictor = Predictor(loaded, PredictorConfig(max_bodies=3, stale_timeout_s=1.0))
    pose = skeleton.rest_pose_m()
    for i in range(5):  # a new body gets a slot when full on its second frame
        for k in range(2):
            t_ns = i * 10 ** 8 + k * 10 ** 7
            predictor.add_frame(f'p{i}', T0_NS + t_ns, 'w', NAMES, pose, now_ns=T0_NS + t_ns)
    assert predictor.body_ids() == ('p2', 'p3', 'p4')
    assert predictor.counters()['drop/too_many_bodies'] == 2
    # p2 was seen at 0.2 s, p3 at 0.3 s: after 1.25 s only p2 is stale.
    assert predictor.forget_stale(T0_NS + 1_250_000_000) == ['p0', 'p1', 'p2']
    assert predictor.body_ids() == ('p3', 'p4')
    assert predictor.counters()['evicted'] == 2 and predictor.counters()['stale'] == 1


def test_forecast_interval_skips_frames_of_a_faster_stream(loaded):
    predictor = Predictor(loaded, PredictorConfig(warmup='pad', min_warmup_s=0.0,
                                                  forecast_interval_s=1 / 60))
    stamps = _grid_ns(20, fps=120)
    window = _motion((stamps - T0_NS) / 1e9)
    forecasts = 0
    for s, pose in zip(stamps, window):
        predictor.add_frame('b', int(s), 'w', NAMES, pose)
        forecasts += len(predictor.step(int(s)))
    assert forecasts == 10


def test_joint_name_maps_are_built_once_per_name_tuple(loaded):
    predictor = Predictor(loaded, PredictorConfig(max_name_cache_bytes=16_000))
    stamps = _grid_ns(50)
    window = _motion((stamps - T0_NS) / 1e9)
    _feed(predictor, window, stamps)
    assert len(predictor._names) == 1
    one_tuple_bytes = predictor.name_cache_bytes()
    assert 5_000 < one_tuple_bytes < 8_000  # a (24, 24) float64 matrix and the names
    for i in range(10):  # a flood of distinct name tuples stays within the bytes
        predictor.add_frame('b', int(stamps[-1]) + 10 ** 8 * (i + 1), 'w',
                            NAMES + (f'extra{i}',), np.vstack([window[-1], [[0, 0, 0]]]))
    assert len(predictor._names) == 2 and predictor.name_cache_bytes() <= 16_000


_coord = st.one_of(st.floats(-5, 5), st.sampled_from([np.nan, np.inf, -np.inf, 1e30]))
_frame = st.fixed_dictionaries({
    'body': st.sampled_from(['a', 'b', 'c', '']),
    'stamp_ms': st.one_of(st.integers(-5, 3000), st.just(0)),
    'frame_id': st.sampled_from(['world', 'world', 'map']),
    'num_joints': st.sampled_from([0, 1, 23, 24, 24, 24, 25]),
    'coords': st.lists(_coord, min_size=75, max_size=75),
    'confidence': st.one_of(st.none(), st.lists(st.one_of(st.floats(-1, 2), st.just(np.nan)),
                                                min_size=0, max_size=25)),
    'shuffle': st.booleans(),
})


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(frames=st.lists(_frame, min_size=1, max_size=40))
def test_random_frames_never_escape_and_outputs_are_finite(loaded, frames):
    predictor = Predictor(loaded, PredictorConfig(max_bodies=2, min_warmup_s=0.0,
                                                  classify=True,
                                                  feature_layers=('bottleneck',)))
    names = list(NAMES) + ['extra']
    for f in frames:
        n = f['num_joints']
        joint_names = names[:n]
        if f['shuffle']:
            joint_names = joint_names[::-1]
        positions = np.array(f['coords'][:n * 3] + [0.0] * max(0, n * 3 - 75))
        positions = positions.reshape(-1, 3) if n else np.zeros((0, 3))
        stamp_ns = T0_NS + f['stamp_ms'] * 1_000_000
        predictor.add_frame(f['body'], stamp_ns, f['frame_id'], joint_names, positions,
                            f['confidence'], now_ns=T0_NS + 1_000_000_000)
        for out in predictor.step(stamp_ns):
            assert np.all(np.isfinite(out.forecast_m))
            assert np.all(np.isfinite(out.action_probabilities))
            assert np.all(np.isfinite(out.features['bottleneck']))
        predictor.forget_stale(T0_NS)
    assert len(predictor.body_ids()) <= 2


def test_a_real_120_hz_capture_is_streamed_like_the_offline_pipeline(loaded):
    from motionte_ros.data.readers import read_recording
    fixture = Path(__file__).resolve().parent / 'fixtures' / 'cmu' / 'asfamc' / '07' / '07_03.amc'
    rec = read_recording(fixture)  # CMU 07_03, 120 frames at 120 Hz
    assert rec.fps == 120.0 and rec.num_frames == 120
    predictor = Predictor(loaded, PredictorConfig(warmup='pad', min_warmup_s=0.5))
    stamps = _grid_ns(rec.num_frames, fps=rec.fps)
    assert all(v == ACCEPTED for v in _feed(predictor, rec.positions_m, stamps))
    (out,) = predictor.step(int(stamps[-1]))
    assert out.padded
    # The 60 Hz grid ends on the newest frame, so it meets every other 120 Hz frame;
    # the 40 frames before the first one are padded with it.
    window = np.concatenate([np.repeat(rec.positions_m[:1], 40, axis=0),
                             rec.positions_m[1::2]])
    centred = window - window[:, :1]
    raw_centred = rec.positions_m - rec.positions_m[:, :1]
    mean_m = raw_centred.mean(axis=0)  # the running mean saw all 120 frames
    with torch.no_grad():
        x = torch.from_numpy((centred - mean_m)[None].astype(np.float32))
        expected = loaded.model(x)[0].double().numpy() + mean_m + rec.positions_m[-1, :1]
    np.testing.assert_allclose(out.forecast_m, expected, atol=1e-5)


def test_a_forecast_that_is_not_finite_is_dropped_and_counted_never_returned(loaded):
    # Weights that passed every check yet overflow (or a model gone bad): NaN out.
    broken = copy.deepcopy(loaded)
    last = [p for p in broken.model.parameters() if p.dim() == 1][-1]  # the output bias
    with torch.no_grad():
        last.fill_(float('nan'))
    predictor = Predictor(broken, PredictorConfig(feature_layers=('bottleneck',)))
    stamps = _grid_ns(30)
    for body in ('a', 'b'):
        _feed(predictor, _motion((stamps - T0_NS) / 1e9), stamps, body=body)
    assert predictor.step(int(stamps[-1])) == []
    counters = predictor.counters()
    assert counters['drop/non_finite_forecast'] == 2 and counters.get('forecasts', 0) == 0
    assert predictor.step(int(stamps[-1])) == []  # not retried until the body's next frame
    assert predictor.counters()['drop/non_finite_forecast'] == 2
    # The same frames through the sound model: forecast.
    sound = Predictor(loaded, PredictorConfig(feature_layers=('bottleneck',)))
    _feed(sound, _motion((stamps - T0_NS) / 1e9), stamps, body='a')
    (out,) = sound.step(int(stamps[-1]))
    assert np.isfinite(out.forecast_m).all() and 'drop/non_finite_forecast' not in sound.counts
