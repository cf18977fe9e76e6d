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
Replay node: plays motion files and Skeleton bags as Skeleton messages.

Every file the data layer reads (CMU ASF/AMC, BVH, Human3.6M and CMU
exp-map, DeepMimic) becomes one body; a rosbag2 folder (mcap or sqlite3)
gives back the bodies it recorded.  The schedule (rate, loops, offsets,
stamps) is motionte_ros.tools.replay; this node only loads, times and publishes.
"""

from pathlib import Path
import sys
import time
from typing import List

from motionte_ros import paths
from motionte_ros.data.readers import describe_rate, read_user_recording, RecordingOptions
from motionte_ros.msg import Skeleton
from motionte_ros.ros import conversions
from motionte_ros.ros.spin import declare_read_only, request_stop, run_node
from motionte_ros.tools import bag
from motionte_ros.tools.replay import ReplaySchedule, ReplaySettings, ReplaySource
from motionte_ros.tools.replay import source_from_recording, sources_from_samples
from rclpy.duration import Duration
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy

# Reliable so that every subscriber matches (a best-effort subscriber accepts
# a reliable publisher, not the reverse) and a replay's frames arrive whole:
# the evaluator scores against them.
SKELETON_QOS = QoSProfile(depth=50, reliability=QoSReliabilityPolicy.RELIABLE,
                          durability=QoSDurabilityPolicy.VOLATILE)
EXIT_DELAY_S = 0.5  # exit_when_done: between the last frame and the exit
ACK_TIMEOUT_S = 10.0  # exit_when_done: the longest wait for subscribers to acknowledge

PARAMETERS = (
    # name, default (or type when no default), description
    ('files', Parameter.Type.STRING_ARRAY,
     'motion files or rosbag2 folders to play; relative paths are tried against the '
     'working directory, then the package share folder'),
    ('body_ids', Parameter.Type.STRING_ARRAY,
     'body_id of each motion file, in order (default "0", "1", ...); bags keep theirs'),
    ('offsets_m', Parameter.Type.DOUBLE_ARRAY,
     'placement offset x, y, z in metres of each file, flat (3 values per file)'),
    ('topic', 'skeletons', 'Skeleton topic to publish'),
    ('frame_id', 'world', 'frame_id of motion files (bags keep theirs)'),
    ('rate_scale', 1.0, "playback speed; stamps still advance with the recording's times"),
    ('loop', True, 'play each source again when it ends'),
    ('exit_when_done', True, 'with loop false: exit (status 0) once every source has been '
                             'played; false: stay up without publishing'),
    ('loop_gap_s', 1.0, 'silence and stamp jump between two passes of a loop, seconds'),
    ('start_offset_s', 0.0, 'recording time of the first frame played, seconds'),
    ('publish_fps', 0.0, "resample motion files to this rate; 0 keeps the recording's own"),
    ('keep_recorded_stamps', False,
     'stamp with the recorded times (bags: their stamps; files: from 0) instead of from now'),
    ('wait_for_subscribers', 0, 'start playing once this many subscribers have matched'),
    ('bag_topic', '', 'topic to read from bags; empty reads every Skeleton topic'),
    ('asf_path', '', 'ASF skeleton for .amc files the CMU index does not map and without '
                     'SS.asf beside them'),
    ('fps', 0.0, 'frame rate of the motion files, Hz; 0: the CMU index, else the BVH '
                 "header's Frame Time, else 120 Hz for AMC"),
)

# How this node's errors name what a user can set.
OPTION_NAMES = {'fps': 'parameter fps', 'asf_path': 'parameter asf_path'}


class ReplayNode(Node):
    """Publish the frames of motion files and bags on a Skeleton topic, on schedule."""

    def __init__(self):
        """Read the parameters, load every source and start the timer."""
        super().__init__('motionte_replay')
        declare_read_only(self, PARAMETERS)
        p = {name: self._value(name) for name, _, _ in PARAMETERS}
        self.settings = ReplaySettings(
            rate_scale=p['rate_scale'], loop=p['loop'], start_offset_s=p['start_offset_s'],
            loop_gap_s=p['loop_gap_s'], keep_recorded_stamps=p['keep_recorded_stamps'])
        if p['publish_fps'] < 0 or p['wait_for_subscribers'] < 0 or p['fps'] < 0:
            raise ValueError('parameters publish_fps, wait_for_subscribers and fps must be >= 0')
        self.sources = _load_sources(p, self.get_logger())
        self.wait_for_subscribers = p['wait_for_subscribers']
        self.exit_when_done = p['exit_when_done'] and not p['loop']
        self.frame_count = 0
        self.schedule = None
        self.start_ns = 0
        self._loops = [0] * len(self.sources)
        self.publisher = self.create_publisher(Skeleton, p['topic'], SKELETON_QOS)
        fastest_ns = min(int(s.times_ns[1]) if len(s.times_ns) > 1 else s.period_ns
                         for s in self.sources) / self.settings.rate_scale
        # Half a frame: the schedule counts frames, so the rate is exact on
        # average and a frame is at most half a period late.
        period_s = min(max(fastest_ns / 2e9, 0.001), 0.02)
        self.timer = self.create_timer(period_s, self.on_timer)
        for s in self.sources:
            self.get_logger().info(
                f'body {s.body_id!r}: {len(s.times_ns)} frames, {s.period_ns / 1e9:.2f} s, '
                f'{len(s.joint_names)} joints, frame {s.frame_id!r}')

    def _value(self, name):
        """Return a parameter's value; None for a list parameter left unset."""
        try:
            return self.get_parameter(name).value
        except ParameterUninitializedException:
            return None

    def on_timer(self):
        """Publish every frame that is due; start once enough subscribers are there."""
        if self.schedule is None and not self._start():
            return
        if self.schedule.finished:
            return
        for sample in self.schedule.due(time.monotonic_ns() - self.start_ns):
            self.publisher.publish(conversions.skeleton_to_msg(
                sample.stamp_ns, sample.frame_id, sample.body_id, sample.joint_names,
                sample.positions_m, sample.confidence))
            self.frame_count += 1
        self._log_progress()

    def _start(self) -> bool:
        """Start the schedule (stamps from now) once enough subscribers have matched."""
        if self.publisher.get_subscription_count() < self.wait_for_subscribers:
            return False
        self.schedule = ReplaySchedule(self.sources, self.settings,
                                       self.get_clock().now().nanoseconds)
        self.start_ns = time.monotonic_ns()
        self.get_logger().info(f'playing {len(self.sources)} bodies')
        return True

    def _log_progress(self):
        """Log each loop wrap and the end of a one-pass replay."""
        for index, source in enumerate(self.sources):
            if self.schedule.loops(index) != self._loops[index]:
                self._loops[index] = self.schedule.loops(index)
                self.get_logger().info(f'body {source.body_id!r}: loop {self._loops[index]}')
        if self.schedule.finished:
            self.get_logger().info(f'finished: {self.frame_count} frames published' + (
                '; exiting (exit_when_done)' if self.exit_when_done else ''))
            if self.exit_when_done:  # after a moment, for the last frames to be delivered
                self._exit_timer = self.create_timer(EXIT_DELAY_S, self._exit_when_delivered)

    def _exit_when_delivered(self):
        """End run_node (exit 0) once every reliable subscriber has the last frames."""
        self._exit_timer.cancel()
        # A writer that exits takes its unacknowledged samples with it: a loaded
        # subscriber would lose the last frames of the replay.
        if not self.publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S)):
            self.get_logger().warn(f'the last frames were not acknowledged within '
                                   f'{ACK_TIMEOUT_S:g} s; exiting anyway')
        request_stop()


