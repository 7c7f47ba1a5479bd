#!/usr/bin/env bash
# Runs a small 2D granular scene with Debian's LAMMPS (lmp), then reanalyses its dumps.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
if [ ! -f "$here/gran2d.atoms.dump" ]; then
  (cd "$here" && lmp -in gran2d.in -log gran2d.log -screen none)
fi
cd "$root"
"${GRANPIPE_BUILD:-$root/build}/granpipe" run examples/lammps_reanalysis/pipeline.yaml "$@"
