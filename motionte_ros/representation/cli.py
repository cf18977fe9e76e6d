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

"""`motionte represent <experiment> ...`: dispatches to each experiment's `main(argv)`."""

import importlib
import sys

# experiment -> (module with main(argv), one-line help); imported only when run.
EXPERIMENTS = {
    'classify': ('motionte_ros.representation.classification',
                 'action classification from layer features (Table 1)'),
    'limbs': ('motionte_ros.representation.missing_limbs',
              'prediction error with one limb missing (Table 3)'),
    'pictures': ('motionte_ros.representation.pictures',
                 'unit averages, latent trajectories, forecast filmstrips (Figs 1, 3, 4)'),
    'finetune': ('motionte_ros.representation.finetune',
                 'fine-tune an encoder on one action (H-TE-F), errors before/after'),
    'calibrate': ('motionte_ros.representation.calibration',
                  'coverage of Monte-Carlo dropout uncertainty; fit a per-frame scale'),
}


def main(argv=None) -> int:
    """Run `motionte represent <experiment> ...`."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ('-h', '--help') or argv[0] not in EXPERIMENTS:
        print('usage: motionte represent <experiment> [options]\n\nexperiments:')
        for name, (_, summary) in EXPERIMENTS.items():
            print(f'  {name:10s} {summary}')
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    module = importlib.import_module(EXPERIMENTS[argv[0]][0])
    return int(module.main(argv[1:]) or 0)


if __name__ == '__main__':
    sys.exit(main())
