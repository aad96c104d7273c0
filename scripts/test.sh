#!/usr/bin/env bash
# Test runner: setup (idempotent, fast when nothing changed), environment, then pytest over
# tests/ and ros2_ws/src (pytest.ini testpaths). Extra arguments go to pytest.
#   scripts/test.sh            every test (what CI runs)
#   scripts/test.sh --quick    unit tests and one paper_sim run through the graph: pytest -m
#                              'not slow or smoke' (markers in pytest.ini)
set -euo pipefail

tier=()
if [ "${1:-}" = --quick ]; then
    shift
    tier=(-m 'not slow or smoke')
fi

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh

rc=0
python -m pytest -q -ra "${tier[@]}" "$@" || rc=$?
if [ "$rc" -eq 5 ]; then
    echo '[test] error: pytest collected no tests; that counts as a failure' >&2
    exit 1
fi
exit "$rc"
