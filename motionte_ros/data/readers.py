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

.amc -> asf_amc, .bvh -> bvh; .txt and .json are told apart by content:
DeepMimic clips are JSON (first character '{'), Human3.6M exp-map files
have 99 comma-separated values a line, the CMU exp-map benchmark 117.
Readers of other engineers' formats are imported only when used.
"""

import importlib
from pathlib import Path

from motionte_ros.data.recording import MotionFileError, Recording

H36M_VALUES_PER_FRAME = 99
CMU_EXPMAP_VALUES_PER_FRAME = 117

# format -> (module, function) of its reader.
READERS = {
    'amc': ('motionte_ros.data.asf_amc', 'read_asf_amc'),
    'bvh': ('motionte_ros.data.bvh', 'read_bvh'),
    'h36m': ('motionte_ros.data.h36m', 'read_h36m_expmap'),
    'cmu_expmap': ('motionte_ros.data.cmu_expmap', 'read_cmu_expmap'),
    'deepmimic': ('motionte_ros.data.deepmimic', 'read_deepmimic'),
}


def detect_format(path) -> str:
    """Name the format of a motion file (a key of READERS) from its extension and content."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == '.amc':
        return 'amc'
    if suffix == '.bvh':
        return 'bvh'
    if suffix not in ('.txt', '.json', '.csv'):
        raise MotionFileError(path, None, f'unknown motion file type {suffix!r}; expected '
                                          f'.amc, .bvh, .txt or .json')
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
    raise MotionFileError(path, 1, f'{count} comma-separated values; expected '
                                   f'{H36M_VALUES_PER_FRAME} (Human3.6M exp-map), '
                                   f'{CMU_EXPMAP_VALUES_PER_FRAME} (CMU exp-map) or a '
                                   f'DeepMimic JSON clip')


def read_recording(path, **options) -> Recording:
    """Read any supported motion file onto the standard body; options go to its reader."""
    module_name, function = READERS[detect_format(path)]
    reader = getattr(importlib.import_module(module_name), function)
    return reader(path, **options)
