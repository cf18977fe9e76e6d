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

"""`motionte classifier`: split, calibration, unknown threshold, the checkpoint it writes."""

import dataclasses
import json
import math
import os
from pathlib import Path

from motionte_ros.body import skeleton
from motionte_ros.models import checkpoint
from motionte_ros.models.classifier import ClassifierConfig, face_forward, FeatureHistory
from motionte_ros.models.classifier import normalise_input, pool_history, RecentMeanPose
from motionte_ros.models.classifier import recent_mean_poses
from motionte_ros.online.label_filter import decide
from motionte_ros.online.predictor import Predictor, PredictorConfig
from motionte_ros.representation import action_classifier as ac
from motionte_ros.representation import corpus
from motionte_ros.representation.classification import layer_features
import numpy as np
import pytest
import torch

FPS = 60.0


def _recording(name, label, freq_hz, seed, split='train', frames=240, subject='t0'):
    """Return a synthetic normalised recording whose joints swing at its class's frequency."""
    style = np.random.default_rng(100 + label)
    t_s = np.arange(frames)[:, None, None] / FPS
    amp = style.uniform(0.05, 0.15, size=(1, skeleton.NUM_JOINTS, 3))
    phase = style.uniform(0, 2 * np.pi, size=(1, skeleton.NUM_JOINTS, 3))
    rng = np.random.default_rng(seed)
    motion = (amp * np.sin(2 * np.pi * freq_hz * t_s + phase + rng.uniform(0, 6))).astype(
        np.float32)
    motion += 0.01 * rng.normal(size=motion.shape).astype(np.float32)
    motion[:, 0] = 0.0
    return corpus.LabelledRecording(name, label, split, motion - motion.mean(axis=0),
                                    skeleton.rest_pose_m().astype(np.float32), subject)


def _corpus():
    """
    Return recordings of training subjects t0-t2, validation subject v, test subject x.

    Split as the dataset splits subjects; the exp-map-like files (no subject) by folder.
    """
    recs = []
    for label, freq in ((0, 0.5), (1, 1.5), (3, 3.0)):
        recs += [_recording(f'c{label}_{i}', label, freq, 10 * label + i, subject=f't{i}')
                 for i in range(3)]
        recs.append(_recording(f'c{label}_val', label, freq, 10 * label + 3, 'val', subject='v'))
        recs.append(_recording(f'c{label}_test', label, freq, 99 + label, 'test', subject='x'))
    recs.append(_recording('lonely', 4, 2.2, 7))  # cartwheel: no validation recording
    recs.append(_recording('expmap/train/walking_9', 0, 0.5, 8, subject=''))
    recs.append(_recording('expmap/test/basketball_1', 5, 4.0, 9, 'test', subject=''))
    recs += [_recording(f'other{i}', -1, 5.0 + i, 50 + i, subject=f't{i}') for i in range(3)]
    recs.append(_recording('other_val', -1, 8.0, 53, 'val', subject='v'))
    recs.append(_recording('other_test', -1, 6.5, 60, 'test', subject='x'))
    return recs


def test_ece_temperature_threshold_and_decision_by_hand():
    conf = np.array([0.9, 0.9, 0.6, 0.6])
    right = np.array([True, False, True, True])
    # bins: 0.9 -> |0.5 - 0.9| = 0.4 (2 of 4), 0.6 -> |1.0 - 0.6| = 0.4 (2 of 4)
    assert ac.expected_calibration_error(conf, right, 10) == pytest.approx(0.4)
    rng = np.random.default_rng(0)
    logits = rng.normal(scale=3.0, size=(4000, 4))
    p = torch.softmax(torch.from_numpy(logits) / 2.0, dim=-1).numpy()
    labels = np.array([rng.choice(4, p=row) for row in p])
    assert ac.fit_temperature(logits, labels) == pytest.approx(2.0, rel=0.15)
    assert ac.choose_threshold(np.array([0.2, 0.4, 0.6, 0.8]), 0.5) == pytest.approx(0.5)
    assert ac.choose_threshold(np.zeros(0), 0.9) == 0.0
    probs = np.array([[0.7, 0.2, 0.1], [0.4, 0.35, 0.25]])
    assert decide(probs, 0.5).tolist() == [0, 3]  # 3: unknown


