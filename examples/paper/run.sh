#!/usr/bin/env bash
# The paper end to end (README.md here): simulate the full-size biaxial test with 2 threads
# (under a minute here; resumes from its last checkpoint if a previous run was stopped), then every
# measure, the figures, report.html. Results in results/paper/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="${GRANPIPE_BUILD:-$root/build}"
cd "$root"
if [ ! -f results/paper/biaxial.h5 ]; then
  resume=()
  [ -f results/paper/biaxial.h5.checkpoint ] && resume=(--resume)
  "$bin/granpipe" simulate examples/paper/biaxial.yaml --out results/paper -j 2 "${resume[@]}"
fi
"$bin/granpipe" run examples/paper/pipeline.yaml -j 2 "$@"
echo "open results/paper/analysis/report.html"
