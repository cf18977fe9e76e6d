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

"""Temporal encoders, baselines, classifier and MC dropout: shapes, structure, values."""

from motionte_ros.body import skeleton
from motionte_ros.models import dct
from motionte_ros.models import registry
from motionte_ros.models.base import drop_joints, init_weight_
from motionte_ros.models.classifier import ActionClassifier, ClassifierConfig
from motionte_ros.models.h_te import HTE, HTEConfig, limb_gather_index
from motionte_ros.models.uncertainty import mc_dropout_predict
import pytest
import torch

torch.set_num_threads(1)

SMALL = {
    's_te': {'input_frames': 10, 'output_frames': 6, 'hidden_units': (16,),
             'bottleneck_units': 5, 'upper_units': 12},
    'c_te': {'input_frames': 10, 'output_frames': 6, 'filter_widths': (3, 5),
             'filters_per_width': 2, 'hidden_units': 16, 'bottleneck_units': 5,
             'upper_units': 12},
    'h_te': {'input_frames': 10, 'output_frames': 6, 'joint_units': 3, 'limb_units': 4,
             'node_units': 5, 'body_units': 8, 'bottleneck_units': 5, 'upper_units': 12},
}


def _x(batch=3, frames=10, seed=0):
    return 0.1 * torch.randn(batch, frames, skeleton.NUM_JOINTS, 3,
                             generator=torch.Generator().manual_seed(seed))


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_encoder_shapes_and_features(name):
    model = registry.build(name, SMALL[name]).eval()
    out = model(_x())
    assert out.shape == (3, 6, skeleton.NUM_JOINTS, 3)
    feats = model.features(_x())
    assert {'lower', 'bottleneck', 'upper'} <= set(feats)
    assert feats['bottleneck'].shape == (3, 5) and feats['upper'].shape == (3, 12)
    assert all(f.dim() == 2 and f.shape[0] == 3 for f in feats.values())


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_default_sizes_follow_the_paper(name):
    model = registry.build(name).eval()
    feats = model.features(_x(2, 100))
    assert feats['bottleneck'].shape == (2, 100) and feats['upper'].shape == (2, 300)
    assert model(_x(2, 100)).shape == (2, 100, skeleton.NUM_JOINTS, 3)


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_wrong_input_shape_raises(name):
    model = registry.build(name, SMALL[name])
    with pytest.raises(ValueError, match='expected input'):
        model(torch.zeros(2, 9, skeleton.NUM_JOINTS, 3))
    with pytest.raises(ValueError, match='expected input'):
        model(torch.zeros(2, 10, 23, 3))


