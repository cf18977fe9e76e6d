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

"""Tests of the GRU and siMLPe-style baselines, the DCT and the joint-count options."""

import math

from motionte_ros.config import from_dict
from motionte_ros.data.synthetic import synthetic_windows
from motionte_ros.data.windows import make_window_set
from motionte_ros.models import checkpoint, dct
from motionte_ros.models import registry
from motionte_ros.models.gru import GRUConfig, interpolation_matrix, ResidualGRU
from motionte_ros.models.h_te import limb_gather_index
from motionte_ros.models.simlpe import SiMLPe, SiMLPeConfig
from motionte_ros.training import evaluate, train
import numpy as np
import pytest
import torch

torch.set_num_threads(1)


def test_dct_matrix_matches_hand_values_and_is_orthonormal():
    d2 = dct.dct_matrix(2, torch.float64)
    r = 1 / math.sqrt(2)
    assert torch.allclose(d2, torch.tensor([[r, r], [r, -r]], dtype=torch.float64))
    d = dct.dct_matrix(7, torch.float64)
    assert torch.allclose(d @ d.T, torch.eye(7, dtype=torch.float64), atol=1e-12)
    # A constant signal has only the DC coefficient, sqrt(n) times the constant.
    c = dct.dct(torch.full((1, 7, 2), 3.0, dtype=torch.float64), dim=1)
    assert c[0, 0, 0].item() == pytest.approx(3.0 * math.sqrt(7))
    assert torch.allclose(c[0, 1:], torch.zeros(6, 2, dtype=torch.float64), atol=1e-12)


def test_idct_inverts_dct_along_any_dim():
    x = torch.randn(3, 9, 4, dtype=torch.float64)
    for dim in (0, 1, 2):
        assert torch.allclose(dct.idct(dct.dct(x, dim), dim), x, atol=1e-12)


def test_dct_rejects_empty_length():
    with pytest.raises(ValueError, match='positive'):
        dct.dct_matrix(0)


@pytest.mark.parametrize('name', ['gru', 'simlpe'])
def test_registered_baselines_map_windows_to_windows(name):
    model = registry.build(name, {'input_frames': 12, 'output_frames': 7})
    assert name in registry.LEARNED_BASELINES and name not in registry.TEMPORAL_ENCODERS
    y = model(torch.randn(5, 12, 24, 3) * 0.1)
    assert y.shape == (5, 7, 24, 3)
    assert registry.name_of(model) == name
    with pytest.raises(ValueError, match='expected input'):
        model(torch.zeros(5, 11, 24, 3))
    with pytest.raises(ValueError, match='unknown keys'):
        registry.build(name, {'no_such_field': 1})


def test_gru_with_zero_readout_repeats_the_last_pose():
    model = ResidualGRU(GRUConfig(input_frames=6, output_frames=4, hidden_units=8))
    with torch.no_grad():
        model.readout.weight.zero_()
    x = torch.randn(3, 6, 24, 3)
    assert torch.allclose(model(x), x[:, -1:].expand(-1, 4, -1, -1), atol=1e-6)


def test_gru_decoder_feeds_back_its_predictions():
    # With a readout bias b (scaled units) every step adds b: a straight line.
    model = ResidualGRU(GRUConfig(input_frames=3, output_frames=5, hidden_units=4,
                                  position_scale=2.0))
    with torch.no_grad():
        model.readout.weight.zero_()
        model.readout.bias.fill_(0.5)
    x = torch.zeros(1, 3, 24, 3)
    y = model(x)
    steps = torch.arange(1, 6, dtype=torch.float32) * 0.5 / 2.0  # metres after k steps
    assert torch.allclose(y[0, :, 7, 1], steps, atol=1e-6)


def test_gru_frame_step_interpolates_between_recurrent_steps():
    model = ResidualGRU(GRUConfig(input_frames=9, output_frames=7, hidden_units=4,
                                  frame_step=3, position_scale=1.0))
    with torch.no_grad():
        model.readout.weight.zero_()
        model.readout.bias.fill_(0.3)  # each coarse step (3 frames) adds 0.3: 0.1 a frame
    y = model(torch.zeros(2, 9, 24, 3))
    assert torch.allclose(y[0, :, 5, 2], 0.1 * torch.arange(1, 8, dtype=torch.float32),
                          atol=1e-6)
    w = interpolation_matrix(4, 3)  # frames 1..4 from coarse poses at 0, 3, 6
    assert torch.allclose(w, torch.tensor([[2 / 3, 1 / 3, 0], [1 / 3, 2 / 3, 0],
                                           [0, 1, 0], [0, 2 / 3, 1 / 3]]))