def test_split_is_by_subject_and_a_class_needs_training_and_validation():
    recs = _corpus()
    names, classes, split, unsupported = ac.split_corpus(recs)
    assert names == ('walking', 'running', 'dancing')
    # A class without a validation (cartwheel) or a training recording (basketball) is none.
    assert unsupported == {'cartwheel': 'no validation recording',
                           'basketball': 'no training recording'}
    by_name = {r.name: (c, s) for r, c, s in zip(recs, classes, split)}
    assert by_name['lonely'][0] == -2 and by_name['other_test'] == (-1, 'test')
    # Each subject is in its dataset split, in one split only; the exp-map files by folder.
    assert {r.subject: s for r, s in zip(recs, split) if r.subject} == {
        't0': 'train', 't1': 'train', 't2': 'train', 'v': 'val', 'x': 'test'}
    assert by_name['expmap/train/walking_9'] == (0, 'train')
    assert by_name['expmap/test/basketball_1'] == (-2, 'val')
    for k in range(3):
        assert {s for c, s in zip(classes, split) if c == k} == {'train', 'val', 'test'}
    assert {s for c, s in zip(classes, split) if c == -1} == {'train', 'val', 'test'}
    # The per-class table: who trains, validates and tests, with recordings and seconds.
    table = ac.subject_table(recs, split, FPS)
    assert list(table) == ['walking', 'running', 'dancing', 'cartwheel', 'basketball', 'other']
    assert table['walking'] == {
        'train': {'expmap': {'recordings': 1, 'seconds': 4.0},
                  't0': {'recordings': 1, 'seconds': 4.0}, 't1': {'recordings': 1, 'seconds': 4.0},
                  't2': {'recordings': 1, 'seconds': 4.0}},
        'val': {'v': {'recordings': 1, 'seconds': 4.0}},
        'test': {'x': {'recordings': 1, 'seconds': 4.0}}}
    assert table['basketball'] == {'train': {}, 'test': {},
                                   'val': {'expmap': {'recordings': 1, 'seconds': 4.0}}}
    text = ac.format_subjects(table, names, unsupported)
    assert 'v (1, 4 s)' in text and 'no class: no training recording' in text


def test_no_recording_of_a_validation_subject_trains(tiny_checkpoint, tmp_path):
    """Other motion for the validation subject: the same network, another calibration."""
    config = ac.ClassifierTrainConfig(epochs=3, train_stride_frames=8, eval_stride_frames=8,
                                      num_threads=1)
    # Three walks of the validation subject: a split by share of recordings trains one.
    more = [_recording(f'c0_val{i}', 0, 0.5, 80 + i, 'val', subject='v') for i in (2, 3)]
    results, weights = [], []
    for shift in (0.0, 0.3):
        recs = [dataclasses.replace(r, positions_m=r.positions_m + np.float32(shift))
                if r.subject == 'v' else r for r in _corpus() + more]
        out = tmp_path / f'v{shift}.pt'
        results.append(ac.run(tiny_checkpoint, config, output=out, recordings=recs, fps=FPS))
        weights.append(checkpoint.load(out).classifier.state_dict())
    for key in weights[0]:
        torch.testing.assert_close(weights[0][key], weights[1][key])
    assert results[0]['val']['per_class'] != results[1]['val']['per_class']
    subjects = results[0]['subjects']
    for action, splits in subjects.items():
        assert not set(splits['train']) & set(splits['val']) - {ac.EXPMAP_SUBJECT}, action
    assert results[0]['unsupported'] == {'cartwheel': 'no validation recording',
                                         'basketball': 'no training recording'}


