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
One definition of what the encoders share: `HeadConfig`, read from the flat files of before.

The fixtures under test/fixtures/checkpoints/ were written by the code before
`HeadConfig` existed (commit 9536be1): `h_te_cmu_outputs.npz` holds seeded inputs
and the outputs of the shipped `models/h_te_cmu.pt` of that day (with the
file's sha256); `pre_head_config_<model>.pt` are tiny untrained S-TE, C-TE and
H-TE with every head option away from its default, their outputs in
`pre_head_config_outputs.npz`.
"""

import dataclasses
import hashlib
from pathlib import Path

from motionte_ros.models import checkpoint, registry
from motionte_ros.models.base import HEAD_FIELDS, HeadConfig
import numpy as np
import pytest
import torch
import yaml

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / 'fixtures' / 'checkpoints'
SHIPPED = REPO / 'models' / 'h_te_cmu.pt'
ENCODERS = registry.TEMPORAL_ENCODERS
HEAD = {'residual': True, 'residual_gate': True, 'output_dct_coefficients': 5,
        'input_dropout': 0.2, 'init': 'xavier', 'input_scale': 4.0, 'activation': 'tanh',
        'relative_input': True, 'relative_anchor': True, 'anchor_scale': 2.0,
        'velocity_residual': True, 'velocity_damping_frames': 6.0, 'fallback_gate': True}
SIZES = {'s_te': {'hidden_units': (8,), 'bottleneck_units': 4, 'upper_units': 8},
         'c_te': {'filter_widths': (2, 3), 'filters_per_width': 2, 'hidden_units': 8,
                  'bottleneck_units': 4, 'upper_units': 8},
         'h_te': {'joint_units': 2, 'limb_units': 4, 'node_units': 4, 'body_units': 8,
                  'bottleneck_units': 4, 'upper_units': 8}}


def _flat_file_config(path: Path) -> dict:
    return torch.load(path, map_location='cpu', weights_only=True)['model_config']


def test_every_encoder_config_holds_the_head_once_and_repeats_none_of_it():
    assert set(HEAD_FIELDS) == set(HEAD)  # the test's options cover the whole head
    for name in ENCODERS:
        fields = {f.name: f for f in dataclasses.fields(registry.config_class(name))}
        assert fields['head'].type in (HeadConfig, 'HeadConfig')
        assert not set(fields) & set(HEAD_FIELDS), name


def _weights_sha256(path: Path) -> str:
    """Return the digest of a checkpoint's encoder weights (names and values, not extras)."""
    state = torch.load(path, map_location='cpu', weights_only=True)['state_dict']
    digest = hashlib.sha256()
    for name in sorted(state):
        digest.update(name.encode())
        digest.update(state[name].numpy().tobytes())
    return digest.hexdigest()


def test_todays_shipped_checkpoint_loads_into_the_head_with_identical_outputs():
    recorded = np.load(FIXTURES / 'h_te_cmu_outputs.npz')
    # The encoder's weights, not the file: 0.6.0 added the trajectory model to the file.
    if _weights_sha256(SHIPPED) != str(recorded['weights_sha256']):
        pytest.skip('models/h_te_cmu.pt holds other encoder weights than the fixture was '
                    'recorded from (a retrained model); the pre-HeadConfig fixtures below '
                    'still check loading')
    loaded = checkpoint.load(SHIPPED)
    flat = _flat_file_config(SHIPPED)
    assert 'head' not in flat and set(HEAD_FIELDS) <= set(flat)  # written before HeadConfig
    assert loaded.model.config.head == HeadConfig(**{k: flat[k] for k in HEAD_FIELDS})
    assert loaded.model.config.head.velocity_residual and loaded.model.input_scale == 10.0
    with torch.no_grad():
        forecast, feats = loaded.model.forward_with_features(
            torch.from_numpy(recorded['x']), dropout=False)
    assert torch.equal(forecast, torch.from_numpy(recorded['forecast']))
    assert torch.equal(feats['bottleneck'], torch.from_numpy(recorded['bottleneck']))
    assert registry.config_dict(loaded.model) == {
        **flat, 'limb_joints': tuple(flat['limb_joints'])}


@pytest.mark.parametrize('name', ENCODERS)
def test_a_checkpoint_written_before_the_head_config_loads_with_identical_outputs(name):
    path = FIXTURES / f'pre_head_config_{name}.pt'
    recorded = np.load(FIXTURES / 'pre_head_config_outputs.npz')
    flat = _flat_file_config(path)
    assert 'head' not in flat and all(flat[k] == v for k, v in HEAD.items()
                                      if k != 'init'), flat
    model = checkpoint.load(path).model
    assert model.config.head == HeadConfig(**{k: flat[k] for k in HEAD_FIELDS})
    with torch.no_grad():
        assert torch.equal(model(torch.from_numpy(recorded['x'])),
                           torch.from_numpy(recorded[name]))


@pytest.mark.parametrize('name', ENCODERS)
def test_config_dict_is_flat_and_round_trips_through_the_registry_and_a_file(name, tmp_path):
    model = registry.build(name, {'input_frames': 4, 'output_frames': 12, **SIZES[name],
                                  **HEAD}).eval()
    assert model.config.head == HeadConfig(**HEAD)
    values = registry.config_dict(model)
    assert 'head' not in values and {k: values[k] for k in HEAD} == HEAD
    assert registry.make_config(name, values) == model.config
    path = checkpoint.save(tmp_path / f'{name}.pt', model, fps=60.0)
    loaded = checkpoint.load(path)
    assert loaded.model.config == model.config
    assert _flat_file_config(path) == checkpoint.load(path).model_config
    x = 0.1 * torch.randn(2, 4, 24, 3, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        assert torch.equal(loaded.model(x), model(x))


def test_a_nested_head_reads_as_the_flat_keys_and_a_key_given_twice_is_refused():
    flat = registry.make_config('h_te', {**SIZES['h_te'], **HEAD})
    nested = registry.make_config('h_te', {**SIZES['h_te'], 'head': HEAD})
    as_object = registry.make_config('h_te', {**SIZES['h_te'], 'head': HeadConfig(**HEAD)})
    mixed = registry.make_config('h_te', {**SIZES['h_te'], 'residual': True,
                                          'head': {k: v for k, v in HEAD.items()
                                                   if k != 'residual'}})
    assert flat == nested == as_object == mixed
    assert registry.make_config('h_te').head == HeadConfig()
    with pytest.raises(ValueError, match=r"\['residual'\] given both flat and under head"):
        registry.make_config('h_te', {'residual': True, 'head': {'residual': False}})
    with pytest.raises(ValueError, match=r"unknown keys \['residul'\].*'velocity_residual'"):
        registry.make_config('h_te', {'residul': True})
    with pytest.raises(ValueError, match=r"head.*unknown keys \['joint_units'\]"):
        registry.make_config('h_te', {'head': {'joint_units': 3}})
    with pytest.raises(ValueError, match='velocity_residual needs residual'):
        registry.build('s_te', {'velocity_residual': True})


def test_the_training_configs_keep_flat_head_keys_and_build_them():
    for path in sorted((REPO / 'config').glob('train_*.yaml')):
        values = yaml.safe_load(path.read_text())
        if values['model'] not in ENCODERS:
            continue
        config = registry.make_config(values['model'], values.get('model_config', {}))
        for key, value in values.get('model_config', {}).items():
            if key in HEAD_FIELDS:
                assert getattr(config.head, key) == value, (path.name, key)
