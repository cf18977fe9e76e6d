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
What the predictor node reports on /diagnostics, and at which level: the one place.

ROS-free (the node turns a `Status` into a DiagnosticStatus).  Levels come
from a recent window, never from counters since start-up, so a transient
problem clears once it is over.  `FrequencyStatus` and `TimeStampStatus`
have the semantics of diagnostic_updater's tasks of those names (that
package is not installable here); `PredictorHealth` combines them with the
windowed drop counts, staleness, the up-axis check and the input topic's
publishers.  See docs/node.md, "Diagnostics".
"""

from collections import deque
from dataclasses import dataclass, field
import math
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = ('OK', 'WARN', 'ERROR', 'STALE')  # diagnostic_msgs/DiagnosticStatus bytes


@dataclass
class Status:
    """One diagnostic status: level (OK .. STALE), a one-line message, key/values."""

    level: int
    message: str
    values: Dict[str, str] = field(default_factory=dict)

    @property
    def level_name(self) -> str:
        """Return 'OK', 'WARN', 'ERROR' or 'STALE'."""
        return LEVEL_NAMES[self.level]


class FrequencyStatus:
    """
    diagnostic_updater's FrequencyStatus: event rate over the last `window_size` updates.

    `tick` counts events; each `run` measures events per second since the
    run `window_size` runs ago (at first: since construction).  ERROR with
    no event in that window; WARN below min_hz * (1 - tolerance) or above
    max_hz * (1 + tolerance); else OK.
    """

    def __init__(self, min_hz: float, max_hz: float = math.inf, tolerance: float = 0.1,
                 window_size: int = 5, now_s: float = 0.0):
        """Start counting at `now_s` (seconds, any monotonic clock)."""
        self.min_hz, self.max_hz, self.tolerance = min_hz, max_hz, tolerance
        self.count = 0
        self.runs = 0
        self._times_s = [now_s] * window_size
        self._counts = [0] * window_size
        self._index = 0
        self.frequency_hz = math.nan

    def tick(self, events: int = 1) -> None:
        """Count `events` events."""
        self.count += events

    def run(self, now_s: float) -> Status:
        """Measure the rate over the window ending at `now_s` and judge it."""
        events = self.count - self._counts[self._index]
        window_s = now_s - self._times_s[self._index]
        self._counts[self._index], self._times_s[self._index] = self.count, now_s
        self._index = (self._index + 1) % len(self._times_s)
        self.runs += 1
        self.frequency_hz = events / window_s if window_s > 0 else math.nan
        low, high = self.min_hz * (1 - self.tolerance), self.max_hz * (1 + self.tolerance)
        if events == 0:
            status = Status(ERROR, 'No events recorded.')
        elif self.frequency_hz < low:
            status = Status(WARN, 'Frequency too low.')
        elif self.frequency_hz > high:
            status = Status(WARN, 'Frequency too high.')
        else:
            status = Status(OK, 'Desired frequency met')
        status.values = {
            'Events in window': str(events), 'Events since startup': str(self.count),
            'Duration of window (s)': f'{window_s:f}',
            'Actual frequency (Hz)': f'{self.frequency_hz:f}'}
        if self.min_hz == self.max_hz:
            status.values['Target frequency (Hz)'] = f'{self.min_hz:f}'
        if self.min_hz > 0:
            status.values['Minimum acceptable frequency (Hz)'] = f'{low:f}'
        if math.isfinite(self.max_hz):
            status.values['Maximum acceptable frequency (Hz)'] = f'{high:f}'
        return status


class TimeStampStatus:
    """
    diagnostic_updater's TimeStampStatus: the delays (now - stamp) seen since the last run.

    A run is WARN when no stamp came since the previous one, ERROR when a
    delay fell below min_acceptable_s (stamps in the future) or above
    max_acceptable_s (too old), or a zero stamp was seen; tallies of such
    runs are kept.
    """

    def __init__(self, min_acceptable_s: float = -1.0, max_acceptable_s: float = 5.0):
        """Accept delays in [min_acceptable_s, max_acceptable_s] seconds."""
        self.min_acceptable_s, self.max_acceptable_s = min_acceptable_s, max_acceptable_s
        self.early_count = self.late_count = self.zero_count = 0
        self._reset()

    def _reset(self) -> None:
        self.min_delay_s = self.max_delay_s = 0.0
        self._valid = False
        self._zero_seen = False

    def tick(self, stamp_s: float, now_s: float) -> None:
        """Record one stamp against `now_s`, on the same clock."""
        if stamp_s == 0:
            self._zero_seen = True
            return
        delay = now_s - stamp_s
        if not self._valid or delay > self.max_delay_s:
            self.max_delay_s = delay
        if not self._valid or delay < self.min_delay_s:
            self.min_delay_s = delay
        self._valid = True

    def run(self) -> Status:
        """Judge the delays since the last run, then start a new interval."""
        problems = []
        if not self._valid:
            level, problems = WARN, ['No data since last update.']
        else:
            level = OK
            if self.min_delay_s < self.min_acceptable_s:
                problems.append('Timestamps too far in future seen.')
                self.early_count += 1
            if self.max_delay_s > self.max_acceptable_s:
                problems.append('Timestamps too far in past seen.')
                self.late_count += 1
            if self._zero_seen:
                problems.append('Zero timestamp seen.')
                self.zero_count += 1
            level = ERROR if problems else OK
        status = Status(level, ' '.join(problems) or 'Timestamps are reasonable.', {
            'Earliest timestamp delay:': f'{self.min_delay_s:f}',
            'Latest timestamp delay:': f'{self.max_delay_s:f}',
            'Earliest acceptable timestamp delay:': f'{self.min_acceptable_s:f}',
            'Latest acceptable timestamp delay:': f'{self.max_acceptable_s:f}',
            'Late diagnostic update count:': str(self.late_count),
            'Early diagnostic update count:': str(self.early_count),
            'Zero seen diagnostic update count:': str(self.zero_count)})
        self._reset()
        return status


class RecentCounts:
    """The increase of cumulative counters over the last `window_s`, from periodic snapshots."""

    def __init__(self, window_s: float, now_s: float = 0.0):
        """Start from all counters zero at `now_s`."""
        self.window_s = window_s
        self._snapshots: deque = deque([(now_s, {})])  # (time, counters), oldest first

    def update(self, now_s: float, counters: Mapping[str, int]) -> Dict[str, int]:
        """Record `counters` at `now_s`; return each one's increase in (now - window_s, now]."""
        self._snapshots.append((now_s, dict(counters)))
        # The baseline is the newest snapshot at or before the window's start.
        while len(self._snapshots) > 1 and self._snapshots[1][0] <= now_s - self.window_s:
            self._snapshots.popleft()
        base = self._snapshots[0][1]
        return {k: v - base.get(k, 0) for k, v in counters.items() if v - base.get(k, 0) > 0}


