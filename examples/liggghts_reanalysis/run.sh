#!/usr/bin/env bash
# Runs a small 3D granular scene with Debian's LIGGGHTS (the reader tests' scene, with the
# contact compute's keywords in the order the manual lists them), then reanalyses its dumps.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
if [ ! -f "$here/scene.atoms.dump" ]; then
  kw="pos vel id force force_normal force_tangential torque history contactArea contactPoint delta"
  cols=""
  for ((q = 1; q <= 35; q++)); do cols="$cols c_cp[$q]"; done  # those keywords make 35 values
  (cd "$here" && liggghts -in "$root/tests/liggghts/gran3d.in" -log scene.log -screen none \
    -var kw "$kw" -var out scene -var cols "$cols")
fi
cd "$root"
"${GRANPIPE_BUILD:-$root/build}/granpipe" run examples/liggghts_reanalysis/pipeline.yaml "$@"
