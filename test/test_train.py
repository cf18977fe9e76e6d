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

"""Training: seeded, schedules, best checkpoint, classifier, and resuming."""

from pathlib import Path

from motionte_ros.config import from_dict, to_dict
from motionte_ros.models import checkpoint
from motionte_ros.training import train
from motionte_ros.training.tiny import tiny_train_config
import pytest
import torch

torch.set_num_threads(1)


def _config(tmp_path, **overrides):
    values = tiny_train_config(tmp_path / 'm.pt', **overrides)
    return from_dict(train.TrainConfig, values)


def test_training_lowers_the_loss_and_keeps_the_best(tmp_path):
    result = train.run(_config(tmp_path, epochs=4), progress=False)
    losses = [e['loss'] for e in result.history]
    assert len(losses) == 4 and losses[-1] < losses[0]
    loaded = checkpoint.load(tmp_path / 'm.pt')
    best = min(e['val_mpjpe_mm'] for e in result.history)
    assert loaded.metrics['best_val_mpjpe_mm'] == pytest.approx(best)
    assert loaded.classifier is not None
    assert 0.0 <= loaded.metrics['classifier_val_accuracy'] <= 1.0
    assert loaded.train_config['epochs'] == 4
    assert train.state_path_of(tmp_path / 'm.pt').is_file()


def test_resume_continues_where_it_stopped(tmp_path):
    straight = train.run(_config(tmp_path / 'a', epochs=4), progress=False)
    train.run(_config(tmp_path / 'b', epochs=2), progress=False)
    resumed = train.run(_config(tmp_path / 'b', epochs=4), resume=True, progress=False)
    assert [e['epoch'] for e in resumed.history] == [1, 2, 3, 4]
    # The same seeds, optimizer state and schedules: the loss continues exactly.
    assert [e['loss'] for e in resumed.history] == pytest.approx(
        [e['loss'] for e in straight.history], rel=1e-5)
    assert resumed.history[2]['loss'] < resumed.history[0]['loss']


def test_resume_without_state_raises(tmp_path):
    with pytest.raises(FileNotFoundError, match='no training state'):
        train.run(_config(tmp_path), resume=True, progress=False)


def test_a_fine_tune_starts_from_the_checkpoints_weights(tmp_path):
    start = train.run(_config(tmp_path / 'a', epochs=2, classifier_epochs=0), progress=False)
    # A learning rate of 0: the fine-tune's best weights are the start's, exactly.
    tuned = train.run(_config(tmp_path / 'b', epochs=1, lr=0.0, classifier_epochs=0,
                              init_checkpoint=str(tmp_path / 'a' / 'm.pt')), progress=False)
    for name, value in start.model.state_dict().items():
        assert torch.equal(value, tuned.model.state_dict()[name]), name
    fresh = train.run(_config(tmp_path / 'c', epochs=1, lr=0.0, classifier_epochs=0),
                      progress=False)
    assert not all(torch.equal(v, fresh.model.state_dict()[k])
                   for k, v in start.model.state_dict().items())
    other = _config(tmp_path / 'd', init_checkpoint=str(tmp_path / 'a' / 'm.pt'))
    other = from_dict(train.TrainConfig, {**to_dict(other), 'model_config': {
        **other.model_config, 'bottleneck_units': 6}})
    with pytest.raises(ValueError, match=r"h_te in \['bottleneck_units'\]: set model"):
        train.run(other, progress=False)


def test_horizon_weights_fall_with_the_horizon_and_average_one():
    torch.testing.assert_close(train.horizon_weights(4, 0.0), torch.ones(4))
    w = train.horizon_weights(4, 1.0)
    torch.testing.assert_close(w, torch.tensor([1, 1 / 2, 1 / 3, 1 / 4]) * 4 / (25 / 12))
    assert float(w.mean()) == pytest.approx(1.0)
    pred, target = torch.zeros(2, 4, 24, 3), torch.zeros(2, 4, 24, 3)
    target[:, 0, :, 0] = 1.0  # an error in the first frame only
    last = torch.zeros(2, 1, 24, 3)
    plain = train.prediction_loss(pred, target, last, 0.0, 'mean', 'euclidean')
    weighted = train.prediction_loss(pred, target, last, 0.0, 'mean', 'euclidean', 1.0)
    assert float(weighted) == pytest.approx(float(plain) * float(w[0]), rel=1e-5)


