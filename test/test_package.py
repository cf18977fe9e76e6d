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

"""The package builds from its tracked sources: set-up, CMake, colcon and pip paths."""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree
import zipfile

import pytest

REPO = Path(__file__).resolve().parents[1]
VENV = Path(sys.prefix)
VERSION = ElementTree.parse(REPO / 'package.xml').getroot().findtext('version')


def _tracked_copy(dest: Path) -> Path:
    """Copy the files git tracks (plus untracked, unignored ones) to `dest`."""
    listed = subprocess.run(
        ['git', 'ls-files', '--cached', '--others', '--exclude-standard', '-z'],
        cwd=REPO, check=True, capture_output=True).stdout.decode().split('\0')
    for name in filter(None, listed):
        source = REPO / name
        if source.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
    return dest


def _venv_env(**extra):
    env = dict(os.environ, AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV))
    env.update(extra)
    return env


@pytest.fixture(scope='module')
def source_copy(tmp_path_factory):
    if shutil.which('git') is None or not (REPO / '.git').exists():
        pytest.skip('needs a git checkout to know the tracked files')
    return _tracked_copy(tmp_path_factory.mktemp('src') / 'motionte_ros')


def test_setup_is_idempotent_and_gives_a_working_environment(tmp_path):
    script = REPO / 'scripts' / 'setup.sh'
    if not (REPO / '.venv' / 'env.sh').exists() or Path(sys.prefix) != REPO / '.venv':
        pytest.skip('runs inside the venv that scripts/setup.sh made')
    start = time.monotonic()
    out = subprocess.run(['bash', str(script)], check=True, capture_output=True, text=True)
    elapsed_s = time.monotonic() - start
    assert 'installing' not in out.stdout, out.stdout
    assert elapsed_s < 30, f'a no-change set-up took {elapsed_s:.1f} s'
    # A fresh shell with only the environment file: rclpy and the messages import.
    check = ('import rclpy; from motionte_ros.msg import MotionForecast; '
             'import motionte_ros.body.skeleton; print(MotionForecast().num_frames)')
    env = {k: v for k, v in os.environ.items()
           if k not in ('PYTHONPATH', 'LD_LIBRARY_PATH', '_ROS_WHEELS_BOOTSTRAP_COMPLETE')}
    result = subprocess.run(
        ['bash', '-c', f'. {REPO}/.venv/env.sh && python -c "{check}"'],
        cwd=tmp_path, env=env, check=True, capture_output=True, text=True)
    assert result.stdout.strip() == '0'


def test_cmake_build_of_the_tracked_sources_installs_everything(source_copy, tmp_path):
    prefix = tmp_path / 'prefix'
    build = tmp_path / 'build'
    env = _venv_env()
    subprocess.run(['cmake', '-S', str(source_copy), '-B', str(build), '-G', 'Ninja',
                    f'-DCMAKE_INSTALL_PREFIX={prefix}', '-DBUILD_TESTING=OFF',
                    f'-DPython3_EXECUTABLE={sys.executable}',
                    '-DPYTHON_INSTALL_DIR=lib/python3.11/site-packages'],
                   check=True, capture_output=True, env=env)
    subprocess.run(['cmake', '--build', str(build)], check=True, capture_output=True, env=env)
    subprocess.run(['cmake', '--install', str(build)], check=True, capture_output=True,
                   env=env)
    site = prefix / 'lib' / 'python3.11' / 'site-packages' / 'motionte_ros'
    assert (site / 'msg' / '__init__.py').exists()
    assert (site / 'body' / 'skeleton.py').exists() and (site / 'ros' / 'conversions.py').exists()
    for node in ('predictor_node', 'replay_node', 'evaluator_node', 'zone_node'):
        assert os.access(prefix / 'lib' / 'motionte_ros' / node, os.X_OK)
    assert (prefix / 'bin' / 'motionte').exists()
    assert (prefix / 'share' / 'motionte_ros' / 'package.xml').exists()
    # The installed tree alone imports the messages and the library together.
    code = ('from motionte_ros.msg import Skeleton; from motionte_ros.body import skeleton; '
            'print(len(skeleton.JOINT_NAMES))')
    result = subprocess.run(
        [sys.executable, '-c', code], cwd=tmp_path, check=True, capture_output=True,
        text=True, env=_venv_env(PYTHONPATH=str(site.parent),
                                 LD_LIBRARY_PATH=f'{prefix / "lib"}:'
                                 + os.environ.get('LD_LIBRARY_PATH', '')))
    assert result.stdout.strip() == '24'


def test_colcon_build_succeeds(source_copy, tmp_path):
    if shutil.which('colcon') is None:
        pytest.skip('colcon is not installed')
    result = subprocess.run(
        ['colcon', 'build', '--packages-select', 'motionte_ros',
         '--base-paths', str(source_copy), '--build-base', str(tmp_path / 'build'),
         '--install-base', str(tmp_path / 'install'), '--event-handlers', 'console_direct-',
         '--cmake-args', '-DBUILD_TESTING=OFF', f'-DPython3_EXECUTABLE={sys.executable}'],
        cwd=tmp_path, capture_output=True, text=True,
        env=_venv_env(COLCON_LOG_PATH=str(tmp_path / 'log')))
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert (tmp_path / 'install' / 'motionte_ros' / 'share' / 'motionte_ros'
            / 'package.xml').exists()


def test_pip_wheel_ships_the_library_and_the_motionte_command(source_copy, tmp_path):
    subprocess.run([sys.executable, '-m', 'pip', 'wheel', '--no-deps', '--no-build-isolation',
                    '-q', '-w', str(tmp_path), str(source_copy)], check=True,
                   capture_output=True)
    wheels = list(tmp_path.glob('motionte_ros-*.whl'))
    assert len(wheels) == 1 and f'-{VERSION}-' in wheels[0].name
    with zipfile.ZipFile(wheels[0]) as wheel:
        names = wheel.namelist()
        entry_points = next(n for n in names if n.endswith('entry_points.txt'))
        assert 'motionte = motionte_ros.cli:main' in wheel.read(entry_points).decode()
    assert 'motionte_ros/body/skeleton.py' in names and 'motionte_ros/cli.py' in names
