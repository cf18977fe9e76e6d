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

"""The `motionte` command: dispatches to each subcommand's own `main(argv)`."""

import importlib
import sys

# subcommand -> (module with main(argv), one-line help).  Modules are imported
# only when their command runs, so `motionte data show` never imports torch.
COMMANDS = {
    'data': ('motionte_ros.data.cli', 'build or inspect datasets (data build | data show)'),
    'train': ('motionte_ros.train', 'train a model from a YAML config'),
    'evaluate': ('motionte_ros.evaluate', 'score checkpoints and baselines (MPJPE per horizon)'),
    'benchmark': ('motionte_ros.benchmarks.cli',
                  'regenerate a benchmark table (benchmark ours | cmu | h36m)'),
    'bag': ('motionte_ros.bag', 'write recordings to rosbag2 files (bag export)'),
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
    return int(module.main(argv[1:]) or 0)


if __name__ == '__main__':
    sys.exit(main())
