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
rosbag2 files (mcap or sqlite3) of Skeleton messages, read and written with `rosbags`.

No ROS installation is needed: the Skeleton type is registered with rosbags
from the package's own msg/Skeleton.msg.  `motionte bag export RECORDING
--out BAG` writes any recording the data layer reads, so it can be played
with `ros2 bag play BAG` (metadata version 8: Jazzy and later).
"""

import argparse
from pathlib import Path
from typing import Iterable, List, Optional, Sequence

from motionte_ros import paths
from motionte_ros.cli import report_user_error, user_errors
from motionte_ros.data.readers import add_recording_options, describe_rate
from motionte_ros.data.readers import read_user_recording, recording_options
from motionte_ros.data.recording import Recording
from motionte_ros.tools.replay import NS_PER_S, ReplaySchedule, ReplaySettings, SkeletonSample
from motionte_ros.tools.replay import source_from_recording
import numpy as np

SKELETON_TYPE = 'motionte_ros/msg/Skeleton'
DEFAULT_TOPIC = '/skeletons'
FORMATS = ('mcap', 'sqlite3')
BAG_VERSION = 8   # rosbag2 metadata version read by Jazzy and later
# The fields of msg/Skeleton.msg, for a pip install without the msg folder
# (test_bag.py checks they match the file).
SKELETON_FIELDS = ('std_msgs/Header header', 'string body_id', 'string[] joint_names',
                   'geometry_msgs/Point[] positions', 'float32[] confidence')


def skeleton_msg_path() -> Optional[Path]:
    """Return the path of msg/Skeleton.msg (installed share/, then the source tree), or None."""
    return paths.find_file('msg/Skeleton.msg')


def skeleton_definition() -> str:
    """Return the Skeleton message definition: the .msg file, else its fields."""
    path = skeleton_msg_path()
    return path.read_text() if path is not None else '\n'.join(SKELETON_FIELDS) + '\n'


def typestore():
    """Return a rosbags typestore that knows the ROS 2 types and motionte_ros/msg/Skeleton."""
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    store = get_typestore(Stores.ROS2_KILTED)
    store.register(get_types_from_msg(skeleton_definition(), SKELETON_TYPE))
    return store


def _bag_dir(path) -> Path:
    """Accept a bag folder or the .mcap/.db3 file inside it."""
    path = Path(path)
    if path.is_file() and (path.parent / 'metadata.yaml').is_file():
        return path.parent
    return path


def write_skeleton_bag(path, samples: Iterable[SkeletonSample], fmt: str = 'mcap',
                       topic: str = DEFAULT_TOPIC) -> int:
    """Write samples as Skeleton messages (log time = stamp) to a new bag; return the count."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    if fmt not in FORMATS:
        raise ValueError(f'unknown bag format {fmt!r}; expected one of {FORMATS}')
    path = Path(path)
    if path.exists():
        raise FileExistsError(f'{path} exists; rosbag2 writes a new folder')
    store = typestore()
    types = store.types
    msg_type = types[SKELETON_TYPE]
    header_type, time_type = types['std_msgs/msg/Header'], types['builtin_interfaces/msg/Time']
    point_type = types['geometry_msgs/msg/Point']
    plugin = StoragePlugin.MCAP if fmt == 'mcap' else StoragePlugin.SQLITE3
    count = 0
    with Writer(path, version=BAG_VERSION, storage_plugin=plugin) as writer:
        connection = writer.add_connection(topic, SKELETON_TYPE, typestore=store)
        for sample in samples:
            sec, nanosec = divmod(int(sample.stamp_ns), NS_PER_S)
            confidence = np.zeros(0, np.float32) if sample.confidence is None \
                else np.asarray(sample.confidence, dtype=np.float32)
            msg = msg_type(
                header=header_type(stamp=time_type(sec=sec, nanosec=nanosec),
                                   frame_id=sample.frame_id),
                body_id=sample.body_id, joint_names=list(sample.joint_names),
                positions=[point_type(x=x, y=y, z=z)
                           for x, y, z in np.asarray(sample.positions_m, np.float64).tolist()],
                confidence=confidence)
            writer.write(connection, int(sample.stamp_ns), store.serialize_cdr(msg,
                                                                               SKELETON_TYPE))
            count += 1
    return count


def read_skeleton_bag(path, topic: Optional[str] = None) -> List[SkeletonSample]:
    """Read every Skeleton message of a bag (mcap or sqlite3), in log-time order."""
    from rosbags.rosbag2 import Reader
    path = _bag_dir(path)
    if not (path / 'metadata.yaml').is_file():
        raise ValueError(f'{path}: not a rosbag2 folder (no metadata.yaml)')
    store = typestore()
    samples = []
    with Reader(path) as reader:
        connections = [c for c in reader.connections if c.msgtype == SKELETON_TYPE
                       and (topic is None or c.topic == topic)]
        if not connections:
            found = sorted({f'{c.topic} ({c.msgtype})' for c in reader.connections})
            raise ValueError(f'{path}: no {SKELETON_TYPE} messages'
                             f'{" on " + topic if topic else ""}; the bag has {found}')
        for connection, _, raw in reader.messages(connections=connections):
            msg = store.deserialize_cdr(raw, connection.msgtype)
            positions = np.array([(p.x, p.y, p.z) for p in msg.positions],
                                 dtype=np.float64).reshape(-1, 3)
            confidence = np.asarray(msg.confidence, dtype=np.float32)
            samples.append(SkeletonSample(
                stamp_ns=int(msg.header.stamp.sec) * NS_PER_S + int(msg.header.stamp.nanosec),
                frame_id=msg.header.frame_id, body_id=msg.body_id,
                joint_names=tuple(msg.joint_names), positions_m=positions,
                confidence=confidence.copy() if confidence.size else None))
    return samples


def is_bag(path) -> bool:
    """Return True if `path` is a rosbag2 folder or the storage file inside one."""
    return (_bag_dir(path) / 'metadata.yaml').is_file()


def recording_samples(recording: Recording, body_id: str = '0', frame_id: str = 'world',
                      start_ns: int = 0, offset_m: Sequence[float] = (0.0, 0.0, 0.0),
                      publish_fps: float = 0.0) -> List[SkeletonSample]:
    """Return the samples a one-pass replay of `recording` publishes, stamped from start_ns."""
    source = source_from_recording(recording, body_id, frame_id, offset_m, publish_fps)
    schedule = ReplaySchedule([source], ReplaySettings(), start_stamp_ns=start_ns)
    return schedule.due(source.period_ns)


def export_recording(recording: Recording, out, fmt: str = 'mcap', topic: str = DEFAULT_TOPIC,
                     body_id: str = '0', frame_id: str = 'world', start_ns: int = 0,
                     publish_fps: float = 0.0) -> int:
    """Write a recording to a new Skeleton bag; return the number of messages."""
    return write_skeleton_bag(out, recording_samples(recording, body_id, frame_id, start_ns,
                                                     publish_fps=publish_fps), fmt, topic)


def main(argv=None) -> int:
    """Run `motionte bag export RECORDING --out BAG [--format mcap|sqlite3]`."""
    parser = argparse.ArgumentParser(prog='motionte bag', description=__doc__.split('\n')[1])
    commands = parser.add_subparsers(dest='command', required=True)
    export = commands.add_parser('export', help='write a recording to a Skeleton bag')
    export.add_argument('recording', help='any motion file the data layer reads')
    export.add_argument('--out', required=True, help='bag folder to create')
    export.add_argument('--format', choices=FORMATS, default='mcap')
    export.add_argument('--topic', default=DEFAULT_TOPIC)
    export.add_argument('--body-id', default='0')
    export.add_argument('--frame-id', default='world')
    export.add_argument('--start-s', type=float, default=0.0,
                        help='stamp of the first frame, seconds since the epoch')
    export.add_argument('--publish-fps', type=float, default=0.0,
                        help="resample to this rate (default: the recording's own)")
    add_recording_options(export)
    info = commands.add_parser('info', help='summarise the Skeleton messages of a bag')
    info.add_argument('bag')
    args = parser.parse_args(argv)
    try:
        if args.command == 'export':
            recording = read_user_recording(args.recording, recording_options(args))
            print(f'{args.recording}: {describe_rate(recording)}')
            count = export_recording(recording, args.out, args.format, args.topic, args.body_id,
                                     args.frame_id, int(round(args.start_s * NS_PER_S)),
                                     args.publish_fps)
            print(f'wrote {count} Skeleton messages ({recording.name}, '
                  f'{recording.duration_s:.2f} s) to {args.out} [{args.format}] '
                  f'on {args.topic}')
        else:
            samples = read_skeleton_bag(args.bag)
            print(f'{"body":>8s} {"frames":>7s} {"joints":>6s} {"duration_s":>10s}  frame_id')
            for body in dict.fromkeys(s.body_id for s in samples):
                mine = [s for s in samples if s.body_id == body]
                span = (mine[-1].stamp_ns - mine[0].stamp_ns) / NS_PER_S
                print(f'{body:>8s} {len(mine):7d} {len(mine[0].joint_names):6d} '
                      f'{span:10.3f}  {mine[0].frame_id}')
    except user_errors() as e:
        return report_user_error('motionte bag', e)
    return 0
