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

"""`motionte benchmark ours|cmu|h36m ...`: dispatch to a protocol module's `main(argv)`."""

import importlib
import sys

# protocol -> (module with main(argv), one-line help)
PROTOCOLS = {
    'ours': ('motionte_ros.benchmarks.ours', 'CMU at 60 Hz, standard body, subject-disjoint'),
    'cmu': ('motionte_ros.benchmarks.cmu_benchmark', 'the 8-action CMU exp-map benchmark'),
    'h36m': ('motionte_ros.benchmarks.h36m', 'Human3.6M (S5) and the cross-dataset test'),
}


def main(argv=None) -> int:
    """Run `motionte benchmark <protocol> ...`."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in PROTOCOLS:
        print('usage: motionte benchmark <protocol> [options]\n\nprotocols:')
        for name, (_, summary) in PROTOCOLS.items():
            print(f'  {name:6s} {summary}')
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    return int(importlib.import_module(PROTOCOLS[argv[0]][0]).main(argv[1:]) or 0)
