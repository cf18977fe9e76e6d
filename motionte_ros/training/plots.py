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

"""Figures: prediction error against horizon for every model scored (the paper's Fig. 6)."""

from pathlib import Path
from typing import Dict, Mapping

import matplotlib
import matplotlib.pyplot as plt


def plot_error_vs_horizon(errors_mm: Mapping[str, Mapping[float, float]], path,
                          title: str = 'MPJPE against prediction horizon') -> Path:
    """Write a PNG of MPJPE (mm) against horizon (ms), one line per model."""
    return plot_error_panels({title: errors_mm}, path)


def plot_error_panels(panels: Mapping[str, Mapping[str, Mapping[float, float]]], path,
                      title: str = '') -> Path:
    """
    Write a PNG with one panel per {panel title: {model: {horizon ms: MPJPE mm}}}.

    Curves of different protocols (joints, bodies, rates) go in different
    panels, each with its own axes; baselines are dashed.
    """
    if not panels or not all(panels.values()):
        raise ValueError(f'nothing to plot: panels {list(panels)}')
    matplotlib.use('Agg')  # files only; never needs a display
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 4.0), dpi=120,
                             squeeze=False)
    for ax, (panel, errors_mm) in zip(axes[0], panels.items()):
        for name, by_horizon in errors_mm.items():
            horizons = sorted(float(h) for h in by_horizon)
            values = [_lookup(by_horizon, h) for h in horizons]
            style = '--' if name.split(' ')[0] in ('zero_velocity', 'constant_velocity') \
                else '-'
            ax.plot(horizons, values, style, marker='o', label=name)
        ax.set_xlabel('prediction horizon (ms)')
        ax.set_ylabel('MPJPE (mm)')
        ax.set_title(panel)
        ax.grid(True, alpha=0.3)
        ax.legend()
    if title and len(panels) > 1:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def _lookup(values: Dict, horizon: float) -> float:
    for key, value in values.items():
        if float(key) == horizon:
            return float(value)
    raise KeyError(horizon)
