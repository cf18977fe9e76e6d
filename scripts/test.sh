#!/usr/bin/env bash
# Run the whole test suite against the installed package (sets up first if needed).
# Extra arguments go to pytest, e.g. scripts/test.sh -k predictor.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$repo/scripts/setup.sh"
# shellcheck disable=SC1091
. "$repo/.venv/env.sh"
cd "$repo"
# `pytest` rather than `python -m pytest`: the package under test is the
# installed one (messages included), not the source tree on sys.path.
exec pytest -q -p no:cacheprovider test "$@"
