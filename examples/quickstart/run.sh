#!/usr/bin/env bash
# The quickstart: simulate the small biaxial test if its trajectory is not there yet, then run
# every measure on it.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="${GRANPIPE_BUILD:-$root/build}"
if [ ! -f "$here/trajectory.h5" ]; then
  # 1,000 polydisperse disks, the paper's protocol (about 6 s).
  # A run that was stopped continues from its last checkpoint.
  resume=()
  [ -f "$here/trajectory.h5.checkpoint" ] && resume=(--resume)
  "$bin/granpipe" simulate "$here/scene.yaml" --out "$here" "${resume[@]}"
fi
cd "$root"
"$bin/granpipe" run examples/quickstart/pipeline.yaml "$@"
