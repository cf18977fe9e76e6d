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
The `motionte` command: dispatches to each subcommand's own `main(argv)`.

A user's mistake (a wrong path, an empty folder, a file of another format,
a YAML with unknown keys) ends in one line on stderr naming what to change
and exit status 2, never a traceback; bugs still show theirs.
"""

import importlib
import sys

# subcommand -> (module with main(argv), one-line help).  Modules are imported
# only when their command runs, so `motionte data show` never imports torch.
COMMANDS = {
    'data': ('motionte_ros.data.cli', 'build or inspect datasets (data build | data show)'),
    'train': ('motionte_ros.training.train', 'train a model from a YAML config'),
    'evaluate': ('motionte_ros.training.evaluate',
                 'score checkpoints and baselines (MPJPE per horizon)'),
    'benchmark': ('motionte_ros.benchmarks.cli',
                  'regenerate a benchmark table (benchmark ours | cmu | h36m)'),
    'trajectory': ('motionte_ros.training.trajectory',
                   'fit the learned pelvis trajectory onto a checkpoint'),
    'bag': ('motionte_ros.tools.bag', 'write recordings to rosbag2 files (bag export)'),
    'classifier': ('motionte_ros.representation.action_classifier',
                   'put a calibrated action classifier with unknown onto a checkpoint'),
    'represent': ('motionte_ros.representation.cli',
                  'what the encoders learned (represent classify|limbs|pictures|finetune|'
                  'calibrate)'),
}


def main(argv=None) -> int:
    """Run `motionte <command> ...`."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ('-h', '--help') or argv[0] not in COMMANDS:
        print('usage: motionte <command> [options]\n\ncommands:')
        for name, (_, summary) in COMMANDS.items():
            print(f'  {name:10s} {summary}')
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    module = importlib.import_module(COMMANDS[argv[0]][0])
    try:
        return int(module.main(argv[1:]) or 0)
    except user_errors() as e:
        return report_user_error(f'motionte {argv[0]}', e)


def user_errors() -> tuple:
    """Return the exception types a user's input raises: files, formats, configs."""
    import yaml
    # MotionFileError, CheckpointError and config errors are ValueErrors;
    # OSError covers missing files and folders, permissions, full disks.
    return (OSError, ValueError, yaml.YAMLError)


def report_user_error(prog: str, error: BaseException) -> int:
    """Print `prog: message` as one line on stderr and return exit status 2."""
    message = ' '.join(str(error).split()) or type(error).__name__
    if isinstance(error, OSError) and error.filename and str(error.filename) not in message:
        message = f'{error.filename}: {message}'
    print(f'{prog}: {message}', file=sys.stderr)
    return 2


if __name__ == '__main__':
    sys.exit(main())