def test_a_run_with_every_forecast_lever_is_reproducible(tmp_path):
    fixtures = Path(__file__).resolve().parent / 'fixtures'
    data = {'data_root': str(fixtures), 'cache_dir': str(tmp_path / 'cache'),
            'input_frames': 5, 'output_frames': 10, 'stride_frames': 2,
            'val_subjects': ['35'], 'test_subjects': [], 'short_trials': 'keep'}
    levers = {'synthetic_windows': 0, 'data': data, 'batch_size': 8, 'epochs': 2,
              'augment_speed_min': 0.33, 'augment_speed_max': 1.5,
              'loss_horizon_power': 0.5, 'augment_yaw': True, 'classifier_epochs': 0,
              'augment_tracker_fraction': 0.5, 'augment_bone_scale': 0.1}
    model = {'joint_units': 4, 'limb_units': 8, 'node_units': 8, 'body_units': 16,
             'bottleneck_units': 8, 'upper_units': 16, 'init': 'xavier', 'residual': True,
             'residual_gate': True, 'velocity_residual': True, 'fallback_gate': True,
             'input_frames': 5, 'output_frames': 10}
    runs = [train.run(_config(tmp_path / name, model_config=model, **levers), progress=False)
            for name in ('a', 'b')]
    assert [e['loss'] for e in runs[0].history] == [e['loss'] for e in runs[1].history]
    for key, value in runs[0].final_state.items():
        assert torch.equal(value, runs[1].final_state[key]), key
    with pytest.raises(ValueError, match='need recorded windows'):
        train.run(_config(tmp_path / 'c', augment_speed_min=0.5), progress=False)
    # The tracker augmentation is one of the levers: off, the same run trains differently.
    clean = train.run(_config(tmp_path / 'd', model_config=model, **{
        **levers, 'augment_tracker_fraction': 0.0}), progress=False)
    assert clean.history[0]['loss'] != runs[0].history[0]['loss']
    for bad, match in (({'augment_tracker_fraction': 1.5}, 'augment_tracker_fraction'),
                       ({'augment_bone_scale': 1.0}, 'augment_bone_scale'),
                       ({'augment_tracker_fraction': 0.5, 'augment_tracker': {'rate_hz': -1}},
                        'invalid tracker degradation')):
        with pytest.raises(ValueError, match=match):
            train.run(_config(tmp_path / 'e', **bad), progress=False)


def test_input_dropout_rises_linearly():
    config = train.TrainConfig(epochs=5, input_dropout_start=0.1, input_dropout_end=0.3)
    assert [round(train.dropout_at(config, e), 6) for e in range(5)] == \
        [0.1, 0.15, 0.2, 0.25, 0.3]


def test_learning_rate_decays_by_cosine():
    config = train.TrainConfig(epochs=3, lr=1.0, lr_final_fraction=0.1)
    assert [train.lr_at(config, e) for e in range(3)] == pytest.approx([1.0, 0.55, 0.1])
    assert train.lr_at(train.TrainConfig(epochs=3, lr=0.01), 2) == pytest.approx(0.01)


def test_loss_reductions():
    pred = torch.zeros(2, 3, 24, 3)
    target = torch.ones(2, 3, 24, 3)
    last = torch.zeros(2, 1, 24, 3)
    # 'sum': half the squared norm of each window's error, averaged over windows.
    assert float(train.prediction_loss(pred, target, last, 0.0, 'sum')) == pytest.approx(108)
    assert float(train.prediction_loss(pred, target, last, 0.0, 'mean')) == pytest.approx(1)
    # The velocity term: only the first frame moves (by 1) in the target.
    assert float(train.prediction_loss(pred, target, last, 2.0, 'mean')) == \
        pytest.approx(1 + 2 * (1 / 3))


