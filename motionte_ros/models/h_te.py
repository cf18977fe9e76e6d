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
H-TE: the hierarchical temporal encoder of Bütepage et al. (2017).

The encoder follows the body's structure (skeleton.LIMBS):

    24 per-joint layers (each sees only its joint's 3 x T_in numbers)  'lower'
    -> 5 limb layers (trunk, left/right arm, left/right leg)           'limbs'
    -> 2 nodes: both arms, both legs                                   'arms_legs'
    -> the body layer, joining arms, legs and the trunk                'body'
    -> the linear bottleneck (100)                                     'bottleneck'
    -> upper (sigmoid) -> output, fully connected                      'upper'

The 24 per-joint layers run as one batched matmul over a (24, 3 T_in, units)
weight; limbs of different sizes are gathered into one zero-padded batch of
(5, 6 joints x units) so they too run as one operation.
"""

from dataclasses import dataclass
from typing import Dict, Sequence, Tuple

from motionte_ros.body import skeleton
from motionte_ros.models.base import GroupedLinear, HeadConfig, TemporalEncoder
import torch
from torch import nn

# Order of the limb groups; arms are limbs 1, 2 and legs limbs 3, 4.
_LIMB_ORDER = ('trunk', 'left_arm', 'right_arm', 'left_leg', 'right_leg')


@dataclass(frozen=True)
class HTEConfig:
    """Layer sizes of H-TE."""

    input_frames: int = 100              # Δt of the input window, frames at 60 Hz
    output_frames: int = 100             # frames predicted after the input window
    joint_units: int = 20                # units of each per-joint layer (24 of them)
    limb_units: int = 60                 # units of each limb layer (5 of them)
    node_units: int = 100                # units of the arms node and of the legs node
    body_units: int = 300                # units of the body layer
    bottleneck_units: int = 100          # the linear bottleneck (the representation)
    upper_units: int = 300               # last hidden layer before the output (sigmoid)
    head: HeadConfig = HeadConfig()      # input treatment and output head (models/base.py)
    # Another body (a benchmark's native joint set, e.g. benchmarks/cmu_benchmark.py):
    # its joint count and the joint indices of trunk, left arm, right arm, left leg,
    # right leg in that order.  () = the standard body's skeleton.LIMBS.
    num_joints: int = skeleton.NUM_JOINTS
    limb_joints: Tuple[Tuple[int, ...], ...] = ()


def limb_gather_index(limb_joints: Sequence[Sequence[int]] = (),
                      num_joints: int = skeleton.NUM_JOINTS) -> torch.Tensor:
    """Return (5, max limb size) joint indices per limb, padded with num_joints (a zero slot)."""
    limbs = ([list(j) for j in limb_joints] if limb_joints else
             [skeleton.LIMB_JOINT_INDICES[name] for name in _LIMB_ORDER])
    assert len(limbs) == len(_LIMB_ORDER), f'expected 5 limbs {_LIMB_ORDER}, got {len(limbs)}'
    flat = sorted(j for joints in limbs for j in joints)
    assert flat == list(range(num_joints)), \
        f'every one of the {num_joints} joints must be in exactly one limb, got {limbs}'
    width = max(len(joints) for joints in limbs)
    rows = [list(joints) + [num_joints] * (width - len(joints)) for joints in limbs]
    return torch.tensor(rows, dtype=torch.long)


class HTE(TemporalEncoder):
    """Per-joint, per-limb and body layers, then a fully connected decoder."""

    def __init__(self, config: HTEConfig):
        super().__init__(config.input_frames, config.output_frames, config.bottleneck_units,
                         config.upper_units, config.head, config.num_joints)
        assert sorted(_LIMB_ORDER) == sorted(skeleton.LIMB_NAMES), \
            f'H-TE expects limbs {_LIMB_ORDER}, skeleton has {skeleton.LIMB_NAMES}'
        self.config = config
        num_joints = config.num_joints
        self.register_buffer('limb_index', limb_gather_index(config.limb_joints, num_joints),
                             persistent=False)
        limb_width = self.limb_index.shape[1]
        self.joints = GroupedLinear(num_joints, config.input_frames * 3, config.joint_units)
        self.limbs = GroupedLinear(len(_LIMB_ORDER), limb_width * config.joint_units,
                                   config.limb_units)
        self.nodes = GroupedLinear(2, 2 * config.limb_units, config.node_units)
        self.body = nn.Linear(config.limb_units + 2 * config.node_units, config.body_units)
        self.bottleneck = nn.Linear(config.body_units, config.bottleneck_units)
        self.init_weights()

    def encode(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Encode (B, T_in, 24, 3) up the body's hierarchy into the bottleneck."""
        b = x.shape[0]
        per_joint = x.permute(0, 2, 1, 3).reshape(b, self.num_joints, -1)  # (B, J, T*3)
        joints = self.act(self.joints(per_joint))  # (B, J, U)
        padded = torch.cat([joints, joints.new_zeros(b, 1, joints.shape[2])], dim=1)
        grouped = padded[:, self.limb_index].reshape(b, self.limb_index.shape[0], -1)
        limbs = self.act(self.limbs(grouped))  # (B, 5, L)
        nodes = self.act(self.nodes(limbs[:, 1:].reshape(b, 2, -1)))  # (B, 2, N)
        body = self.act(self.body(torch.cat([limbs[:, 0], nodes.flatten(1)], dim=1)))
        return {'lower': joints.flatten(1), 'limbs': limbs.flatten(1),
                'arms_legs': nodes.flatten(1), 'body': body,
                'bottleneck': self.bottleneck(body)}
