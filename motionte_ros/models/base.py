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
What every temporal encoder shares: shape checks, input dropout, decoder, residual.

A temporal encoder maps the last window of normalised poses (B, T_in, 24, 3)
to the next window (B, T_out, 24, 3).  Poses are metres, Z up, root removed
per frame and the trial's mean pose subtracted.  Each model builds its own
encoder (`encode`) up to the 100-unit bottleneck; the decoder
bottleneck -> upper (sigmoid) -> output (linear) is the same for all.

Named options beyond the paper (all off by default): `residual` adds the
last observed pose to the decoder's output, so the network predicts
offsets; `residual_gate` learns the weight of that pose in each output
number (T_out x J x 3, from 1), so far horizons can fall back towards the
trial's mean pose (0 in normalised coordinates); `output_dct_coefficients`
K > 0 makes the output layer predict the K lowest DCT coefficients over
time of each output coordinate (motionte_ros.models.dct), expanded to T_out frames
by the inverse DCT: the forecast is smooth and the output layer, most of
the weights, is K / T_out its size; `relative_input` feeds the encoder the
window minus its last pose, and `relative_anchor` with it puts the last pose
itself in that window's last frame (all zeros otherwise), so the encoder
sees the motion relative to the pose and the pose (`anchor_scale`: that
pose's own network units per metre, since it is far larger than the motion
of a few frames); `input_scale` sets network units per metre;
`activation` 'tanh' replaces the paper's sigmoid; `init` 'xavier' replaces
the sparse Gaussian one.  `velocity_residual` (with `residual`) adds a
learnt, damped constant-velocity extrapolation of the last two observed
frames to the residual: output frame t gets gain[t, j] times the last
frame-to-frame motion of joint j, the gains starting at tau (1 - exp(-t / tau))
frames (`velocity_damping_frames` tau), so the network predicts corrections to
a motion that first continues and then stops; a gain learnt to 0 is the last
pose (zero velocity).  `fallback_gate` learns from the bottleneck, per window
and output frame, how far to trust the forecast: out = last + a (forecast -
last), a = sigmoid(.) in (0, 1) starting near 1, so an unsure model falls back
towards the last pose.

Input dropout: the paper trains with "increasing input dropout".  We read it
as one dropout probability on the input coordinates that the trainer raises
linearly over the epochs, from `input_dropout_start` to `input_dropout_end`
(0.1 -> 0.3); a dropped unit is one joint in one frame (`drop_joints`).
At inference dropout is off; Monte-Carlo dropout
(models/uncertainty.py) switches it on at the final probability.
"""

import dataclasses
from dataclasses import dataclass
import math
from typing import Any, Dict, Mapping, Tuple

from motionte_ros.body import skeleton
from motionte_ros.models import dct
import torch
from torch import nn

NUM_COORDS = skeleton.NUM_JOINTS * 3  # 72 numbers per frame
# Hidden-layer nonlinearities: 'sigmoid' is the paper's; 'tanh' is a named modern option.
ACTIVATIONS = {'sigmoid': torch.sigmoid, 'tanh': torch.tanh}


@dataclass(frozen=True)
class HeadConfig:
    """What every temporal encoder shares: its input's treatment and its output head."""

    residual: bool = False               # True: predict offsets from the last input frame
    residual_gate: bool = False          # with residual: learn each output's weight on it
    output_dct_coefficients: int = 0     # > 0: output the K lowest DCT coefficients over time
    input_dropout: float = 0.3           # dropout on the input (trainer schedules it)
    init: str = 'sparse_gaussian'        # 'sparse_gaussian' (paper) or 'xavier'
    input_scale: float = 1.0             # network units per metre, of inputs and outputs
    activation: str = 'sigmoid'          # hidden layers: 'sigmoid' (paper) or 'tanh'
    relative_input: bool = False         # encoder sees the window minus its last pose
    relative_anchor: bool = False        # with relative_input: last frame = the pose
    anchor_scale: float = 0.0            # network units per metre of that pose; 0 = input_scale
    velocity_residual: bool = False      # with residual: + learnt damped constant velocity
    velocity_damping_frames: float = 10.0  # its gains start at tau (1 - exp(-t / tau))
    fallback_gate: bool = False          # with residual: learnt trust, else the last pose