def test_euclidean_loss_is_the_mean_joint_distance():
    pred = torch.zeros(2, 3, 24, 3)
    target = torch.zeros(2, 3, 24, 3)
    target[..., 0], target[..., 1] = 3.0, 4.0  # every joint 5 away
    target[1, :, 0] = 0.0  # ... but one joint per frame of the second window exact
    last = torch.zeros(2, 1, 24, 3)
    mean_distance = 5.0 * (2 * 3 * 24 - 3) / (2 * 3 * 24)
    loss = train.prediction_loss(pred, target, last, 0.0, 'mean', 'euclidean')
    assert float(loss) == pytest.approx(mean_distance, rel=1e-6)
    # 'sum': each window's joint distances summed (72 joints x frames), averaged.
    assert float(train.prediction_loss(pred, target, last, 0.0, 'sum', 'euclidean')) == \
        pytest.approx(72 * mean_distance, rel=1e-6)
    # Velocity: only the first predicted frame moves (the exact joint does not).
    with_velocity = train.prediction_loss(pred, target, last, 2.0, 'mean', 'euclidean')
    assert float(with_velocity) == pytest.approx(mean_distance + 2 * mean_distance / 3,
                                                 rel=1e-6)
    pred.requires_grad_(True)
    train.prediction_loss(pred, target, last, 1.0, 'mean', 'euclidean').backward()
    assert torch.isfinite(pred.grad).all()  # finite where a joint is exact
    with pytest.raises(AssertionError, match='norm'):
        train.prediction_loss(pred, target, last, 0.0, 'mean', 'l1')


def test_unknown_optimizer_or_key_raises(tmp_path):
    with pytest.raises(ValueError, match='unknown optimizer'):
        train.run(_config(tmp_path, optimizer='lbfgs'), progress=False)
    with pytest.raises(ValueError, match='unknown keys'):
        _config(tmp_path, epoch=3)


def test_main_writes_json_and_table(tmp_path, capsys):
    import json
    import yaml
    cfg = tmp_path / 'c.yaml'
    cfg.write_text(yaml.safe_dump(tiny_train_config(tmp_path / 'm.pt', epochs=2)))
    assert train.main(['--config', str(cfg), '--json', str(tmp_path / 'r.json'),
                       '--quiet']) == 0
    out = capsys.readouterr().out
    assert 'best validation MPJPE' in out
    data = json.loads((tmp_path / 'r.json').read_text())
    assert len(data['history']) == 2 and data['checkpoint'].endswith('m.pt')
    # The same recipe observing 10 frames: the model and its training windows.
    assert train.main(['--config', str(cfg), '--input-frames', '10', '--output',
                       str(tmp_path / 'short.pt'), '--quiet']) == 0
    short = checkpoint.load(tmp_path / 'short.pt')
    assert short.input_frames == 10 and short.model.input_frames == 10


def test_every_training_config_loads_with_its_data_and_augmentation():
    # A recipe a doc points at must stay readable: every field known, its data a DataConfig,
    # its tracker augmentation a TrackerDegradation.
    from motionte_ros.config import load_yaml
    from motionte_ros.data.dataset import DataConfig
    from motionte_ros.data.tracker_degradation import TrackerDegradation
    paths = sorted((Path(__file__).resolve().parents[1] / 'config').glob('train_*.yaml'))
    assert any(p.name == 'train_h_te_tracker.yaml' for p in paths)
    for path in paths:
        config = load_yaml(train.TrainConfig, path)
        data = from_dict(DataConfig, config.data, where=f'{path.name} data')
        assert data.input_frames == config.model_config.get('input_frames', data.input_frames)
        if config.augment_tracker_fraction > 0:
            from_dict(TrackerDegradation, config.augment_tracker, where=path.name)
            assert train._tracker_augmentation(config) is not None