@dataclass(frozen=True)
class HealthConfig:
    """Thresholds of the predictor node's diagnostics."""

    window_s: float = 10.0               # drops are counted over this recent window
    stale_timeout_s: float = 1.0         # no input message for this long: STALE
    min_input_hz: float = 10.0           # acceptable input rate per body, frames/s ...
    max_input_hz: float = 250.0          # ... (at the default, faster frames are dropped)
    min_forecast_hz: float = 10.0        # least acceptable forecast rate per body
    rate_tolerance: float = 0.1          # FrequencyStatus tolerance on those bounds
    rate_window_size: int = 5            # diagnostics updates a rate is measured over
    min_stamp_delay_s: float = -0.5      # forecast stamp delays (now - stamp) accepted ...
    max_stamp_delay_s: float = 0.5       # ... between these

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        checks = [
            (self.window_s > 0, 'diagnostics_window_s must be > 0'),
            (self.stale_timeout_s > 0, 'stale_timeout_s must be > 0'),
            (0 <= self.min_input_hz <= self.max_input_hz,
             'input_rate_min_hz must be >= 0 and <= input_rate_max_hz'),
            (self.min_forecast_hz >= 0, 'forecast_rate_min_hz must be >= 0'),
            (0 <= self.rate_tolerance < 1, 'rate_tolerance must be in [0, 1)'),
            (self.rate_window_size >= 1, 'rate_window_size must be >= 1'),
            (self.min_stamp_delay_s < self.max_stamp_delay_s,
             'max_forecast_delay_s must be > min_stamp_delay_s'),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(f'HealthConfig: {message}')


def sim_clock_check(now_s: float, last_clock_s: Optional[float], timeout_s: float,
                    refused: int = 0) -> Optional[Status]:
    """
    Return the problem of a node on simulated time (use_sim_time), None if it has none.

    last_clock_s: monotonic arrival of the newest /clock message (None: none yet);
    refused: /clock messages refused (a time rclpy cannot take).  No /clock at
    all is an ERROR (the node's time stands at zero: nothing is forecast); a
    /clock that stopped for more than `timeout_s` a WARN (a paused player).
    """
    if last_clock_s is None:
        return Status(ERROR, 'use_sim_time is true but no /clock received: nothing is '
                             'forecast until a clock is published (or start with '
                             'use_sim_time false)' + (f'; {refused} /clock messages refused'
                                                      if refused else ''))
    if now_s - last_clock_s > timeout_s:
        return Status(WARN, f'use_sim_time is true and no /clock for '
                            f'{now_s - last_clock_s:.1f} s')
    return None


class ResetRate:
    """
    Bodies reset too often: more than `max_resets` in the last `window_s` (by id).

    A body resets on a frame_id change or an older stamp (predictor.RESET_REASONS);
    many resets a second mean a second publisher uses the body's id.  Memory:
    at most max_resets + 1 times per body, bodies forgotten with the predictor's.
    """

    def __init__(self, max_resets: int = 6, window_s: float = 2.0):
        """Flag a body with more than `max_resets` resets within `window_s` seconds."""
        self.max_resets, self.window_s = max_resets, window_s
        self._times: Dict[str, deque] = {}
        self._reasons: Dict[str, str] = {}

    def reset(self, body_id: str, reason: str, now_s: float) -> None:
        """Count one reset of `body_id` for `reason` at `now_s` (monotonic seconds)."""
        times = self._times.get(body_id)
        if times is None:
            times = self._times[body_id] = deque(maxlen=self.max_resets + 1)
        times.append(now_s)
        self._reasons[body_id] = reason

    def flagged(self, now_s: float) -> Dict[str, Tuple[int, str]]:
        """Return body -> (resets in the window, last reason) of the bodies reset too often."""
        flagged = {}
        for body_id, times in self._times.items():
            recent = sum(1 for t in times if t > now_s - self.window_s)
            if recent > self.max_resets:
                flagged[body_id] = (recent, self._reasons[body_id])
        return flagged

    def forget(self, body_id: str) -> None:
        """Stop counting a body that went stale or was evicted."""
        self._times.pop(body_id, None)
        self._reasons.pop(body_id, None)


def foreign_publishers(expected_type: str,
                       publishers: Sequence[Tuple[str, str]]) -> List[Tuple[str, str]]:
    """Return the (node, type) publishers whose type is not `expected_type`."""
    return [(node, kind) for node, kind in publishers if kind != expected_type]


def _combine(statuses: Sequence[Status]) -> Status:
    """Return the worst level and every message of the non-OK statuses."""
    bad = [s for s in statuses if s.level != OK]
    if not bad:
        return Status(OK, '')
    return Status(max(s.level for s in bad), '; '.join(s.message for s in bad))


class _RatePerBody:
    """One FrequencyStatus per body; judged by the worst body, measured after one update."""

    def __init__(self, what: str, min_hz: float, max_hz: float, config: HealthConfig):
        self.what, self.min_hz, self.max_hz, self.config = what, min_hz, max_hz, config
        self.bodies: Dict[str, FrequencyStatus] = {}

    def tick(self, body_id: str, now_s: float) -> None:
        rate = self.bodies.get(body_id)
        if rate is None:
            rate = self.bodies[body_id] = FrequencyStatus(
                self.min_hz, self.max_hz, self.config.rate_tolerance,
                self.config.rate_window_size, now_s)
        rate.count += 1

    def run(self, now_s: float) -> Status:
        judged = []
        for body_id, rate in self.bodies.items():
            status = rate.run(now_s)
            if rate.runs > 1:  # the first run may cover a fraction of a second
                judged.append((body_id, status))
        if not judged:
            return Status(STALE, f'no {self.what} measured yet (no body tracked for 1 update)')
        rates = {b: self.bodies[b].frequency_hz for b, _ in judged}
        # The worst level; among equals the slowest body.
        body_id, worst = max(judged, key=lambda bs: (bs[1].level, -rates[bs[0]]))
        values = {k: v for k, v in worst.values.items()
                  if k.startswith(('Minimum', 'Maximum', 'Target'))}
        values['Bodies measured'] = str(len(judged))
        values.update({f'{b[:64]} (Hz)': f'{hz:.2f}' for b, hz in rates.items()})
        if worst.level == OK:
            message = (f'{self.what} {min(rates.values()):.1f}-{max(rates.values()):.1f} Hz '
                       'per body: Desired frequency met')
        else:
            message = (f'body {body_id[:64]!r}: {self.what} {rates[body_id]:.1f} Hz: '
                       f'{worst.message}')
        return Status(worst.level, message, values)

    def forget(self, body_id: str) -> None:
        self.bodies.pop(body_id, None)


class PredictorHealth:
    """The predictor node's diagnostics: events in, `statuses` out (levels from recent data)."""

    def __init__(self, config: HealthConfig = HealthConfig(), now_s: float = 0.0):
        """Start at `now_s` (monotonic seconds) with no input seen."""
        self.config = config
        self._recent = RecentCounts(config.window_s, now_s)
        self._last_input_s: Optional[float] = None
        self._started_s = now_s
        self._input = _RatePerBody('input', config.min_input_hz, config.max_input_hz, config)
        self._forecast = _RatePerBody('forecasts', config.min_forecast_hz, math.inf, config)
        self._stamps = TimeStampStatus(config.min_stamp_delay_s, config.max_stamp_delay_s)
        self.resets = ResetRate()

    def activated(self, now_s: float) -> None:
        """Input may arrive from `now_s` on (the node was activated): staleness counts from it."""
        self._started_s, self._last_input_s = now_s, None
        for rates in (self._input, self._forecast):
            rates.bodies.clear()

    def input_message(self, now_s: float) -> None:
        """Count one input message (any content: staleness is about the topic)."""
        self._last_input_s = now_s

    def frame_accepted(self, body_id: str, now_s: float) -> None:
        """Count one accepted frame of `body_id` (its input rate)."""
        self._input.tick(body_id, now_s)

    def forecast_published(self, body_id: str, now_s: float, stamp_s: float,
                           clock_now_s: float) -> None:
        """Count one forecast; `stamp_s` and `clock_now_s` on the node's (ROS) clock."""
        self._forecast.tick(body_id, now_s)
        self._stamps.tick(stamp_s, clock_now_s)

    def body_reset(self, body_id: str, reason: str, now_s: float) -> None:
        """Count one reset of `body_id` (a predictor.RESET_REASONS verdict)."""
        self.resets.reset(body_id, reason, now_s)

    def forget(self, body_id: str) -> None:
        """Stop measuring a body that went stale or was evicted."""
        self._input.forget(body_id)
        self._forecast.forget(body_id)
        self.resets.forget(body_id)

    def statuses(self, now_s: float, counters: Mapping[str, int],
                 up_axis: Mapping[str, tuple] = {},
                 foreign: Sequence[Tuple[str, str]] = (), matching_publishers: int = 0,
                 fix_hint: str = '', active: bool = True,
                 uncertainty_scales: Mapping[str, float] = {},
                 max_uncertainty_scale: float = math.inf,
                 clock: Optional[Status] = None) -> Dict[str, Status]:
        """
        Return the statuses: 'predictor', 'input rate', 'forecast rate', 'forecast stamps'.

        counters: the cumulative counters (drop/<reason>, evicted, ...); up_axis: body ->
        (angle_deg, seconds) of bodies flagged by frames.UpAxisMonitor;
        foreign: (node, type) publishers of another type on the input topic,
        beside `matching_publishers` of the right type; fix_hint: what to set
        for the up axis; active: whether input is expected (a lifecycle node that
        is not active expects none: no STALE and no rates); uncertainty_scales:
        body -> its adapted sigma scale (Predictor.uncertainty_scales), a body at
        `max_uncertainty_scale` (the bound) warns: its intervals may be short;
        clock: sim_clock_check's problem (None: none).  A forecast that was not
        finite (drop/non_finite_forecast) is an ERROR; a body reset more often
        than ResetRate allows a WARN naming it.
        """
        cfg = self.config
        recent = self._recent.update(now_s, counters)
        drops = {k: v for k, v in recent.items() if k.startswith('drop/')}
        checks = []
        since = (now_s - (self._last_input_s if self._last_input_s is not None
                          else self._started_s))
        # Only publishers of another type: ERROR, which explains (and outranks) the staleness.
        only_foreign = bool(foreign) and matching_publishers == 0
        if active and since > cfg.stale_timeout_s:
            what = ('no input yet' if self._last_input_s is None
                    else f'no input for {since:.1f} s')
            checks.append(Status(ERROR if only_foreign else STALE, what))
        if foreign:
            names = ', '.join(f'{node or "?"} ({kind})' for node, kind in foreign[:4])
            checks.append(Status(ERROR if only_foreign else WARN,
                                 f'input topic has publishers of another type: {names}'))
        evicted, refused = recent.get('evicted', 0), recent.get('drop/too_many_bodies', 0)
        if evicted or refused:  # a body-id flood, or max_bodies too low
            checks.append(Status(WARN, f'max_bodies reached: {refused} new bodies refused, '
                                       f'{evicted} replaced in the last {cfg.window_s:g} s'))
        if clock is not None:
            checks.append(clock)
        non_finite = recent.get('drop/non_finite_forecast', 0)
        if non_finite:
            checks.append(Status(ERROR, f'{non_finite} forecasts not finite (dropped) in the '
                                        f'last {cfg.window_s:g} s: the model outputs NaN or '
                                        'infinity; check the checkpoint (model_path)'))
        reset = self.resets.flagged(now_s)
        if reset:
            body_id, (count, reason) = max(reset.items(), key=lambda kv: kv[1][0])
            checks.append(Status(WARN, f'{len(reset)} bodies reset too often: body '
                                       f'{body_id[:64]!r} {count} times in '
                                       f'{self.resets.window_s:g} s (last: {reason}); another '
                                       'publisher may use its body_id with another frame_id '
                                       'or older stamps'))
        if drops:
            worst = max(drops, key=drops.get)
            checks.append(Status(WARN, f'{sum(drops.values())} frames dropped in the last '
                                       f'{cfg.window_s:g} s (most: {worst[5:]} '
                                       f'{drops[worst]})'))
        if up_axis:
            body_id, (angle, off_s) = max(up_axis.items(), key=lambda kv: kv[1][0])
            checks.append(Status(WARN, f'{len(up_axis)} bodies not upright: body '
                                       f'{body_id[:64]!r} up (pelvis->neck) is {angle:.0f} deg '
                                       f'from +Z for {off_s:.1f} s; {fix_hint}'))
        capped = {b: s for b, s in uncertainty_scales.items()
                  if s >= max_uncertainty_scale * (1 - 1e-6)}
        if capped:
            body_id = next(iter(capped))
            checks.append(Status(WARN, f'{len(capped)} bodies forecast worse than the model '
                                       f'states: body {body_id[:64]!r} has its uncertainty '
                                       f'scaled by the bound, {max_uncertainty_scale:g}x; '
                                       'its intervals may be too short'))
        main = _combine(checks)
        main.values = {
            'window_s': f'{cfg.window_s:g}',
            'seconds_since_input': f'{since:.2f}',
            'frames_dropped_recent': str(sum(drops.values())),
            **{'recent/' + k: str(v) for k, v in sorted(recent.items())
               if k.startswith(('drop/', 'reset_'))},
            'bodies_not_upright': str(len(up_axis)),
            'bodies_reset_too_often': str(len(reset)),
            'input_publishers_of_other_types': str(len(foreign)),
            'uncertainty_scale_max': (f'{max(uncertainty_scales.values()):.2f}'
                                      if uncertainty_scales else 'nan'),
        }
        if not active:
            idle = Status(OK, 'not active: nothing measured')
            return {'predictor': main, 'input rate': idle, 'forecast rate': idle,
                    'forecast stamps': idle}
        return {'predictor': main, 'input rate': self._input.run(now_s),
                'forecast rate': self._forecast.run(now_s),
                'forecast stamps': self._stamps.run()}