# The head's keys: files (YAML model_config, checkpoints) hold them flat, beside the encoder's.
HEAD_FIELDS: Tuple[str, ...] = tuple(f.name for f in dataclasses.fields(HeadConfig))


def nest_head(values: Mapping[str, Any], where: str = '') -> Dict[str, Any]:
    """
    Return an encoder config dict with its flat head keys gathered under 'head'.

    Files hold the head's keys flat (every checkpoint written before HeadConfig
    existed does); a 'head' mapping or HeadConfig may be given as well, but
    not a key both ways.
    """
    out = {k: v for k, v in values.items() if k not in HEAD_FIELDS}
    flat = {k: v for k, v in values.items() if k in HEAD_FIELDS}
    given = out.pop('head', None)
    if isinstance(given, HeadConfig):
        given = dataclasses.asdict(given)
    if given is not None and not isinstance(given, Mapping):
        raise ValueError(f'{where or "model"}.head: expected a mapping, got {given!r}')
    both = sorted(set(flat) & set(given or {}))
    if both:
        raise ValueError(f'{where or "model"}: {both} given both flat and under head; '
                         'give each once')
    if flat or given is not None:
        out['head'] = {**(given or {}), **flat}
    return out


def flatten_head(values: Mapping[str, Any]) -> Dict[str, Any]:
    """Return a config dict with its 'head' entries flat beside the encoder's, as files hold."""
    out = {}
    for key, value in values.items():  # the head's keys where 'head' stood
        if key != 'head':
            out[key] = value
        elif value is not None:
            out.update(dataclasses.asdict(value) if isinstance(value, HeadConfig) else value)
    return out


def init_weight_(weight: torch.Tensor, bias: torch.Tensor, scheme: str,
                 generator: torch.Generator) -> None:
    """
    Initialise a weight laid out (G, out, in) and its bias in place.

    'sparse_gaussian': the paper's sparse initialisation (Martens 2010): each
    output unit gets at most 15 non-zero incoming weights drawn from N(0, 1),
    biases zero.  'xavier': Glorot-uniform weights, zero biases (modern recipe).
    """
    assert weight.dim() == 3, f'expected a (G, out, in) weight, got {tuple(weight.shape)}'
    if weight.is_meta:  # a shape-only build (checkpoint.load's check): nothing to draw
        return
    fan_out, fan_in = weight.shape[1:]
    with torch.no_grad():
        if scheme == 'sparse_gaussian':
            k = min(15, fan_in)
            idx = torch.rand(weight.shape, generator=generator).topk(k, dim=-1).indices
            values = torch.randn(idx.shape, generator=generator)
            weight.copy_(torch.zeros_like(weight).scatter(-1, idx, values))
        elif scheme == 'xavier':
            bound = math.sqrt(6.0 / (fan_in + fan_out))
            weight.copy_(torch.empty(weight.shape).uniform_(-bound, bound,
                                                            generator=generator))
        else:
            raise ValueError(f"unknown init {scheme!r}; expected 'sparse_gaussian' or 'xavier'")
        bias.zero_()


def drop_joints(x: torch.Tensor, p: float) -> torch.Tensor:
    """
    Drop whole joints of single frames of (B, T, J, 3) with probability `p`.

    All three coordinates of a joint in a frame go together (a missing
    marker), and the kept ones are scaled by 1 / (1 - p) as in inverted
    dropout.  One random number per joint and frame is also 3x cheaper
    than per-coordinate dropout, which dominated a CPU training step.
    """
    if not (0.0 <= p < 1.0):
        raise ValueError(f'dropout probability must lie in [0, 1), got {p}')
    if p == 0.0:
        return x
    keep = torch.rand(x.shape[:-1] + (1,), device=x.device) >= p  # (B, T, J, 1)
    return x * keep.to(x.dtype) * (1.0 / (1.0 - p))


