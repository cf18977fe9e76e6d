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
The standard ament xmllint check of package.xml.

ament_xmllint validates against the schema named in package.xml, which it
downloads from download.ros.org.  On a ROS distro (ROS_DISTRO set) it runs as
is.  Offline (this machine, CI) the same file is checked without the network:
xmllint for well-formedness and catkin_pkg's parser for the format-3 rules.
"""

import os
from pathlib import Path
import shutil
import subprocess

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.xmllint
def test_xmllint():
    if shutil.which('xmllint') is None:
        pytest.skip('the xmllint program (Debian: libxml2-utils) is not installed')
    if os.environ.get('ROS_DISTRO'):
        main = pytest.importorskip('ament_xmllint.main').main
        assert main(argv=[str(REPO / 'package.xml')]) == 0, 'Found errors'
        return
    result = subprocess.run(['xmllint', '--nonet', '--noout', str(REPO / 'package.xml')],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_package_xml_follows_format_3():
    package = pytest.importorskip('catkin_pkg.package').parse_package(str(REPO))
    package.validate()
    assert package.package_format == 3 and package.name == 'motionte_ros'
    assert package.get_build_type() == 'ament_cmake'
    assert 'rosidl_interface_packages' in [g.name for g in package.member_of_groups]