def test_unknown_model_or_key_raises():
    with pytest.raises(ValueError, match='unknown model'):
        registry.build('x_te')
    with pytest.raises(ValueError, match='unknown keys'):
        registry.build('h_te', {'joint_unit': 3})


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_residual_variant_predicts_offsets_from_the_last_pose(name):
    model = registry.build(name, {**SMALL[name], 'residual': True}).eval()
    with torch.no_grad():
        for p in model.output.parameters():
            p.zero_()
    x = _x()
    # With a zero output layer the prediction is the last observed pose.
    assert torch.equal(model(x), x[:, -1:].expand(-1, 6, -1, -1))


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_velocity_residual_starts_as_damped_constant_velocity(name):
    model = registry.build(name, {**SMALL[name], 'residual': True, 'velocity_residual': True,
                                  'velocity_damping_frames': 4.0}).eval()
    with torch.no_grad():
        for p in model.output.parameters():
            p.zero_()
    x = _x()
    t = torch.arange(1, 7, dtype=torch.float32).view(1, -1, 1, 1)
    gain = 4.0 * (1.0 - torch.exp(-t / 4.0))  # steps of 0.88, 0.79, ... frames: damped
    expected = x[:, -1:] + gain * (x[:, -1:] - x[:, -2:-1])
    torch.testing.assert_close(model(x), expected)
    # With the gains learnt to 0 it is zero velocity; they are trained.
    model(x).sum().backward()
    assert model.velocity_gain.grad.abs().sum() > 0
    with torch.no_grad():
        model.velocity_gain.zero_()
    assert torch.equal(model(x), x[:, -1:].expand(-1, 6, -1, -1))
    with pytest.raises(ValueError, match='velocity_residual needs residual'):
        registry.build(name, {**SMALL[name], 'velocity_residual': True})


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_fallback_gate_trusts_the_forecast_or_falls_back_to_the_last_pose(name):
    torch.manual_seed(0)
    plain = registry.build(name, {**SMALL[name], 'residual': True}).eval()
    gated = registry.build(name, {**SMALL[name], 'residual': True,
                                  'fallback_gate': True}).eval()
    plain.load_state_dict({k: v for k, v in gated.state_dict().items()
                           if not k.startswith('fallback.')})
    x = _x()
    last = x[:, -1:]
    trust = torch.sigmoid(torch.tensor(4.0))  # the start: the same weight everywhere
    torch.testing.assert_close(gated(x), last + trust * (plain(x) - last))
    with torch.no_grad():
        gated.fallback.bias.fill_(-100.0)  # unsure everywhere: the last pose
    torch.testing.assert_close(gated(x), last.expand(-1, 6, -1, -1))
    with torch.no_grad():
        gated.fallback.bias.fill_(4.0)
    gated(x).sum().backward()
    assert gated.fallback.weight.grad.abs().sum() > 0


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_residual_gate_starts_as_the_residual_and_learns_each_outputs_weight(name):
    torch.manual_seed(0)
    plain = registry.build(name, {**SMALL[name], 'residual': True}).eval()
    gated = registry.build(name, {**SMALL[name], 'residual': True,
                                  'residual_gate': True}).eval()
    state = {k: v for k, v in gated.state_dict().items() if k != 'residual_gate'}
    plain.load_state_dict(state)
    x = _x()
    torch.testing.assert_close(gated(x), plain(x))  # the gate starts at 1
    with torch.no_grad():
        for p in gated.output.parameters():
            p.zero_()
        gated.residual_gate[3:] = 0.0  # frames 4.. fall back to the mean pose (0)
    out = gated(x)
    assert torch.equal(out[:, :3], x[:, -1:].expand(-1, 3, -1, -1))
    assert torch.equal(out[:, 3:], torch.zeros_like(out[:, 3:]))
    gated(x).sum().backward()
    assert gated.residual_gate.grad is not None and gated.residual_gate.grad.abs().sum() > 0
    with pytest.raises(ValueError, match='residual_gate needs residual'):
        registry.build(name, {**SMALL[name], 'residual_gate': True})


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_dct_output_head_predicts_only_the_lowest_frequencies(name):
    k = 3
    model = registry.build(name, {**SMALL[name], 'residual': True,
                                  'output_dct_coefficients': k}).eval()
    assert model.output.out_features == k * skeleton.NUM_JOINTS * 3  # not 6 frames' worth
    x = _x()
    offsets = model(x) - x[:, -1:]  # (B, 6, J, 3)
    coefficients = dct.dct(offsets.double(), dim=1)
    assert coefficients[:, k:].abs().max() < 1e-6  # nothing above the K lowest
    assert coefficients[:, :k].abs().max() > 1e-3
    # The coefficients the output layer emits are those of the forecast, in order.
    with torch.no_grad():
        emitted = model.output(model.features(x)['upper']).view(3, k, -1) / model.input_scale
    torch.testing.assert_close(coefficients[:, :k].reshape(3, k, -1).float(), emitted)
    with pytest.raises(ValueError, match='output_dct_coefficients must lie in 0..6'):
        registry.build(name, {**SMALL[name], 'output_dct_coefficients': 7})


def test_h_te_batched_joint_layer_equals_24_linear_layers():
    model = HTE(HTEConfig(**SMALL['h_te'])).eval()
    x = _x()
    per_joint = x.permute(0, 2, 1, 3).reshape(3, skeleton.NUM_JOINTS, -1)  # (B, J, T*3)
    reference = []
    for j in range(skeleton.NUM_JOINTS):
        linear = torch.nn.Linear(30, 3)
        with torch.no_grad():
            linear.weight.copy_(model.joints.weight[j].T)
            linear.bias.copy_(model.joints.bias[j])
        reference.append(torch.sigmoid(linear(per_joint[:, j])))
    expected = torch.stack(reference, dim=1).flatten(1)  # (B, J * U)
    torch.testing.assert_close(model.features(x)['lower'], expected)


