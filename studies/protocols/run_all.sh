#!/usr/bin/env bash
# The full runs of docs/protocols.md: every line of runs.txt (name, then poregrain run
# arguments), two at a time, into runs/protocols/<name>; then `python studies/protocols/report.py`.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p runs/protocols
run_one() {
  name=$1; shift
  start=$(date +%s)
  .venv/bin/poregrain run "$@" --out "runs/protocols/$name" --overwrite --no-progress --no-figures \
    > "runs/protocols/$name.log" 2>&1 || echo "FAILED $name" >> runs/protocols/failed.txt
  echo "$name $(( $(date +%s) - start )) s" >> runs/protocols/wall_times.txt
}
export -f run_one
[ -n "${RUNS:-}" ] || rm -f runs/protocols/wall_times.txt runs/protocols/failed.txt
xargs -P "${JOBS:-2}" -L 1 bash -c 'run_one "$@"' _ < "${RUNS:-studies/protocols/runs.txt}"
