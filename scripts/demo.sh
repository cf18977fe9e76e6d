#!/usr/bin/env bash
# The one-command demo: set up, then run replay -> predictor -> evaluator as
# separate processes over DDS on the shipped CMU clip for about 10 s.  Prints
# the live forecast error per horizon and the action labels, stops every node
# with SIGTERM (checking the exit codes) and writes build/demo/demo.png.
#   bash scripts/demo.sh                    # the shipped clip
#   bash scripts/demo.sh path/to/file.bvh   # any recording the data layer reads
#   bash scripts/demo.sh path/to/bag        # a rosbag2 folder of Skeleton messages
#   bash scripts/demo.sh 16_15.bvh --fps 120          # a file the CMU index does not know
#   bash scripts/demo.sh 16_15.amc --asf 16.asf --fps 120
# Extra options go to motionte_ros.tools.demo (--duration-s, --model, --out-dir, --fps, --asf).
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$repo/scripts/setup.sh"
# shellcheck disable=SC1091
. "$repo/.venv/env.sh"
# This run's DDS traffic stays on this machine and in a domain of its own.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 1 + $$ % 100 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
cd "$repo"
# -P: import the installed package (what the nodes run), not the source tree.
exec python -P -m motionte_ros.tools.demo "$@"
