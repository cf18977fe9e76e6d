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

"""The standard ament copyright check; skips where ament_copyright is not installed."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    try:
        from ament_copyright.main import main
    except ImportError:
        pytest.skip('ament_copyright is not on PyPI; this check runs on a ROS distro')
    rc = main(argv=[str(REPO / d) for d in ('motionte_ros', 'test', 'bench', 'launch')
                    if (REPO / d).exists()] + ['--exclude', str(REPO / 'test' / 'fixtures')])
    assert rc == 0, 'Found errors'
