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
`pip install .` of the ROS-free ML library and its `motionte` command.

For researchers who train and evaluate without ROS.  The ROS package itself
is built by CMakeLists.txt (messages need ament_cmake); this file installs
the same sources minus the nodes' ROS dependencies.  One version number: the
one in package.xml.
"""

from pathlib import Path
import xml.etree.ElementTree as ElementTree

from setuptools import find_packages, setup

HERE = Path(__file__).resolve().parent
VERSION = ElementTree.parse(HERE / 'package.xml').getroot().findtext('version')

setup(
    name='motionte_ros',
    version=VERSION,
    description='Temporal encoders for human motion prediction and classification',
    license='Apache-2.0',
    python_requires='>=3.10',
    packages=find_packages(include=['motionte_ros', 'motionte_ros.*']),
    # requirements.txt pins what the venv tests; a library accepts newer releases.
    install_requires=[line.replace('==', '>=')
                      for line in (HERE / 'requirements.txt').read_text().splitlines()
                      if line and not line.startswith('#')],
    entry_points={'console_scripts': ['motionte = motionte_ros.cli:main']},
)