def test_h_te_joint_layer_sees_only_its_joint():
    model = HTE(HTEConfig(**SMALL['h_te'])).eval()
    x = _x()
    j = skeleton.JOINT_INDEX['left_elbow']
    moved = x.clone()
    moved[:, :, j] += 0.5
    before = model.features(x)['lower'].view(3, skeleton.NUM_JOINTS, -1)
    after = model.features(moved)['lower'].view(3, skeleton.NUM_JOINTS, -1)
    others = [k for k in range(skeleton.NUM_JOINTS) if k != j]
    assert torch.equal(before[:, others], after[:, others])
    assert not torch.allclose(before[:, j], after[:, j])
    # The limb layer of the trunk does not see the arm either.
    limbs_before = model.features(x)['limbs'].view(3, 5, -1)
    limbs_after = model.features(moved)['limbs'].view(3, 5, -1)
    assert torch.equal(limbs_before[:, 0], limbs_after[:, 0])
    assert not torch.allclose(limbs_before[:, 1], limbs_after[:, 1])  # left arm


def test_limb_gather_index_covers_every_joint_once():
    index = limb_gather_index()
    assert index.shape == (5, 6)
    real = index[index < skeleton.NUM_JOINTS].tolist()
    assert sorted(real) == list(range(skeleton.NUM_JOINTS))
    assert index[0, :6].tolist() == list(skeleton.LIMB_JOINT_INDICES['trunk'])
    assert index[3].tolist() == list(skeleton.LIMB_JOINT_INDICES['left_leg']) + [24, 24]


def test_sparse_gaussian_init_has_at_most_15_inputs_per_unit():
    weight = torch.empty(2, 7, 40)
    bias = torch.ones(2, 7)
    init_weight_(weight, bias, 'sparse_gaussian', torch.Generator().manual_seed(0))
    assert ((weight != 0).sum(dim=-1) == 15).all()
    assert torch.equal(bias, torch.zeros(2, 7))
    with pytest.raises(ValueError, match='unknown init'):
        init_weight_(weight, bias, 'zeros', torch.Generator())


def test_init_is_applied_to_conv_and_grouped_layers():
    model = registry.build('c_te', {**SMALL['c_te'], 'init': 'sparse_gaussian'})
    conv = model.convs[1].weight  # (2, 72, 5): 360 inputs per filter
    assert ((conv.reshape(2, -1) != 0).sum(dim=1) == 15).all()
    h = registry.build('h_te', {**SMALL['h_te'], 'init': 'sparse_gaussian'})
    assert ((h.joints.weight != 0).sum(dim=1) == 15).all()  # (24, in, out): per output unit


def test_drop_joints_drops_whole_joints_and_rescales():
    torch.manual_seed(0)
    x = torch.ones(50, 10, skeleton.NUM_JOINTS, 3)
    y = drop_joints(x, 0.25)
    kept = y[y != 0]
    torch.testing.assert_close(kept, torch.full_like(kept, 1.0 / 0.75))
    # A joint in a frame is dropped with all three coordinates.
    assert torch.equal(y.amin(dim=-1), y.amax(dim=-1))
    assert abs(float((y == 0).float().mean()) - 0.25) < 0.02
    assert drop_joints(x, 0.0) is x


def test_zero_velocity_repeats_the_last_frame():
    model = registry.build('zero_velocity', {'input_frames': 10, 'output_frames': 6})
    x = _x()
    out = model(x)
    assert out.shape == (3, 6, skeleton.NUM_JOINTS, 3)
    assert torch.equal(out, x[:, -1:].expand(-1, 6, -1, -1))


def test_baselines_are_exact_on_their_motion():
    t = torch.arange(16, dtype=torch.float64).view(1, 16, 1, 1)
    start = torch.randn(2, 1, skeleton.NUM_JOINTS, 3, dtype=torch.float64)
    velocity = torch.randn(2, 1, skeleton.NUM_JOINTS, 3, dtype=torch.float64)
    moving = start + t * velocity  # (2, 16, J, 3) constant velocity
    cv = registry.build('constant_velocity', {'input_frames': 10, 'output_frames': 6})
    torch.testing.assert_close(cv(moving[:, :10]), moving[:, 10:], rtol=0, atol=1e-12)
    still = start.expand(-1, 16, -1, -1)
    zv = registry.build('zero_velocity', {'input_frames': 10, 'output_frames': 6})
    assert torch.equal(zv(still[:, :10]), still[:, 10:])


