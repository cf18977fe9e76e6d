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

"""A filmstrip of a clip on the standard skeleton: side and front views of a few frames."""

from typing import Optional

from matplotlib.figure import Figure
from motionte_ros.body import skeleton
import numpy as np

LIMB_COLOURS = {'trunk': 'black', 'left_arm': 'tab:blue', 'right_arm': 'tab:red',
                'left_leg': 'tab:cyan', 'right_leg': 'tab:orange'}


def draw_filmstrip(positions_m: np.ndarray, fps: float, num_panels: int = 8,
                   title: str = '', path: Optional[str] = None) -> Figure:
    """
    Draw `num_panels` evenly spaced frames of (F, 24, 3) poses, side (X-Z) over front (Y-Z).

    Each pose is shifted so its pelvis is above the origin (height kept).
    Saves a PNG to `path` when given; returns the figure (Agg, no display).
    """
    positions_m = np.asarray(positions_m, dtype=np.float64)
    if not (positions_m.ndim == 3 and positions_m.shape[1:] == (skeleton.NUM_JOINTS, 3)):
        raise ValueError(f'expected (F, {skeleton.NUM_JOINTS}, 3) positions, got '
                         f'{positions_m.shape}')
    if not (fps > 0 and num_panels > 0):
        raise ValueError(f'bad fps {fps} or panel count {num_panels}')
    num_frames = positions_m.shape[0]
    frames = np.unique(np.linspace(0, num_frames - 1, min(num_panels, num_frames)).round()
                       .astype(int))
    poses = positions_m[frames].copy()  # (P, 24, 3)
    poses[..., :2] -= poses[:, :1, :2]
    reach = max(np.abs(poses[..., :2]).max(), 0.5) * 1.1
    z_low, z_high = poses[..., 2].min() - 0.05, poses[..., 2].max() + 0.05
    figure = Figure(figsize=(1.6 * len(frames), 4.2))
    axes = figure.subplots(2, len(frames), squeeze=False)
    for column, (frame, pose) in enumerate(zip(frames, poses)):
        for row, (horizontal, label) in enumerate(((0, 'X (m)'), (1, 'Y (m)'))):
            ax = axes[row, column]
            for limb, joints in skeleton.LIMB_JOINT_INDICES.items():
                for j in joints:
                    parent = skeleton.PARENTS[j]
                    if parent >= 0:
                        ax.plot(pose[[parent, j], horizontal], pose[[parent, j], 2],
                                color=LIMB_COLOURS[limb], linewidth=1.5)
            ax.set_xlim(-reach, reach)
            ax.set_ylim(z_low, z_high)
            ax.set_aspect('equal')
            ax.tick_params(labelsize=6)
            if row == 0:
                ax.set_title(f'{frame / fps:.2f} s', fontsize=8)
            if column == 0:
                ax.set_ylabel(f'{"side" if row == 0 else "front"}  Z (m)', fontsize=7)
            ax.set_xlabel(label, fontsize=7)
    if title:
        figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    if path:
        figure.savefig(path, dpi=100)
    return figure
