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
Live evaluation: each forecast scored against the frames that arrive after it.

Pure and ROS-free.  A forecast stamped s with frame period p predicts frame k
(k = 1 .. K) for time s + k p; once an observed frame at or after that time
has arrived, the truth there is interpolated linearly between the two
observed frames around it (`preprocess.interpolate_at`) and the error is
MPJPE (`metrics.per_joint_error_mm`, the package's one error implementation),
root-relative by default as in offline evaluation, so a horizon reads the
same number live and offline.  Beside it, always, the global error: the same
distance in the forecasts' fixed frame over all joints, pelvis included
(`global_error_mm`, the error a planner sees).  The zero-velocity baseline
(the pose at s held, the pelvis too) is scored on the same targets.

Observed frames further apart than `max_gap_s`, or going back in time (a
loop wrap), reset the body: its pending forecasts are dropped and counted.
"""

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

from motionte_ros import metrics
from motionte_ros.body import skeleton
from motionte_ros.data.preprocess import interpolate_at
import numpy as np

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class LiveEvalConfig:
    """How forecasts are matched and scored."""

    horizons_ms: Tuple[float, ...] = tuple(float(h) for h in metrics.HORIZONS_MS)
    root_relative: bool = True   # subtract the root per frame (offline metric); else global
    max_gap_s: float = 0.25      # observed frames further apart reset the body
    history_s: float = 4.0       # observed frames kept per body, seconds
    score_every: int = 12        # frames between two scoring passes (batches the work)

    def __post_init__(self):
        """Reject configurations that cannot score anything."""
        if not self.horizons_ms or min(self.horizons_ms) <= 0:
            raise ValueError(f'horizons_ms must be positive, got {self.horizons_ms}')
        if not (self.max_gap_s > 0 and self.history_s > 0 and self.score_every >= 1):
            raise ValueError('max_gap_s and history_s must be > 0, score_every >= 1')


@dataclass(frozen=True)
class ErrorSummary:
    """Running errors of one body's forecasts from one model."""

    body_id: str
    model_name: str
    horizons_ms: Tuple[float, ...]
    mean_error_mm: np.ndarray       # (H,) model MPJPE per horizon, NaN where not yet scored
    counts: np.ndarray              # (H,) forecasts scored at each horizon
    baseline_error_mm: np.ndarray   # (H,) zero-velocity MPJPE on the same targets
    global_error_mm: np.ndarray     # (H,) model MPJPE in the fixed frame, pelvis included
    global_baseline_mm: np.ndarray  # (H,) zero-velocity (whole last pose held), the same
    frame_error_mm: np.ndarray      # (K,) model MPJPE per forecast frame
    frame_baseline_mm: np.ndarray   # (K,) zero-velocity MPJPE per forecast frame
    frame_counts: np.ndarray        # (K,)
    frame_period_ns: int
    forecasts: int                  # forecasts received
    completed: int                  # forecasts scored at every frame
    dropped: int                    # forecasts dropped (body reset, stale, unknown joints)
    resets: int                     # times the body's observations were reset


@dataclass(frozen=True)
class MatchedForecast:
    """One fully scored forecast with its truth, for plots (global positions)."""

    body_id: str
    stamp_ns: int
    frame_period_ns: int
    forecast_m: np.ndarray    # (K, J, 3)
    truth_m: np.ndarray       # (K, J, 3), forecast joint order
    observed_m: np.ndarray    # (J, 3) the pose at the forecast's stamp


class _Pending:
    """A forecast waiting for its later frames."""

    def __init__(self, stamp_ns, period_ns, joint_names, positions_m, truth_index):
        self.stamp_ns = stamp_ns
        self.joint_names = joint_names      # the forecast's joint order
        self.period_ns = period_ns
        self.positions_m = positions_m      # (K, J, 3)
        self.truth_index = truth_index      # (J,) indices into the observed joints
        self.next_k = 0                     # 0-based index of the next frame to score
        self.observed_m: Optional[np.ndarray] = None   # (J, 3) at stamp_ns, once known
        self.truth_m = np.full(positions_m.shape, np.nan)


class _Score:
    """Per-frame sums of errors for one (body, model)."""

    def __init__(self, num_frames: int, period_ns: int):
        self.period_ns = period_ns
        self.sum_mm = np.zeros(num_frames)
        self.baseline_sum_mm = np.zeros(num_frames)
        self.global_sum_mm = np.zeros(num_frames)
        self.global_baseline_sum_mm = np.zeros(num_frames)
        self.count = np.zeros(num_frames, dtype=np.int64)


class _Body:
    """Observed frames and pending forecasts of one body."""

    def __init__(self):
        self.stamps_ns: List[int] = []
        self.positions_m: List[np.ndarray] = []   # each (J, 3)
        self.joint_names: Tuple[str, ...] = ()
        self.pending: Dict[str, List[_Pending]] = {}
        self.scores: Dict[str, _Score] = {}
        self.forecasts: Dict[str, int] = {}
        self.completed: Dict[str, int] = {}
        self.dropped: Dict[str, int] = {}
        self.resets = 0
        self.unscored = 0                          # frames added since the last scoring


class LiveEvaluator:
    """Match forecasts against later observations and keep running errors per body."""

    def __init__(self, config: LiveEvalConfig = LiveEvalConfig()):
        """Start with no bodies."""
        self.config = config
        self._bodies: Dict[str, _Body] = {}
        self._max_gap_ns = int(config.max_gap_s * NS_PER_S)
        self._history_ns = int(config.history_s * NS_PER_S)
        self.last_matched: Dict[str, MatchedForecast] = {}

    def bodies(self) -> Tuple[str, ...]:
        """Return the body ids seen so far."""
        return tuple(self._bodies)

    def models(self, body_id: str) -> Tuple[str, ...]:
        """Return the model names whose forecasts for `body_id` arrived."""
        return tuple(self._bodies[body_id].forecasts) if body_id in self._bodies else ()

    def _reset(self, body: _Body):
        for model, pending in body.pending.items():
            body.dropped[model] = body.dropped.get(model, 0) + len(pending)
            pending.clear()
        body.stamps_ns.clear()
        body.positions_m.clear()
        body.resets += 1

    def add_frame(self, body_id: str, stamp_ns: int, joint_names: Sequence[str],
                  positions_m: np.ndarray) -> None:
        """Add one observed pose (J, 3) in metres and score what it completes."""
        positions_m = np.asarray(positions_m, dtype=np.float64)
        if not (positions_m.shape == (len(joint_names), 3)):
            raise ValueError(f'expected ({len(joint_names)}, 3) positions, got '
                             f'{positions_m.shape}')
        body = self._bodies.setdefault(body_id, _Body())
        if body.stamps_ns:
            step = stamp_ns - body.stamps_ns[-1]
            if step <= 0 or step > self._max_gap_ns or tuple(joint_names) != body.joint_names:
                self._score(body_id, body)   # what the frames so far can score
                self._reset(body)
        body.joint_names = tuple(joint_names)
        body.stamps_ns.append(int(stamp_ns))
        body.positions_m.append(positions_m)
        body.unscored += 1
        if body.unscored >= self.config.score_every:
            self._score(body_id, body)
        cut = 0
        while body.stamps_ns[cut] < stamp_ns - self._history_ns:
            cut += 1
        if cut:
            del body.stamps_ns[:cut], body.positions_m[:cut]

    def add_forecast(self, body_id: str, model_name: str, stamp_ns: int, frame_period_ns: int,
                     joint_names: Sequence[str], positions_m: np.ndarray) -> None:
        """Add a forecast (K, J, 3) in metres; frame k is for stamp + (k + 1) * period."""
        positions_m = np.asarray(positions_m, dtype=np.float64)
        if not (positions_m.ndim == 3 and positions_m.shape[1:] == (len(joint_names), 3)):
            raise ValueError(f'expected (K, {len(joint_names)}, 3) forecast, got '
                             f'{positions_m.shape}')
        if not (frame_period_ns > 0):
            raise ValueError(f'frame period must be > 0, got {frame_period_ns}')
        body = self._bodies.setdefault(body_id, _Body())
        body.forecasts[model_name] = body.forecasts.get(model_name, 0) + 1
        pending = body.pending.setdefault(model_name, [])
        score = body.scores.get(model_name)
        if score is None or score.period_ns != frame_period_ns \
                or len(score.count) != positions_m.shape[0]:
            # A new forecast layout starts the statistics afresh.
            body.dropped[model_name] = body.dropped.get(model_name, 0) + len(pending)
            pending.clear()
            body.scores[model_name] = _Score(positions_m.shape[0], frame_period_ns)
        index = self._joint_index(tuple(joint_names), body.joint_names) \
            if body.joint_names else np.zeros(0, np.int64)   # known once frames arrive
        # A forecast may arrive before the frames it starts from (another topic):
        # it waits; one older than every kept frame cannot be scored.
        stale = bool(body.stamps_ns) and stamp_ns < body.stamps_ns[0]
        if index is None or stale:
            body.dropped[model_name] = body.dropped.get(model_name, 0) + 1
            return
        pending.append(_Pending(int(stamp_ns), int(frame_period_ns), tuple(joint_names),
                                positions_m, index))

    @staticmethod
    def _joint_index(forecast_names, observed_names) -> Optional[np.ndarray]:
        lookup = {name: i for i, name in enumerate(observed_names)}
        if not all(name in lookup for name in forecast_names):
            return None
        return np.array([lookup[name] for name in forecast_names], dtype=np.int64)

    def _root_and_scored(self, joint_names) -> Tuple[int, List[int]]:
        root_name = skeleton.JOINT_NAMES[0]
        root = joint_names.index(root_name) if root_name in joint_names else 0
        scored = [j for j in range(len(joint_names)) if j != root] \
            if self.config.root_relative else list(range(len(joint_names)))
        return root, scored

    def _score(self, body_id: str, body: _Body):
        body.unscored = 0
        if not body.stamps_ns:
            return
        times = np.array(body.stamps_ns, dtype=np.int64)
        newest = int(times[-1])
        rel = (times - times[0]).astype(np.float64)   # interpolate_at wants small floats
        observed = None
        for model, pending in body.pending.items():
            score = body.scores[model]
            keep = []
            for item in pending:
                targets = item.stamp_ns + item.period_ns * np.arange(
                    item.next_k + 1, item.positions_m.shape[0] + 1, dtype=np.int64)
                ready = targets[targets <= newest]
                if item.stamp_ns < times[0]:
                    body.dropped[model] = body.dropped.get(model, 0) + 1
                    continue
                if ready.size == 0:
                    keep.append(item)
                    continue
                if item.truth_index.size == 0:
                    item.truth_index = self._joint_index(item.joint_names, body.joint_names)
                    if item.truth_index is None:
                        body.dropped[model] = body.dropped.get(model, 0) + 1
                        continue
                if observed is None:
                    observed = np.stack(body.positions_m)  # (F, J_obs, 3)
                if item.observed_m is None:
                    item.observed_m = interpolate_at(
                        rel, observed, np.array([item.stamp_ns - times[0]], np.float64)
                    )[0][item.truth_index]
                truth = interpolate_at(rel, observed, (ready - times[0]).astype(np.float64))
                truth = truth[:, item.truth_index]                     # (R, J, 3)
                k = np.arange(item.next_k, item.next_k + ready.size)
                pred = item.positions_m[k]                              # (R, J, 3)
                held = np.repeat(item.observed_m[None], pred.shape[0], axis=0)
                error, baseline = self._errors(pred, truth, held, item.joint_names)
                score.sum_mm[k] += error
                score.baseline_sum_mm[k] += baseline
                score.global_sum_mm[k] += metrics.per_joint_error_mm(pred, truth).mean(
                    dim=1).numpy()
                score.global_baseline_sum_mm[k] += metrics.per_joint_error_mm(
                    held, truth).mean(dim=1).numpy()
                score.count[k] += 1
                item.truth_m[k] = truth
                item.next_k += ready.size
                if item.next_k >= item.positions_m.shape[0]:
                    body.completed[model] = body.completed.get(model, 0) + 1
                    self.last_matched[body_id] = MatchedForecast(
                        body_id=body_id, stamp_ns=item.stamp_ns, frame_period_ns=item.period_ns,
                        forecast_m=item.positions_m, truth_m=item.truth_m,
                        observed_m=item.observed_m)
                else:
                    keep.append(item)
            pending[:] = keep

    def _errors(self, pred, truth, held, joint_names) -> Tuple[np.ndarray, np.ndarray]:
        """Return (R,) model and zero-velocity MPJPE in mm for (R, J, 3) positions."""
        root, scored = self._root_and_scored(list(joint_names))
        if self.config.root_relative:
            pred = pred - pred[:, root:root + 1]
            held = held - held[:, root:root + 1]
            truth = truth - truth[:, root:root + 1]
        error = metrics.per_joint_error_mm(pred, truth)[:, scored].mean(dim=1).numpy()
        baseline = metrics.per_joint_error_mm(held, truth)[:, scored].mean(dim=1).numpy()
        return error, baseline

    def summary(self, body_id: str, model_name: str) -> ErrorSummary:
        """Return the running errors of `model_name`'s forecasts for `body_id`."""
        body = self._bodies[body_id]
        self._score(body_id, body)
        score = body.scores[model_name]
        fps = NS_PER_S / score.period_ns
        with np.errstate(invalid='ignore', divide='ignore'):
            frame_error = score.sum_mm / score.count
            frame_baseline = score.baseline_sum_mm / score.count
            frame_global = score.global_sum_mm / score.count
            frame_global_baseline = score.global_baseline_sum_mm / score.count
        frames = [metrics.horizon_frame(ms, fps) - 1 for ms in self.config.horizons_ms]
        valid = [f for f in frames if f < len(score.count)]
        if len(valid) != len(frames):
            raise ValueError(f'horizons {self.config.horizons_ms} ms reach past the '
                             f'{len(score.count)} forecast frames at {fps:.1f} Hz')
        return ErrorSummary(
            body_id=body_id, model_name=model_name, horizons_ms=self.config.horizons_ms,
            mean_error_mm=frame_error[frames], counts=score.count[frames],
            baseline_error_mm=frame_baseline[frames], global_error_mm=frame_global[frames],
            global_baseline_mm=frame_global_baseline[frames], frame_error_mm=frame_error,
            frame_baseline_mm=frame_baseline, frame_counts=score.count.copy(),
            frame_period_ns=score.period_ns, forecasts=body.forecasts.get(model_name, 0),
            completed=body.completed.get(model_name, 0),
            dropped=body.dropped.get(model_name, 0), resets=body.resets)
