#!/usr/bin/env bash
# The whole test suite: the Prolog rules' plunit tests, then pytest. Fails if either fails.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SWIPL="$(cat .local/swipl-path)"
status=0
shopt -s nullglob
pl_files=(tests/test_*.pl)
for file in "${pl_files[@]}"; do
    echo "plunit: $file"
    if ! "$SWIPL" -q -g 'run_tests' -t 'halt(0)' "$file" 2>&1; then
        status=1
    fi
done
# run_tests fails (and swipl exits non-zero) on a failing test; count the files for the log.
echo "plunit: ${#pl_files[@]} test files"
.venv/bin/python -m pytest "$@" || status=1
exit $status
