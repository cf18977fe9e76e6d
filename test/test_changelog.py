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

"""CHANGELOG.rst follows the ROS convention and names package.xml's version."""

from pathlib import Path
import re
import xml.etree.ElementTree as ElementTree

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_changelog_has_a_dated_section_for_the_package_version():
    changelog = pytest.importorskip('catkin_pkg.changelog')
    package = ElementTree.parse(REPO / 'package.xml').getroot()
    name, version = package.findtext('name'), package.findtext('version')
    text = (REPO / 'CHANGELOG.rst').read_text()
    assert text.splitlines()[1] == f'Changelog for package {name}'
    parsed = changelog.get_changelog_from_path(str(REPO / 'CHANGELOG.rst'), name)
    sections = list(parsed.foreach_version())
    assert sections and all(date for _, date, _ in sections), sections
    assert version in [v for v, _, _ in sections]
    # Every section title is 'X.Y.Z (YYYY-MM-DD)'.
    titles = re.findall(r'^(\S.*)\n-+$', text, re.M)
    assert titles and all(re.fullmatch(r'\d+\.\d+\.\d+ \(\d{4}-\d\d-\d\d\)', t) for t in titles)
