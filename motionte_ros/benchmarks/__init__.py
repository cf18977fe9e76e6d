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
Prediction benchmarks: one module per protocol, each with `run(...)` and `main(argv)`.

- ours.py: the package's own protocol (CMU data at 60 Hz, standard 24-joint body,
  subject-disjoint test split), scored by evaluate.py on `motionte train` checkpoints.
- cmu_benchmark.py: the 8-action CMU exp-map benchmark as LTD / MSR-GCN score it.
- h36m.py: Human3.6M as LTD / MSR-GCN / siMLPe score it, and the paper's
  cross-dataset test (a CMU-trained checkpoint scored on every H3.6M subject).

`motionte benchmark ours|cmu|h36m ...` runs them (see docs/benchmarks.md).
"""