def test_classifier_is_calibrated_and_written_into_a_self_describing_checkpoint(
        tiny_checkpoint, tmp_path):
    config = ac.ClassifierTrainConfig(epochs=40, train_stride_frames=4, eval_stride_frames=4,
                                      unknown_target=0.8, num_threads=1)
    out = tmp_path / 'with_classifier.pt'
    result = ac.run(tiny_checkpoint, config, output=out, recordings=_corpus(), fps=FPS)
    assert result['classes'] == ['walking', 'running', 'dancing']
    assert result['val']['other_unknown_rate'] >= 0.8  # the threshold's definition
    assert result['test']['other_windows'] > 0 and result['temperature'] > 0
    confusion = np.array(result['test']['confusion'])
    assert confusion.shape == (3, 4) and confusion.sum() == result['test']['windows']
    for entry in result['test']['per_class'].values():
        assert 0.0 <= entry['ece'] <= 1.0 and 0.0 <= entry['accuracy'] <= 1.0
    assert 'other -> unknown' in ac.format_table(result)

    loaded = checkpoint.load(out)
    clf = loaded.classifier.config
    assert loaded.class_names == ('walking', 'running', 'dancing')
    assert clf.temperature == pytest.approx(result['temperature'])
    assert clf.unknown_threshold == pytest.approx(result['unknown_threshold'])
    assert loaded.metrics['classifier']['unknown_label'] == 'unknown'
    # The encoder is untouched; the Predictor publishes the classes and unknown.
    source = checkpoint.load(tiny_checkpoint)
    for a, b in zip(source.model.state_dict().values(), loaded.model.state_dict().values()):
        torch.testing.assert_close(a, b)
    predictor = Predictor(loaded, PredictorConfig(classify=True, smooth_labels=False))
    poses = _corpus()[0].positions_m + skeleton.rest_pose_m()
    for i, pose in enumerate(poses[:120]):
        stamp = 10 ** 9 + int(i * 1e9 / FPS)
        predictor.add_frame('b', stamp, 'world', skeleton.JOINT_NAMES, pose)
        outs = predictor.step(stamp)
    (action,) = [o.action for o in outs]
    assert action.labels == ('walking', 'running', 'dancing', 'unknown')
    q = action.raw_probabilities[:3]
    assert action.label == action.labels[int(decide(q[None], clf.unknown_threshold)[0])]
    # The calibrated probabilities are the softmax of the logits over the temperature.
    x = torch.from_numpy(np.float32(np.ones((1, loaded.classifier.config.input_units))))
    with torch.no_grad():
        expected = torch.softmax(loaded.classifier(x) / clf.temperature, dim=-1)
    torch.testing.assert_close(loaded.classifier.probabilities(x), expected)


