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

"""Labels from CMU descriptions: the leading motion decides."""

import csv
from pathlib import Path
import re

from motionte_ros.data import labels
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures'
EXPECTATIONS = FIXTURES / 'cmu' / 'label_expectations.tsv'
SHARED_CMU = Path(__file__).resolve().parents[1].parent / 'shared' / 'data' / 'cmu'


def expected_labels():
    """Return {description: expected label} from the reviewed table (a committed fixture)."""
    with open(EXPECTATIONS, newline='') as f:
        return {row['description']: row['expected']
                for row in csv.DictReader(f, delimiter='\t')}


def rule_actions(description):
    """Return the set of actions whose patterns occur anywhere in a description."""
    text = description.lower()
    return {action for pattern, action in labels._CMU_DESCRIPTION_RULES
            if re.search(pattern, text)}


def shared_descriptions():
    """Return every CMU trial description in ../shared (trial list and INDEX), or skip."""
    if not (SHARED_CMU / 'INDEX.tsv').is_file():
        pytest.skip(f'no shared CMU data at {SHARED_CMU}')
    with open(SHARED_CMU / 'cmu_trial_descriptions.csv', newline='') as f:
        found = {row['Motion Description'] for row in csv.DictReader(f)}
    with open(SHARED_CMU / 'INDEX.tsv', newline='') as f:
        # The exp-map rows describe a split, not a motion: their labels are the folders.
        found |= {row['description'] for row in csv.DictReader(f, delimiter='\t')
                  if row['format'] in ('amc', 'bvh')}
    assert len(found) > 1000, f'only {len(found)} descriptions read from {SHARED_CMU}'
    return found


@pytest.mark.parametrize('description,expected', sorted(expected_labels().items()))
def test_reviewed_descriptions_get_their_expected_label(description, expected):
    assert labels.action_from_cmu_description(description) == expected


def test_the_leading_motion_decides_not_the_rule_order():
    # 05_06: the cartwheel rule is listed first, but the description leads with dance.
    assert labels.action_from_cmu_description(
        'dance - cartwheel-like start, pirouettes, jete') == 'dancing'
    assert labels.action_from_cmu_description('cartwheel, dance') == 'cartwheel'
    assert labels.action_from_cmu_description('walk, jump') == 'walking'
    assert labels.action_from_cmu_description('jump, walk') == 'jumping'
    # A motion outside the classes leads: OTHER, whatever follows.
    assert labels.action_from_cmu_description('playground - climb, jump down') == labels.OTHER
    assert labels.action_from_cmu_description('static dance pose') == labels.OTHER
    assert labels.action_from_cmu_description('') == labels.OTHER


def test_every_shared_description_maps_and_every_ambiguous_one_is_reviewed():
    descriptions = shared_descriptions()
    allowed = set(labels.CLASS_NAMES) | {labels.OTHER}
    assert {labels.action_from_cmu_description(d) for d in descriptions} <= allowed
    expected = expected_labels()
    ambiguous = {d for d in descriptions if len(rule_actions(d)) > 1}
    unreviewed = sorted(ambiguous - set(expected))
    assert not unreviewed, ('descriptions matched by rules of more than one action, '
                            f'not in {EXPECTATIONS.name}: {unreviewed}')
    wrong = {d: (labels.action_from_cmu_description(d), expected[d])
             for d in ambiguous if labels.action_from_cmu_description(d) != expected[d]}
    assert not wrong, f'(got, expected): {wrong}'
    # Every class the CMU trials contain is reached by some description.
    reached = {labels.action_from_cmu_description(d) for d in descriptions}
    assert set(labels.CLASS_NAMES) <= reached, set(labels.CLASS_NAMES) - reached
