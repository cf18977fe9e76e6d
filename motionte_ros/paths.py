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
Where the package's files are: installed share/ folder, source checkout, data.

The one place that finds config files, the shipped model, message
definitions and the motion data, whether the package runs from a source
checkout, a CMake/colcon install (share/motionte_ros on AMENT_PREFIX_PATH)
or a pip install.
"""

import os
from pathlib import Path
from typing import List, Optional

PACKAGE = 'motionte_ros'
SHIPPED_MODEL_STEMS = ('default', 'h_te_cmu', 'h_te')  # preferred names, in order
TRACKER_MODEL_STEM = 'h_te_tracker'  # the shipped model for camera body trackers


def source_root() -> Optional[Path]:
    """Return the source checkout this module lives in, or None when installed."""
    root = Path(__file__).resolve().parents[1]
    return root if (root / 'package.xml').is_file() and (root / 'msg').is_dir() else None


def _prefixes() -> List[Path]:
    return [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]


def share_dirs() -> List[Path]:
    """Return the folders holding config/, models/, msg/: installed share/, then source."""
    dirs = [p / 'share' / PACKAGE for p in _prefixes() if (p / 'share' / PACKAGE).is_dir()]
    if source_root() is not None:
        dirs.append(source_root())
    return dirs


def find_file(relative: str) -> Optional[Path]:
    """Return the first share folder's `relative` file (e.g. 'config/data.yaml'), or None."""
    for folder in share_dirs():
        if (folder / relative).is_file():
            return folder / relative
    return None


def config_file(name: str) -> Path:
    """Return config/<name>; raise FileNotFoundError naming where it was looked for."""
    found = find_file(f'config/{name}')
    if found is None:
        raise FileNotFoundError(f'config/{name} not found in {share_dirs()}')
    return found


def shipped_model(tracker: bool = False) -> Optional[Path]:
    """
    Return the shipped checkpoint (models/*.pt of the first share folder with one).

    tracker: the model for a camera body tracker's input (models/h_te_tracker.pt),
    where that folder has one; otherwise, and for motion capture, the mocap model
    (the first of SHIPPED_MODEL_STEMS, else the first other file).
    """
    for folder in share_dirs():
        found = sorted((folder / 'models').glob('*.pt'))
        if found:
            named = {p.stem: p for p in found}
            if tracker and TRACKER_MODEL_STEM in named:
                return named[TRACKER_MODEL_STEM]
            for stem in SHIPPED_MODEL_STEMS:
                if stem in named:
                    return named[stem]
            others = [p for p in found if p.stem != TRACKER_MODEL_STEM]
            return (others or found)[0]
    return None


def data_root() -> Path:
    """
    Return the motion data folder: $MOTIONTE_DATA, else a `shared/data` beside the checkout.

    Looked for beside the source checkout, then beside the working directory
    and its parents, so an installed package run from the checkout finds it.
    """
    if os.environ.get('MOTIONTE_DATA'):
        return Path(os.environ['MOTIONTE_DATA'])
    candidates = []
    if source_root() is not None:
        candidates.append(source_root().parent / 'shared' / 'data')
    cwd = Path.cwd().resolve()
    candidates += [d / 'shared' / 'data' for d in (cwd, *cwd.parents)]
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    return candidates[0]