def test_gru_tied_shares_one_cell_and_untied_has_two():
    tied = ResidualGRU(GRUConfig(input_frames=4, output_frames=2, hidden_units=8))
    untied = ResidualGRU(GRUConfig(input_frames=4, output_frames=2, hidden_units=8,
                                   tied=False))
    assert tied.encoder is tied.decoder
    cell = sum(p.numel() for p in tied.encoder.parameters())
    assert sum(p.numel() for p in untied.parameters()) == \
        sum(p.numel() for p in tied.parameters()) + cell


def test_simlpe_without_blocks_and_identity_layers_is_shift_plus_last_pose():
    model = SiMLPe(SiMLPeConfig(input_frames=8, output_frames=5, blocks=0))
    with torch.no_grad():
        for layer in (model.fc_in, model.fc_out):
            layer.weight.copy_(torch.eye(72))
            layer.bias.zero_()
    x = torch.randn(2, 8, 24, 3, dtype=torch.float32)
    # DCT -> identity -> inverse DCT is the input; the time map keeps frames 0..4.
    assert torch.allclose(model(x), x[:, :5] + x[:, -1:], atol=1e-5)


def test_simlpe_time_map_repeats_the_last_frame_beyond_the_input():
    model = SiMLPe(SiMLPeConfig(input_frames=3, output_frames=6, blocks=0))
    rows = model.time_map.weight.argmax(dim=1).tolist()
    assert rows == [0, 1, 2, 2, 2, 2]


def test_untrained_simlpe_is_close_to_zero_velocity():
    model = SiMLPe(SiMLPeConfig(input_frames=10, output_frames=10, blocks=2))
    x = torch.randn(4, 10, 24, 3) * 0.1
    assert (model(x) - x[:, -1:]).abs().max() < 0.01  # metres


def test_models_take_another_joint_count():
    limbs = ((0, 1), (2, 3), (4,), (5, 6), (7, 8))
    for name, extra in (('gru', {}), ('simlpe', {}), ('zero_velocity', {}),
                        ('h_te', {'limb_joints': [list(j) for j in limbs]})):
        model = registry.build(name, {'input_frames': 10, 'output_frames': 25,
                                      'num_joints': 9, **extra})
        assert model(torch.randn(2, 10, 9, 3)).shape == (2, 25, 9, 3)


def test_h_te_limb_groups_must_partition_the_joints():
    with pytest.raises(AssertionError, match='exactly one limb'):
        limb_gather_index(((0, 1), (1, 2), (3,), (4,), (5,)), num_joints=6)
    default = limb_gather_index()
    assert default.shape[0] == 5 and int(default.max()) == 24  # padded with the zero slot


def window_set(windows):
    """Return a data.windows.WindowSet holding synthetic window pairs, one per recording."""
    frames = np.concatenate([windows.inputs, windows.targets], axis=1)  # (N, T, 24, 3)
    n, length = frames.shape[:2]
    return make_window_set(frames.reshape(n * length, 24, 3), np.arange(n) * length,
                           [length] * n, windows.labels, range(n), windows.inputs.shape[1],
                           windows.targets.shape[1], length)


@pytest.mark.parametrize('name,model_config', [
    ('gru', {'hidden_units': 8}), ('simlpe', {'blocks': 2})])
def test_baselines_train_with_the_trainer_and_round_trip_checkpoints(tmp_path, name,
                                                                     model_config):
    values = {'model': name, 'recipe': 'modern', 'optimizer': 'adam', 'lr': 3e-3,
              'weight_decay': 0.0, 'input_dropout_start': 0.0, 'input_dropout_end': 0.1,
              'model_config': {'input_frames': 20, 'output_frames': 60, **model_config},
              'synthetic_windows': 128, 'epochs': 3, 'batch_size': 32,
              'max_val_windows': 32, 'classifier_epochs': 0, 'num_threads': 1, 'seed': 0,
              'output': str(tmp_path / f'{name}.pt')}
    result = train.run(from_dict(train.TrainConfig, values), progress=False)
    assert result.best_val_mm < result.history[0]['val_mpjpe_mm'] + 1e-9
    loaded = checkpoint.load(tmp_path / f'{name}.pt')
    assert loaded.model_name == name and loaded.input_frames == 20
    windows = synthetic_windows(16, seed=5, input_frames=20, output_frames=60)
    x = torch.from_numpy(windows.inputs)
    assert torch.allclose(loaded.model(x), result.model.eval()(x), atol=1e-6)
    # Scored by the evaluator beside the baselines.
    config = evaluate.EvalConfig(horizons_ms=(80, 160), windows_per_action=0)
    scored = evaluate.run([tmp_path / f'{name}.pt'], config, windows=window_set(windows),
                          fps=60.0)
    assert set(scored['models']) == {'zero_velocity', 'constant_velocity', name}
