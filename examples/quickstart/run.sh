#!/usr/bin/env bash
# The quickstart: make the small trajectory if it is not there yet, then run the pipeline.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="${GRANPIPE_BUILD:-$root/build}"
if [ ! -f "$here/trajectory.h5" ]; then
  # 1,000 polydisperse disks: compaction to 5e-4 kn, then 10 biaxial frames to eps22 = -0.01.
  "$bin/granpipe-pack" --out "$here/trajectory.h5" --particles 1000 --seed 1 --frames 10
fi
cd "$root"
"$bin/granpipe" run examples/quickstart/pipeline.yaml "$@"