def test_classifier_outputs_probabilities():
    clf = ActionClassifier(ClassifierConfig(input_units=5, num_classes=4))
    assert [m.out_features for m in clf.net if isinstance(m, torch.nn.Linear)] == [50, 20, 4]
    p = clf.probabilities(torch.randn(3, 5))
    assert p.shape == (3, 4)
    torch.testing.assert_close(p.sum(dim=1), torch.ones(3))
    with pytest.raises(ValueError, match='expected features'):
        clf(torch.randn(3, 6))


def test_mc_dropout_mean_and_spread():
    torch.manual_seed(0)
    model = registry.build('h_te', {**SMALL['h_te'], 'input_dropout': 0.3}).eval()
    x = _x(2)
    mean, spread = mc_dropout_predict(model, x, num_samples=16)
    assert mean.shape == (2, 6, skeleton.NUM_JOINTS, 3)
    assert spread.shape == (2, 6, skeleton.NUM_JOINTS)
    assert (spread > 0).all()
    assert not model.training  # left in eval mode
    # A model without input dropout has no spread to sample.
    model.input_dropout = 0.0
    with pytest.raises(ValueError, match='input dropout'):
        mc_dropout_predict(model, x, num_samples=4)


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_relative_input_makes_the_residual_model_shift_with_the_pose(name):
    model = registry.build(name, {**SMALL[name], 'residual': True,
                                  'relative_input': True}).eval()
    x = _x()
    shift = torch.tensor([0.2, -0.1, 0.05])
    # The encoder sees only motion relative to the last pose: a constant shift
    # of the whole window shifts the prediction by the same amount.
    torch.testing.assert_close(model(x + shift), model(x) + shift)
    absolute = registry.build(name, {**SMALL[name], 'residual': True}).eval()
    assert not torch.allclose(absolute(x + shift), absolute(x) + shift)


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_relative_anchor_gives_the_encoder_the_pose_and_the_motion(name):
    torch.manual_seed(0)
    model = registry.build(name, {**SMALL[name], 'residual': True, 'relative_input': True,
                                  'relative_anchor': True}).eval()
    x = _x()
    shift = torch.tensor([0.2, -0.1, 0.05])
    # The encoder sees where the body is (unlike relative_input alone) ...
    assert not torch.allclose(model.features(x + shift)['bottleneck'],
                              model.features(x)['bottleneck'])
    # ... and the motion relative to it: its input is the window minus its last
    # pose with that pose in the last frame, i.e. the same as an absolute model
    # fed that window.
    plain = registry.build(name, {**SMALL[name], 'residual': True}).eval()
    plain.load_state_dict(model.state_dict())
    last = x[:, -1:]
    relative = torch.cat([(x - last)[:, :-1], last], dim=1)
    torch.testing.assert_close(model.features(x)['bottleneck'],
                               plain.features(relative)['bottleneck'])
    with pytest.raises(ValueError, match='needs relative_input'):
        registry.build(name, {**SMALL[name], 'relative_anchor': True})


@pytest.mark.parametrize('name', registry.TEMPORAL_ENCODERS)
def test_anchor_scale_sets_the_anchored_poses_own_units(name):
    torch.manual_seed(0)
    relative = {**SMALL[name], 'residual': True, 'relative_input': True, 'input_scale': 10.0}
    model = registry.build(name, {**relative, 'relative_anchor': True,
                                  'anchor_scale': 2.0}).eval()
    x = _x()
    # An absolute model with the same weights fed the relative window whose last
    # frame is the pose at 2 / 10 of its size sees what the model sees.
    plain = registry.build(name, {**SMALL[name], 'residual': True,
                                  'input_scale': 10.0}).eval()
    plain.load_state_dict(model.state_dict())
    last = x[:, -1:]
    window = torch.cat([(x - last)[:, :-1], 0.2 * last], dim=1)
    torch.testing.assert_close(model.features(x)['bottleneck'],
                               plain.features(window)['bottleneck'])
    with pytest.raises(ValueError, match='anchor_scale needs relative_anchor'):
        registry.build(name, {**relative, 'anchor_scale': 2.0})


def test_unknown_activation_raises():
    with pytest.raises(ValueError, match='unknown activation'):
        registry.build('s_te', {**SMALL['s_te'], 'activation': 'relu6'})