def test_feature_history_pools_the_last_seconds_by_time_not_by_count():
    history = FeatureHistory(0.1)
    ms = 1_000_000
    np.testing.assert_allclose(history.push(0, [1.0, 10.0]), [1.0, 10.0])
    np.testing.assert_allclose(history.push(50 * ms, [3.0, 30.0]), [2.0, 20.0])
    # The window at 0 ms is 0.1 s old at 100 ms: no longer in (0, 100] ms.
    np.testing.assert_allclose(history.push(100 * ms, [5.0, 50.0]), [4.0, 40.0])
    # A gap longer than the history leaves only the newest window.
    np.testing.assert_allclose(history.push(400 * ms, [7.0, 70.0]), [7.0, 70.0])
    with pytest.raises(ValueError, match='not after'):
        history.push(400 * ms, [0.0, 0.0])
    last = FeatureHistory(0.1, 'mean_last')
    last.push(0, [2.0])
    np.testing.assert_allclose(last.push(50 * ms, [4.0]), [3.0, 4.0])
    single = FeatureHistory(0.0)
    single.push(0, [2.0])
    np.testing.assert_allclose(single.push(1, [4.0]), [4.0])  # history 0: the window alone
    # The same span at 60 and at 20 windows per second: constant features pool the same.
    rates = [pool_history(np.arange(n) * (10 ** 9 // n), np.ones((n, 3)), 0.25)[-1]
             for n in (60, 20)]
    np.testing.assert_allclose(rates[0], rates[1])
    with pytest.raises(ValueError, match='history_pool'):
        ClassifierConfig(history_pool='median')
    with pytest.raises(ValueError, match='history_s'):
        ac.ClassifierTrainConfig(history_s=-1.0)


def test_a_classifier_with_history_pools_in_training_and_in_the_predictor(
        tiny_checkpoint, tmp_path):
    config = ac.ClassifierTrainConfig(epochs=5, train_stride_frames=4, eval_stride_frames=4,
                                      history_s=0.2, history_pool='mean_last',
                                      num_threads=1)
    out = tmp_path / 'with_history.pt'
    ac.run(tiny_checkpoint, config, output=out, recordings=_corpus(), fps=FPS)
    loaded = checkpoint.load(out)
    clf = loaded.classifier
    assert (clf.config.history_s, clf.config.history_pool) == (0.2, 'mean_last')
    width = checkpoint.load(tiny_checkpoint).model.features(
        torch.zeros(1, loaded.input_frames, 24, 3))[clf.config.feature].shape[1]
    assert clf.config.input_units == 2 * width  # the mean, then the newest window
    predictor = Predictor(loaded, PredictorConfig(classify=True, smooth_labels=False,
                                                  feature_layers=(clf.config.feature,)))
    poses = _corpus()[0].positions_m + skeleton.rest_pose_m()
    stamps, feats, probs = [], [], []
    for i, pose in enumerate(poses[:60]):
        stamp = 10 ** 9 + int(i * 1e9 / FPS)
        predictor.add_frame('b', stamp, 'world', skeleton.JOINT_NAMES, pose)
        for o in predictor.step(stamp):
            stamps.append(o.stamp_ns)
            feats.append(o.features[clf.config.feature])
            probs.append(o.action_probabilities)
    pooled = pool_history(np.array(stamps), np.stack(feats), 0.2, 'mean_last')
    with torch.no_grad():
        expected = clf.probabilities(torch.from_numpy(pooled)).numpy()
    np.testing.assert_allclose(np.stack(probs), expected, atol=1e-5)
    # Not the single window's classification: the history enters.
    single = pool_history(np.array(stamps), np.stack(feats), 0.0, 'mean_last')
    with torch.no_grad():
        alone = clf.probabilities(torch.from_numpy(single)).numpy()
    assert np.abs(np.stack(probs)[-1] - alone[-1]).max() > 1e-4


def test_input_normalisation_by_hand():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(2, 4, 3, 3)).astype(np.float32)  # (B, T, J, 3)
    assert normalise_input(x, 'trial') is x
    window = normalise_input(x, 'window')
    np.testing.assert_allclose(window, x - x.mean(axis=1, keepdims=True), atol=1e-6)
    # A constant mean pose already taken off cancels: the result is the same.
    offset = rng.normal(size=(2, 1, 3, 3)).astype(np.float32)
    np.testing.assert_allclose(normalise_input(x + offset, 'window'), window, atol=1e-5)
    recent = rng.normal(size=(2, 3, 3))
    np.testing.assert_allclose(normalise_input(x, 'recent', recent), x - recent[:, None],
                               atol=1e-6)
    # Missing joints: left out of the window's mean, zero in the result.
    valid = np.ones((2, 4, 3), bool)
    valid[0, :2, 1] = False
    out = normalise_input(x, 'window', valid=valid)
    np.testing.assert_allclose(out[0, 2:, 1], x[0, 2:, 1] - x[0, 2:, 1].mean(axis=0),
                               atol=1e-6)
    assert not out[0, :2, 1].any()
    with pytest.raises(ValueError, match='input_mean'):
        ClassifierConfig(input_mean='median')
    with pytest.raises(ValueError, match='recent_mean_s'):
        ac.ClassifierTrainConfig(input_mean='recent', recent_mean_s=0.0)


def _turn_z(poses_m, angle_rad):
    """Return poses (..., 3) turned about Z by `angle_rad`."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return poses_m @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]], np.float32)


def test_heading_turns_each_window_to_face_x_whatever_its_heading():
    rng = np.random.default_rng(3)
    rest = skeleton.rest_pose_m().astype(np.float32)
    motion = rest + 0.02 * rng.normal(size=(2, 5, 24, 3)).astype(np.float32)
    out = face_forward(motion)
    # The rest pose faces +X (left hip at +Y); a body turned by any angle is turned back.
    for angle in (0.7, -2.0, math.pi):
        np.testing.assert_allclose(face_forward(_turn_z(motion, angle)), out, atol=1e-5)
    li, ri = skeleton.JOINT_INDEX['left_hip'], skeleton.JOINT_INDEX['right_hip']
    assert (out[:, :, li, 1] > out[:, :, ri, 1]).all()
    # Heights and distances from the vertical through the root are kept.
    np.testing.assert_allclose(out[..., 2], motion[..., 2])
    np.testing.assert_allclose(np.hypot(out[..., 0], out[..., 1]),
                               np.hypot(motion[..., 0], motion[..., 1]), atol=1e-6)
    # 'heading' turns, then takes the fixed pose off; missing joints are zero and the
    # heading comes from the observed ones (here the shoulders alone).
    fixed = rng.normal(size=(2, 24, 3)).astype(np.float32)
    valid = np.ones((2, 5, 24), bool)
    valid[0, :, [li, ri]] = False
    got = normalise_input(_turn_z(motion, 1.1), 'heading', fixed, valid)
    np.testing.assert_allclose(got[1], out[1] - fixed[1], atol=1e-5)
    assert not got[0, :, [li, ri]].any()
    np.testing.assert_allclose(got[0][valid[0]], (face_forward(motion, valid)[0]
                                                  - fixed[0])[valid[0]], atol=1e-5)
    # No left-right axis (all those joints missing): the window stays as it is.
    none = np.zeros((1, 5, 24), bool)
    np.testing.assert_array_equal(face_forward(motion[:1], none), motion[:1])
    with pytest.raises(ValueError, match='fixed_mean_pose_m'):
        ClassifierConfig(input_mean='heading')


def test_recent_mean_pose_forgets_by_time_at_any_rate():
    # A step from 0 to 1 at t = 0: after one time constant the mean is 1 - 1/e at 60 and 240 Hz.
    for fps in (60.0, 240.0):
        poses = np.concatenate([np.zeros((10, 2, 3)), np.ones((int(fps) + 1, 2, 3))])
        means = recent_mean_poses(poses, fps, 1.0)
        assert means.shape == poses.shape and not means[9].any()
        np.testing.assert_allclose(means[9 + int(fps)], 1.0 - math.exp(-1.0), atol=1e-6)
    tracker = RecentMeanPose(0.5)
    np.testing.assert_allclose(tracker.update(0, [[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]],
                                              [True, False]), [[1, 2, 3], [0, 0, 0]])
    # A joint's first observation sets its mean; a missing one keeps its own.
    mean = tracker.update(10 ** 9, [[3.0, 2.0, 1.0], [5.0, 5.0, 5.0]], [False, True])
    np.testing.assert_allclose(mean, [[1, 2, 3], [5, 5, 5]])
    mean = tracker.update(15 * 10 ** 8, [[3.0, 2.0, 1.0], [7.0, 7.0, 7.0]])
    w = 1.0 - math.exp(-1.0)  # 0.5 s later
    np.testing.assert_allclose(mean, [[1 + 2 * w, 2, 3 - 2 * w], [5 + 2 * w] * 3])
    with pytest.raises(ValueError, match='time_constant_s'):
        RecentMeanPose(0.0)


@pytest.mark.parametrize('input_mean', ['recent', 'fixed', 'heading'])
def test_the_classifier_reads_the_same_input_in_training_and_in_the_predictor(
        shipped_shape_checkpoint, tmp_path, input_mean):
    # Recordings with mean poses of their own, so 'fixed' differs from each one's.
    recs = [dataclasses.replace(r, mean_pose_m=r.mean_pose_m + np.float32(0.02 * (k % 5)))
            for k, r in enumerate(_corpus())]
    config = ac.ClassifierTrainConfig(epochs=5, train_stride_frames=4, eval_stride_frames=4,
                                      input_mean=input_mean, recent_mean_s=0.3, num_threads=1)
    out = tmp_path / f'{input_mean}_mean.pt'
    ac.run(shipped_shape_checkpoint, config, output=out, recordings=recs, fps=FPS)
    loaded = checkpoint.load(out)
    clf = loaded.classifier
    assert clf.config.input_mean == input_mean
    rec = recs[0]
    # Offline, as in training: the window ending at each frame less the input's mean there.
    x, owner, ends = ac._windows([rec], [0], loaded.input_frames, 1)
    if input_mean == 'recent':
        assert clf.config.recent_mean_s == 0.3
        taken = recent_mean_poses(rec.positions_m, FPS, 0.3)[ends]
    else:
        _, classes, split, _ = ac.split_corpus(recs)
        train = [r for r, s, c in zip(recs, split, classes) if s == 'train' and c >= -1]
        if input_mean == 'fixed':  # the training recordings' mean pose (unsupported class not)
            fixed = np.mean([r.mean_pose_m for r in train], axis=0)
            taken = np.broadcast_to(fixed - rec.mean_pose_m, (len(ends), 24, 3))
        else:  # the average training window facing +X; the windows themselves turn
            xt, owner_t, _ = ac._windows(train, range(len(train)), loaded.input_frames, 4)
            absolute = xt + np.stack([r.mean_pose_m for r in train])[owner_t][:, None]
            fixed = face_forward(absolute).mean(axis=(0, 1))
            x = x + rec.mean_pose_m
            taken = np.broadcast_to(fixed, (len(ends), 24, 3))
        np.testing.assert_allclose(np.reshape(clf.config.fixed_mean_pose_m, (24, 3)), fixed,
                                   atol=1e-6)
    feats = layer_features(loaded.model, normalise_input(x, input_mean, taken),
                           (clf.config.feature,))[clf.config.feature]
    with torch.no_grad():
        expected = clf.probabilities(torch.from_numpy(feats)).numpy()
    # Online: the forecast's own (running) mean pose differs; the classifier's input does not.
    predictor = Predictor(loaded, PredictorConfig(classify=True, smooth_labels=False))
    got = {}
    for i, pose in enumerate(rec.positions_m[:90] + rec.mean_pose_m):
        stamp = 10 ** 9 + int(round(i * 1e9 / FPS))
        predictor.add_frame('b', stamp, 'world', skeleton.JOINT_NAMES, pose)
        for o in predictor.step(stamp):
            got[i] = o.action_probabilities
    frames = sorted(set(got) & set(ends.tolist()))
    assert len(frames) > 50
    np.testing.assert_allclose(np.stack([got[i] for i in frames]),
                               expected[np.searchsorted(ends, frames)], atol=1e-4)
    with pytest.raises(ValueError, match='fixed_mean_pose_m'):
        dataclasses.replace(clf.config, input_mean='trial' if input_mean != 'recent'
                            else 'heading')


def _copies_change_the_classifier(tiny_checkpoint, tmp_path, option: str) -> bool:
    """Return whether 1 copy per recording (option) changes the classifier of the same seed."""
    weights = {}
    for copies in (0, 1):
        out = tmp_path / f'{option}{copies}.pt'
        ac.run(tiny_checkpoint, ac.ClassifierTrainConfig(
            epochs=2, train_stride_frames=8, eval_stride_frames=8, num_threads=1,
            **{option: copies}), output=out, recordings=_corpus(), fps=FPS)
        weights[copies] = checkpoint.load(out).classifier.state_dict()
    return any(not torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


def test_mean_pose_swaps_renormalise_copies_with_another_recordings_mean(
        tiny_checkpoint, tmp_path):
    recs = [dataclasses.replace(r, mean_pose_m=r.mean_pose_m + np.float32(0.01 * k))
            for k, r in enumerate(_corpus()[:3])]
    copies = ac.swap_mean_poses(recs, 2, seed=0)
    assert len(copies) == 6 and ac.swap_mean_poses(recs[:1], 2, seed=0) == []
    for k, copy in enumerate(copies):
        rec = recs[k % 3]
        assert copy.name == rec.name and copy.label == rec.label
        # The same poses, minus another recording's mean pose.
        np.testing.assert_allclose(copy.positions_m + copy.mean_pose_m,
                                   rec.positions_m + rec.mean_pose_m, atol=1e-6)
        assert not np.allclose(copy.mean_pose_m, rec.mean_pose_m)
        assert any(np.array_equal(copy.mean_pose_m, r.mean_pose_m) for r in recs)
    with pytest.raises(ValueError, match='mean_pose_swaps'):
        ac.ClassifierTrainConfig(mean_pose_swaps=-1)
    assert _copies_change_the_classifier(tiny_checkpoint, tmp_path, 'mean_pose_swaps')


def test_yaw_copies_turn_poses_and_mean_pose_together_about_z(tiny_checkpoint, tmp_path):
    recs = _corpus()[:3]
    copies = ac.turn_copies(recs, 2, seed=0)
    assert len(copies) == 6 and ac.turn_copies(recs, 2, seed=0)[0].positions_m.tobytes() \
        == copies[0].positions_m.tobytes()  # seeded
    for k, copy in enumerate(copies):
        rec = recs[k % 3]
        assert copy.name == rec.name and copy.label == rec.label
        for got, orig in ((copy.positions_m, rec.positions_m),
                          (copy.mean_pose_m, rec.mean_pose_m)):
            # Heights and horizontal distances from the root are kept; the heading is not.
            np.testing.assert_allclose(got[..., 2], orig[..., 2], atol=1e-6)
            np.testing.assert_allclose(np.linalg.norm(got[..., :2], axis=-1),
                                       np.linalg.norm(orig[..., :2], axis=-1), atol=1e-5)
        assert not np.allclose(copy.positions_m, rec.positions_m, atol=1e-3)
        # One rotation for the whole copy: the un-normalised poses turn as the normalised.
        a = np.arctan2(copy.mean_pose_m[..., 1], copy.mean_pose_m[..., 0]) - np.arctan2(
            rec.mean_pose_m[..., 1], rec.mean_pose_m[..., 0])
        big = np.linalg.norm(rec.mean_pose_m[..., :2], axis=-1) > 0.05
        turn = np.angle(np.exp(1j * a[big]))
        np.testing.assert_allclose(turn, turn[0], atol=1e-4)
    with pytest.raises(ValueError, match='yaw_copies'):
        ac.ClassifierTrainConfig(yaw_copies=-1)
    assert _copies_change_the_classifier(tiny_checkpoint, tmp_path, 'yaw_copies')


def test_too_few_recordings_is_a_clear_error(tiny_checkpoint):
    recs = [_recording('a', 0, 0.5, 1), _recording('b', 1, 1.5, 2)]
    with pytest.raises(ValueError, match='val_subjects'):
        ac.run(tiny_checkpoint, ac.ClassifierTrainConfig(num_threads=1), recordings=recs,
               fps=FPS)
    with pytest.raises(ValueError, match='unknown_target'):
        ac.ClassifierTrainConfig(unknown_target=1.5)


def test_the_command_on_the_shared_data(tiny_checkpoint, tmp_path):
    """`motionte classifier` as the docs show it (its data and split), fewer epochs and windows."""
    root = Path(os.environ.get('MOTIONTE_DATA')
                or Path(__file__).resolve().parents[1].parent / 'shared' / 'data')
    if not (root / 'cmu' / 'INDEX.tsv').is_file():
        pytest.skip(f'no shared data at {root}')
    from motionte_ros import cli
    import yaml
    shipped = yaml.safe_load((Path(__file__).resolve().parents[1] / 'config'
                              / 'classifier.yaml').read_text())
    yaml_path = tmp_path / 'classifier.yaml'
    yaml_path.write_text(yaml.safe_dump({**shipped, 'epochs': 2, 'train_stride_frames': 20,
                                         'eval_stride_frames': 20, 'num_threads': 1}))
    out, report = tmp_path / 'c.pt', tmp_path / 'c.json'
    assert cli.main(['classifier', '--checkpoint', str(tiny_checkpoint), '--config',
                     str(yaml_path), '--output', str(out), '--json', str(report)]) == 0
    result = json.loads(report.read_text())
    assert 'unknown' not in result['classes']
    assert {'walking', 'running', 'jumping', 'dancing'} <= set(result['classes'])
    assert result['test']['other_windows'] > 0 and math.isfinite(result['temperature'])
    assert checkpoint.load(out).class_names == tuple(result['classes'])
    # Every subject in one split: the configured ones validate and test, the others train.
    data = shipped['data']
    for action, splits in result['subjects'].items():
        people = {name: set(splits[name]) - {ac.EXPMAP_SUBJECT} for name in splits}
        assert people['val'] <= set(data['val_subjects']), action
        assert people['test'] <= set(data['test_subjects']), action
        assert not people['train'] & set(data['val_subjects'] + data['test_subjects']), action
    assert set(result['subjects']['dancing']['val']) == {'94'}
    assert result['unsupported']['cartwheel'] == 'no validation recording'


def test_label_benchmark_replays_recordings_raw_and_smoothed(tiny_checkpoint, tmp_path,
                                                             monkeypatch):
    import importlib.util
    path = Path(__file__).resolve().parents[1] / 'bench' / 'bench_labels.py'
    spec = importlib.util.spec_from_file_location('bench_labels', path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.changes(['a', 'a', 'b', 'b', 'a']) == 2
    assert bench.first_time(np.array([0.0, 1.0, 2.0]), ['a', 'b', 'b'], 'b', 0.5) == 0.5
    assert bench.first_time(np.array([0.0, 1.0]), ['a', 'a'], 'b', 0.0) is None
    out = tmp_path / 'with_classifier.pt'
    ac.run(tiny_checkpoint, ac.ClassifierTrainConfig(epochs=20, train_stride_frames=4,
                                                     eval_stride_frames=4, num_threads=1),
           output=out, recordings=_corpus(), fps=FPS)
    ckpt = checkpoint.load(out)
    recs = [(r.name, r.action if r.label >= 0 else 'unknown', r.positions_m + r.mean_pose_m)
            for r in _corpus() if r.encoder_split == 'test' and r.label in (-1, 0, 1)]
    monkeypatch.setattr(bench, 'load', lambda split, c, data=None: (recs, FPS))
    result = bench.run(ckpt, 'test', bench.LabelFilterConfig(), segment_s=2.0,
                       sweep=[bench.LabelFilterConfig(), bench.LabelFilterConfig(20, 0.02, 2)],
                       sweep_unknown_targets=[0.5, 0.9])
    assert [s['name'] for s in result['singles']] == [r[0] for r in recs]
    # The swept thresholds turn those shares of the 'other' frames unknown (raw).
    assert [e['unknown_target'] for e in result['sweep']] == [0.5, 0.5, 0.9, 0.9]
    low, high = result['sweep'][0], result['sweep'][2]
    assert low['unknown_threshold'] < high['unknown_threshold']
    assert (low['summary']['raw']['other_unknown'] == pytest.approx(0.5, abs=0.05)
            and high['summary']['raw']['other_unknown'] == pytest.approx(0.9, abs=0.05))
    assert len(result['pairs']) == 2  # walking -> running and back
    for kind in ('raw', 'smoothed'):
        summary = result['summary'][kind]
        assert 0.0 <= summary['accuracy'] <= 1.0 and summary['pairs'] == 2
    # The filter never changes the label more often than the windows do.
    assert (result['summary']['smoothed']['changes_per_10s']
            <= result['summary']['raw']['changes_per_10s'])
    assert 'smoothed' in bench.format_table(result)
    assert 'the rule (docs/studies/label_subjects.md) picks' in bench.format_table(result)


def test_the_label_rule_picks_by_recognised_changes_within_eligible_settings():
    import importlib.util
    path = Path(__file__).resolve().parents[1] / 'bench' / 'bench_labels.py'
    spec = importlib.util.spec_from_file_location('bench_labels', path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)

    def entry(changes, other, accuracy, recognised, within):
        return {'summary': {'smoothed': {
            'changes_per_10s': changes, 'other_unknown': other, 'accuracy': accuracy,
            'recognised_within_0.5s': recognised, 'within_0.5s': within}}}

    base = entry(0.5, 0.9, 0.70, 1, 2)['summary']
    sweep = [entry(1.2, 0.9, 0.70, 5, 9),   # too many changes
             entry(0.8, 0.7, 0.70, 4, 9),   # 'other' too seldom unknown
             entry(0.8, 0.9, 0.60, 4, 9),   # accuracy 10 points less
             entry(0.9, 0.9, 0.68, 2, 3),   # eligible, follows more
             entry(0.9, 0.9, 0.72, 1, 2)]   # eligible, as many as the defaults
    assert bench.choose({'summary': base, 'sweep': sweep}) is sweep[3]
    # Nothing that follows more than the run's own setting: the defaults stay.
    assert bench.choose({'summary': base, 'sweep': sweep[:3] + sweep[4:]}) is None
