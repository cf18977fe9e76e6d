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
Action labels from the classifier, raw and smoothed over time by a forward (HMM) filter.

The states are the M classes and `unknown`.  A window's calibrated class
probabilities q (M,) give the evidence e = [q_1 .. q_M, tau] over the M + 1
states, tau the classifier's unknown threshold: argmax e is the raw label
(`unknown` exactly when max q < tau).  The hidden label follows a switching
prior: over dt seconds it stays with probability exp(-switch_rate_hz * dt)
and otherwise jumps to a uniformly drawn state.  Each update multiplies the
predicted belief by e ** w, w = min(1, dt / evidence_interval_s): windows
closer in time than evidence_interval_s overlap and count as part of one
observation.  The smoothed label is the belief's argmax, kept until another
state's belief is `hysteresis` times its own.  A new (or reset) body's
label is `unknown` until some state's belief reaches `start_belief`; that
state is the first label, and the argmax rule above takes over.  Before, a
new body published its first window's top class at the uniform prior's low
belief (0.39) for a few windows, then `unknown`: spurious changes at every
reset.  0.6: on the shipped walking clip a wrong class (basketball) reaches
0.51 in the first windows after a reset, the right ones 0.8 and more.
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple

import numpy as np

_EVIDENCE_FLOOR = 1e-6  # no window rules a state out for good


def decide(probabilities: np.ndarray, unknown_threshold: float) -> np.ndarray:
    """Return class indices (B,) of probabilities (B, M); M (unknown) where the top < threshold."""
    probabilities = np.asarray(probabilities)
    best = probabilities.argmax(axis=-1)
    return np.where(probabilities.max(axis=-1) < unknown_threshold,
                    probabilities.shape[-1], best)


@dataclass(frozen=True)
class LabelFilterConfig:
    """The switching prior and evidence weight of the label filter (docs/representation.md)."""

    # Chosen on the validation split with bench/bench_labels.py, for the shipped classifier
    # (history_s 0.17, docs/representation.md): the quickest to follow a change among the
    # settings with at most 1 change per 10 s.
    switch_rate_hz: float = 5.0        # switching prior: label switches per second
    evidence_interval_s: float = 0.03  # span of windows that counts as one observation
    hysteresis: float = 4.0            # the label changes when another's belief is this x its
    start_belief: float = 0.6          # a new body's label is unknown until a belief >= this

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if not self.switch_rate_hz > 0:
            raise ValueError(f'switch_rate_hz must be > 0, got {self.switch_rate_hz}')
        if not self.evidence_interval_s > 0:
            raise ValueError(f'evidence_interval_s must be > 0, got {self.evidence_interval_s}')
        if not self.hysteresis >= 1.0:
            raise ValueError(f'hysteresis must be >= 1, got {self.hysteresis}')
        if not 0.0 <= self.start_belief <= 1.0:
            raise ValueError(f'start_belief must be in [0, 1], got {self.start_belief}')


@dataclass(frozen=True)
class ActionLabel:
    """One body's published action label and the probabilities it came from."""

    label: str                     # a class name or the unknown label
    confidence: float              # smoothed: belief of label; raw: calibrated top probability
    smoothed: bool                 # label, confidence and probabilities come from the filter
    labels: Tuple[str, ...]        # the M classes, then the unknown label
    probabilities: np.ndarray      # (M + 1,) float32: the filter's belief, or raw_probabilities
    raw_probabilities: np.ndarray  # (M + 1,) float32: the classifier's calibrated q, then 0
    unknown_threshold: float       # raw label is unknown when max q < this


def evidence(probabilities: np.ndarray, unknown_threshold: float) -> np.ndarray:
    """Return the filter's input (M + 1,): class probabilities (M,), then the threshold."""
    e = np.append(np.asarray(probabilities, dtype=np.float64), unknown_threshold)
    return np.maximum(e, _EVIDENCE_FLOOR)


class LabelFilter:
    """Forward filter of one body's label; update() once per classified window."""

    def __init__(self, num_states: int, config: LabelFilterConfig = LabelFilterConfig()):
        """Start from a uniform belief over `num_states` (classes, then unknown last)."""
        self.config = config
        self.belief = np.full(num_states, 1.0 / num_states)  # (S,)
        self.last_stamp_ns: Optional[int] = None
        self.index: int = num_states - 1  # the published state: unknown (last) until started
        self.started = False              # some state's belief has reached start_belief

    def update(self, evidence_: np.ndarray, stamp_ns: int) -> np.ndarray:
        """Fold one window's evidence (S,) at `stamp_ns` into the belief; return it (S,)."""
        cfg = self.config
        if self.last_stamp_ns is None:
            dt_s = cfg.evidence_interval_s  # the first window is one whole observation
        else:
            dt_s = max(0.0, (stamp_ns - self.last_stamp_ns) / 1e9)
        self.last_stamp_ns = stamp_ns
        stay = math.exp(-cfg.switch_rate_hz * dt_s)
        prior = stay * self.belief + (1.0 - stay) / len(self.belief)
        weight = min(1.0, dt_s / cfg.evidence_interval_s)
        posterior = prior * np.asarray(evidence_, dtype=np.float64) ** weight
        self.belief = posterior / posterior.sum()
        best = int(np.argmax(self.belief))
        if not self.started:
            if self.belief[best] >= cfg.start_belief:
                self.started, self.index = True, best
        elif self.belief[best] > cfg.hysteresis * self.belief[self.index]:
            self.index = best
        return self.belief


def action_label(probabilities: np.ndarray, class_names: Sequence[str], unknown_label: str,
                 unknown_threshold: float, belief: Optional[np.ndarray] = None,
                 index: Optional[int] = None) -> ActionLabel:
    """
    Return the raw label of calibrated probabilities (M,), or the smoothed one of `belief`.

    index: the published state of the filter (default: the belief's argmax).
    """
    q = np.asarray(probabilities, dtype=np.float32)
    labels = tuple(class_names) + (unknown_label,)
    raw = np.append(q, np.float32(0.0))
    if belief is None:
        index = int(decide(q[None], unknown_threshold)[0])
        return ActionLabel(labels[index], float(q.max()), False, labels, raw, raw,
                           float(unknown_threshold))
    belief = np.asarray(belief, dtype=np.float32)
    index = int(np.argmax(belief)) if index is None else int(index)
    return ActionLabel(labels[index], float(belief[index]), True, labels, belief, raw,
                       float(unknown_threshold))
