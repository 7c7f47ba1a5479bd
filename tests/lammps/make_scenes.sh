#!/usr/bin/env bash
# Runs the Debian LAMMPS on the test scenes in OUTDIR (a few seconds in all).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out=$1
mkdir -p "$out"
cd "$out"
rm -f ./*.dump ./*.gz ./*.gpidx ./*.log
for scene in gran2d gran3d_tri; do
  lmp -in "$here/$scene.in" -log "$scene.log" -screen none
done
gzip -k gran3d.atoms.dump
# The same 2D atoms as one file per frame, as "dump ... gran2d.*.dump" writes them.
awk '/^ITEM: TIMESTEP/ {getline step; f = sprintf("seq.%s.dump", step); print "ITEM: TIMESTEP" > f; print step > f; next} {print > f}' gran2d.atoms.dump
