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
The package's action classes, and the mapping of each source's labels onto them.

CMU trial descriptions, the CMU exp-map benchmark's folder names and the
DeepMimic clip names all map onto CLASS_NAMES.  Motions that fit none of the
classes (punch, swordplay, balance, ...) get OTHER; classifiers train and
report on CLASS_NAMES only.
"""

import re
from typing import Tuple

CLASS_NAMES: Tuple[str, ...] = (
    'walking', 'running', 'jumping', 'dancing', 'cartwheel',
    'basketball', 'basketball_signal', 'directing_traffic', 'soccer', 'washwindow',
)
OTHER = 'other'

# The leading motion of a description decides: of all the patterns found in
# a CMU description, the one that starts first wins ('dance - cartwheel-like
# start' is dancing, 'walk, jump' walking, 'playground - climb, jump down'
# other).  Motions outside the classes are patterns too, so a trial that starts
# with one is OTHER however it goes on.  Where two patterns start at the same
# character, the one listed first wins ('basketball signals' before
# 'basketball').
_CMU_DESCRIPTION_RULES: Tuple[Tuple[str, str], ...] = (
    (r'cartwheel', 'cartwheel'),
    (r'dance|arabesque|pirouette|\bjete', 'dancing'),
    (r'\brun(s|ning)?\b|\bjog', 'running'),
    (r'\bjump|\bhop(s|ping)?\b|\bleap', 'jumping'),
    (r'\bwalk', 'walking'),
    (r'basketball signal', 'basketball_signal'),
    (r'basketball', 'basketball'),
    (r'soccer', 'soccer'),
    (r'\b(wash|washing|clean|cleaning|wipe|wiping) ?windows?', 'washwindow'),
    (r'\bdirect(ing)? traffic', 'directing_traffic'),
    (r'\bclimb|\bpunch|\bkick|\bboxing|sword|\bbalance|\bbend|\bsquat|\byawn'
     r'|\bfists? up|\bstatic\b', OTHER),
)

_EXPMAP_FOLDERS = {
    'walking': 'walking', 'running': 'running', 'jumping': 'jumping',
    'basketball': 'basketball', 'basketball_signal': 'basketball_signal',
    'directing_traffic': 'directing_traffic', 'soccer': 'soccer', 'washwindow': 'washwindow',
}

# Human3.6M actions: only the walks are one of the classes.
_H36M_WALKS = ('walking', 'walkingdog', 'walkingtogether', 'walktogether')

_DEEPMIMIC_CLIPS = {
    'walk': 'walking', 'run': 'running', 'jump': 'jumping', 'cartwheel': 'cartwheel',
    'dance_a': 'dancing', 'dance_b': 'dancing',
}


def action_from_cmu_description(description: str) -> str:
    """Map a CMU trial description (e.g. 'run/jog') to a class name or OTHER."""
    text = description.lower()
    found = [(match.start(), order, action)
             for order, (pattern, action) in enumerate(_CMU_DESCRIPTION_RULES)
             for match in [re.search(pattern, text)] if match]
    return min(found)[2] if found else OTHER


def action_from_expmap_folder(folder: str) -> str:
    """Map a CMU exp-map benchmark action folder name to a class name."""
    if folder not in _EXPMAP_FOLDERS:
        raise ValueError(f'unknown CMU exp-map action {folder!r}; '
                         f'expected one of {sorted(_EXPMAP_FOLDERS)}')
    return _EXPMAP_FOLDERS[folder]


def action_from_deepmimic_clip(clip: str) -> str:
    """Map a DeepMimic clip name ('walk', 'humanoid3d_walk') to a class name or OTHER."""
    name = clip.lower().removeprefix('humanoid3d_')
    return _DEEPMIMIC_CLIPS.get(name, OTHER)


def action_from_h36m_action(action: str) -> str:
    """Map a Human3.6M action name ('walkingdog', 'eating') to a class name or OTHER."""
    return 'walking' if action.lower() in _H36M_WALKS else OTHER


def class_index(action: str) -> int:
    """Return the index of a class name in CLASS_NAMES (-1 for OTHER or unknown)."""
    return CLASS_NAMES.index(action) if action in CLASS_NAMES else -1
