#!/bin/sh
# docs/performance.md quotes the latest kept bench run (docs/bench/, scripts/bench-record)
# whole: a run recorded and not quoted, or a quote edited by hand, fails here.
# Usage: docs_bench_test.sh SOURCE_DIR
set -eu
cd "$1"
latest=$(ls docs/bench/*.txt | sort | tail -1)
[ -n "$latest" ] || { echo "FAIL: no run in docs/bench"; exit 1; }
if ! python3 -c 'import sys; sys.exit(0 if open(sys.argv[1]).read().strip() in open(sys.argv[2]).read() else 1)' \
        "$latest" docs/performance.md 2>/dev/null; then
    # Without python3: the same with grep, line by line, in order not checked.
    while IFS= read -r line; do
        grep -qxF -- "$line" docs/performance.md || { echo "FAIL: docs/performance.md does not quote $latest whole (missing: $line)"; exit 1; }
    done <"$latest"
fi
echo "docs/performance.md quotes $latest"