def _resolve(path: str) -> Path:
    """Find a file as given, else inside the package's share folder."""
    candidate = Path(path).expanduser()
    if candidate.exists() or candidate.is_absolute():
        return candidate
    for folder in paths.share_dirs():
        if (folder / candidate).exists():
            return folder / candidate
    return candidate


def _load_sources(p, logger) -> List[ReplaySource]:
    """Load every file of the `files` parameter into sources; log each file's frame rate."""
    files = list(p['files'] or [])
    if not files:
        raise ValueError('parameter files is empty: nothing to replay')
    body_ids = list(p['body_ids'] or [])
    offsets = list(p['offsets_m'] or [])
    if body_ids and len(body_ids) != len(files):
        raise ValueError(f'body_ids has {len(body_ids)} entries for {len(files)} files')
    if offsets and len(offsets) != 3 * len(files):
        raise ValueError(f'offsets_m has {len(offsets)} values; expected 3 per file '
                         f'({3 * len(files)})')
    sources = []
    for index, name in enumerate(files):
        path = _resolve(name)
        offset = offsets[3 * index:3 * index + 3] if offsets else (0.0, 0.0, 0.0)
        if not path.exists():
            raise FileNotFoundError(f'replay file not found: {name}')
        if bag.is_bag(path):
            samples = bag.read_skeleton_bag(path, p['bag_topic'] or None)
            sources.extend(sources_from_samples(samples, offset))
        else:
            options = RecordingOptions(fps=p['fps'], asf_path=p['asf_path'])
            recording = read_user_recording(path, options, OPTION_NAMES)
            logger.info(f'{path.name}: {describe_rate(recording)}')
            body_id = body_ids[index] if body_ids else str(index)
            sources.append(source_from_recording(recording, body_id, p['frame_id'], offset,
                                                 p['publish_fps']))
    if len({s.body_id for s in sources}) != len(sources):
        raise ValueError(f'body ids repeat: {[s.body_id for s in sources]}; set body_ids')
    return sources


def main(args=None) -> int:
    """Run the replay node until SIGINT, SIGTERM or the end (exit_when_done): exit 0; else 1."""
    return run_node(ReplayNode, 'motionte_replay', (OSError, ValueError), args)


if __name__ == '__main__':
    sys.exit(main())