class GroupedLinear(nn.Module):
    """G independent linear maps applied as one batched einsum: (B, G, in) -> (B, G, out)."""

    def __init__(self, groups: int, in_features: int, out_features: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(groups, in_features, out_features))
        self.bias = nn.Parameter(torch.zeros(groups, out_features))
        bound = 1.0 / math.sqrt(in_features)
        nn.init.uniform_(self.weight, -bound, bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Apply group g's map to x[:, g]."""
        assert x.dim() == 3 and x.shape[1:] == self.weight.shape[:2], \
            f'expected (B, {self.weight.shape[0]}, {self.weight.shape[1]}), got {tuple(x.shape)}'
        return torch.baddbmm(self.bias.unsqueeze(1), x.transpose(0, 1),
                             self.weight).transpose(0, 1)  # (B, G, out)


class TemporalEncoder(nn.Module):
    """Base class: input checks, input dropout, shared decoder and optional residual."""

    def __init__(self, input_frames: int, output_frames: int, bottleneck_units: int,
                 upper_units: int, head: HeadConfig,
                 num_joints: int = skeleton.NUM_JOINTS):
        super().__init__()
        if not isinstance(head, HeadConfig):
            raise TypeError(f'head must be a HeadConfig, got {type(head).__name__}')
        self.head = head
        # Joints per frame: the standard body's 24, or a benchmark's native joint set.
        self.num_joints = num_joints
        if not (input_frames > 0 and output_frames > 0):
            raise ValueError('frame counts must be positive')
        self.input_frames = input_frames
        self.output_frames = output_frames
        self.residual = head.residual
        self.input_dropout = head.input_dropout  # set by the trainer's schedule
        if not (head.input_scale > 0):
            raise ValueError(f'input scale must be positive, got {head.input_scale}')
        self.input_scale = head.input_scale  # network units per metre, of inputs and outputs
        if head.activation not in ACTIVATIONS:
            raise ValueError(f'unknown activation {head.activation!r}; expected one of '
                             f'{sorted(ACTIVATIONS)}')
        self.act = ACTIVATIONS[head.activation]  # every hidden layer but the bottleneck
        self.relative_input = head.relative_input
        if not (head.relative_input or not head.relative_anchor):
            raise ValueError('relative_anchor needs relative_input')
        self.relative_anchor = head.relative_anchor
        if not (head.anchor_scale >= 0 and (head.relative_anchor or not head.anchor_scale)):
            raise ValueError('anchor_scale needs relative_anchor and must be >= 0')
        # The anchored pose's weight before input_scale: its own units per metre.
        self.anchor_weight = head.anchor_scale / head.input_scale if head.anchor_scale else 1.0
        self.upper = nn.Linear(bottleneck_units, upper_units)
        # Numbers over time per output coordinate: frames, or the lowest DCT coefficients.
        if not (0 <= head.output_dct_coefficients <= output_frames):
            raise ValueError(f'output_dct_coefficients must lie in 0..{output_frames}, '
                             f'got {head.output_dct_coefficients}')
        self.output_steps = head.output_dct_coefficients or output_frames
        self.output = nn.Linear(upper_units, self.output_steps * num_joints * 3)
        # (T_out, K) inverse DCT of the lowest K coefficients; None = frames directly.
        k = head.output_dct_coefficients
        self.register_buffer('output_basis', dct.dct_matrix(output_frames).T[:, :k].contiguous()
                             if k else None, persistent=False)
        # Weight of the last observed pose in each output number, learnt from 1.
        if not (head.residual or not head.residual_gate):
            raise ValueError('residual_gate needs residual')
        self.residual_gate = (nn.Parameter(torch.ones(output_frames, num_joints, 3))
                              if head.residual_gate else None)
        # Gain of the last frame-to-frame motion in each output frame and joint, learnt
        # from a constant velocity damped over velocity_damping_frames.
        if head.velocity_residual and not head.residual:
            raise ValueError('velocity_residual needs residual')
        if not head.velocity_damping_frames > 0:
            raise ValueError('velocity_damping_frames must be positive')
        if head.velocity_residual and input_frames < 2:
            raise ValueError('velocity_residual needs at least 2 input frames')
        steps = torch.arange(1, output_frames + 1, dtype=torch.float32, device='cpu')
        tau = head.velocity_damping_frames
        self.velocity_gain = (nn.Parameter(
            (tau * (1.0 - torch.exp(-steps / tau))).view(-1, 1, 1).repeat(1, num_joints, 1))
            if head.velocity_residual else None)
        # Per window and output frame: how far the forecast departs from the last pose.
        if head.fallback_gate and not head.residual:
            raise ValueError('fallback_gate needs residual')
        self.fallback = nn.Linear(bottleneck_units, output_frames) if head.fallback_gate else None

    def encode(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Return hidden features (each (B, D)) including 'lower' and 'bottleneck'."""
        raise NotImplementedError

    def init_weights(self, scheme: str = '', seed: int = 0) -> None:
        """Initialise every weight with `scheme` ('sparse_gaussian', 'xavier'; '' = head.init)."""
        scheme = scheme or self.head.init
        generator = torch.Generator().manual_seed(seed)
        for module in self.modules():
            if module is self.fallback:
                continue
            if isinstance(module, (nn.Linear, nn.Conv1d)):  # (out, in[, width])
                w = module.weight.data.reshape(1, module.weight.shape[0], -1)
                init_weight_(w, module.bias.data, scheme, generator)
                module.weight.data.copy_(w.reshape(module.weight.shape))
            elif isinstance(module, GroupedLinear):  # (G, in, out)
                w = module.weight.data.transpose(1, 2).contiguous()
                init_weight_(w, module.bias.data, scheme, generator)
                module.weight.data.copy_(w.transpose(1, 2))
        if self.fallback is not None:  # starts trusting the forecast: sigmoid(4) = 0.98
            with torch.no_grad():
                self.fallback.weight.zero_()
                self.fallback.bias.fill_(4.0)

    def check_input(self, x: torch.Tensor) -> None:
        """Raise if `x` is not (B, input_frames, num_joints, 3) floating point."""
        expected = (self.input_frames, self.num_joints, 3)
        if not (x.dim() == 4 and tuple(x.shape[1:]) == expected):
            raise ValueError(f'expected input (B, {expected[0]}, {expected[1]}, 3), got '
                             f'{tuple(x.shape)}')
        if not x.is_floating_point():
            raise ValueError(f'expected a floating point input, got {x.dtype}')

    def forward_with_features(self, x: torch.Tensor, dropout: bool = None
                              ) -> Tuple[torch.Tensor, Dict[str, torch.Tensor]]:
        """Return the next window (B, T_out, 24, 3) and the hidden features."""
        self.check_input(x)
        active = self.training if dropout is None else dropout
        last = x[:, -1:]  # (B, 1, J, 3)
        # Residual variant: the decoder predicts offsets from the last pose;
        # with relative_input the encoder sees the window relative to that pose.
        x_in = (x - last) if self.relative_input else x
        if self.relative_anchor:  # the last frame's row (zeros) carries the pose itself
            x_in = torch.cat([x_in[:, :-1], last * self.anchor_weight], dim=1)
        x_in = drop_joints(x_in, self.input_dropout) if active else x_in
        feats = self.encode(x_in * self.input_scale)
        feats['upper'] = self.act(self.upper(feats['bottleneck']))
        out = self.output(feats['upper']).view(x.shape[0], self.output_steps, -1)
        if self.output_basis is not None:
            out = torch.matmul(self.output_basis, out)  # (B, T_out, J * 3) from coefficients
        out = out.view(x.shape[0], self.output_frames, self.num_joints, 3) * (
            1.0 / self.input_scale)  # (B, T_out, J, 3)
        if self.residual_gate is not None:
            out = out + self.residual_gate * last
        elif self.residual:
            out = out + last
        if self.velocity_gain is not None:
            out = out + self.velocity_gain * (last - x[:, -2:-1])  # (T_out, J, 1) x (B, 1, J, 3)
        if self.fallback is not None:
            trust = torch.sigmoid(self.fallback(feats['bottleneck']))  # (B, T_out)
            out = last + trust[:, :, None, None] * (out - last)
        return out, feats

    def forward(self, x: torch.Tensor, dropout: bool = None) -> torch.Tensor:
        """Map the last window (B, T_in, 24, 3) to the next one (B, T_out, 24, 3)."""
        return self.forward_with_features(x, dropout)[0]

    def features(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Return the hidden layers, each (B, D): at least 'lower', 'bottleneck', 'upper'."""
        return self.forward_with_features(x, dropout=False)[1]
