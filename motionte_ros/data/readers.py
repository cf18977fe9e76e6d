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
One entry point for every motion file format: `read_recording(path, **options)`.

`read_user_recording(path, RecordingOptions(...))` is the one the commands,
the demo and the replay node use for a user's file: the frame rate and ASF
a user can give, and errors that name the option the caller offers for them.

.amc -> asf_amc, .bvh -> bvh, .skeleton -> kinect_v2 (NTU RGB+D); .txt,
.json and .csv are told apart by content: DeepMimic clips are JSON (first
character '{'), Human3.6M exp-map files have 99 comma-separated values a
line, the CMU exp-map benchmark 117, a Kinect v2 CSV 101 (RelativeTime and
25 joints of x, y, z, state).
Readers of other engineers' formats are imported only when used.
"""

from dataclasses import dataclass, replace
import importlib
from pathlib import Path
from typing import Dict

from motionte_ros.data.recording import MissingOptionError, MotionFileError, Recording

H36M_VALUES_PER_FRAME = 99
CMU_EXPMAP_VALUES_PER_FRAME = 117
KINECT_CSV_VALUES_PER_FRAME = 101

# format -> (module, function) of its reader.
READERS = {
    'amc': ('motionte_ros.data.asf_amc', 'read_asf_amc'),
    'bvh': ('motionte_ros.data.bvh', 'read_bvh'),
    'h36m': ('motionte_ros.data.h36m', 'read_h36m_expmap'),
    'cmu_expmap': ('motionte_ros.data.cmu_expmap', 'read_cmu_expmap'),
    'deepmimic': ('motionte_ros.data.deepmimic', 'read_deepmimic'),
    'kinect_csv': ('motionte_ros.data.kinect_v2', 'read_kinect_csv'),
    'ntu_skeleton': ('motionte_ros.data.kinect_v2', 'read_ntu_skeleton'),
}


def detect_format(path) -> str:
    """Name the format of a motion file (a key of READERS) from its extension and content."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == '.amc':
        return 'amc'
    if suffix == '.bvh':
        return 'bvh'
    if suffix == '.skeleton':
        return 'ntu_skeleton'
    if suffix not in ('.txt', '.json', '.csv'):
        raise MotionFileError(path, None, f'unknown motion file type {suffix!r}; expected '
                                          f'.amc, .bvh, .skeleton, .txt, .json or .csv')
    try:
        with path.open(errors='replace') as f:
            head = f.read(65536)
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read file ({e})')
    text = head.lstrip()
    if text.startswith('{'):
        return 'deepmimic'
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines:
        raise MotionFileError(path, 1, 'empty file; expected motion data')
    count = len(lines[0].strip().rstrip(',').split(','))
    if count == H36M_VALUES_PER_FRAME:
        return 'h36m'
    if count == CMU_EXPMAP_VALUES_PER_FRAME:
        return 'cmu_expmap'
    if count == KINECT_CSV_VALUES_PER_FRAME:
        return 'kinect_csv'
    raise MotionFileError(path, 1, f'{count} comma-separated values; expected '
                                   f'{H36M_VALUES_PER_FRAME} (Human3.6M exp-map), '
                                   f'{CMU_EXPMAP_VALUES_PER_FRAME} (CMU exp-map), '
                                   f'{KINECT_CSV_VALUES_PER_FRAME} (Kinect v2 CSV) or a '
                                   f'DeepMimic JSON clip')


def read_recording(path, **options) -> Recording:
    """Read any supported motion file onto the standard body; options go to its reader."""
    module_name, function = READERS[detect_format(path)]
    reader = getattr(importlib.import_module(module_name), function)
    return reader(path, **options)


@dataclass(frozen=True)
class RecordingOptions:
    """What a user can tell the readers about a file the CMU index does not know."""

    # The file's frame rate, Hz; 0: the CMU index, else the BVH header's Frame Time
    # (when plausible), else the format's own rate (AMC: 120 Hz).
    fps: float = 0.0
    # ASF skeleton for .amc files (ignored for other formats); '': the one the CMU
    # index names, else SS.asf beside the AMC.
    asf_path: str = ''

    def __post_init__(self):
        """Reject a negative rate where the options are made."""
        if not self.fps >= 0:
            raise ValueError(f'fps must be >= 0 (0: from the file or the CMU index), '
                             f'got {self.fps}')


# How the `motionte` commands and the demo name the options.
COMMAND_OPTION_NAMES = {'fps': '--fps', 'asf_path': '--asf'}


def read_user_recording(path, options: RecordingOptions = RecordingOptions(),
                        option_names: Dict[str, str] = COMMAND_OPTION_NAMES) -> Recording:
    """
    Read a user's motion file with the frame rate and ASF they gave, if any.

    A file that needs one of them raises MotionFileError naming it as
    `option_names` does (the commands' --fps / --asf, a node's parameters).
    The recording's `fps_source` says where its rate came from.
    """
    fmt = detect_format(path)
    kwargs = {}
    if options.fps > 0:
        kwargs['fps'] = options.fps
    if options.asf_path and fmt == 'amc':
        kwargs['asf_path'] = options.asf_path
    try:
        recording = read_recording(path, **kwargs)
    except MissingOptionError as e:
        raise e.with_option_name(option_names.get(e.option, e.option)) from None
    if options.fps > 0:
        where = option_names.get('fps', 'fps')
        return replace(recording, fps_source=f'{where} {options.fps:g}')
    if not recording.fps_source:
        return replace(recording, fps_source=f"the {fmt} format's rate")
    return recording


def describe_rate(recording: Recording) -> str:
    """Return e.g. '120 Hz from the CMU index' for a log line."""
    return f'frame rate {recording.fps:g} Hz from {recording.fps_source or "the reader"}'


def _positive_fps(text: str) -> float:
    """Parse --fps: a rate in Hz above zero."""
    import argparse
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not value > 0:
        raise argparse.ArgumentTypeError(f'expected a frame rate in Hz above 0, got {text!r}')
    return value


def add_recording_options(parser) -> None:
    """Add --fps and --asf (RecordingOptions) to an argparse parser that reads motion files."""
    parser.add_argument('--fps', type=_positive_fps, default=None, metavar='HZ',
                        help="the file's frame rate (default: the CMU index, else the BVH "
                             "header's Frame Time, else 120 Hz for AMC)")
    parser.add_argument('--asf', default='', metavar='PATH',
                        help='ASF skeleton for an .amc file (default: the one the CMU index '
                             'names, else SS.asf beside it)')


def recording_options(args) -> RecordingOptions:
    """Return the RecordingOptions of arguments parsed with add_recording_options."""
    return RecordingOptions(fps=args.fps or 0.0, asf_path=args.asf)
