#!/usr/bin/env bash
# Runs Debian's LIGGGHTS on the test scenes in OUTDIR: the contact compute with all keywords
# in the documented order, the same reversed, and one with a few keywords; and an oblique
# Hertz collision, elastic and damped (about 4 s in all).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out=$1
mkdir -p "$out"
cd "$out"
rm -f ./*.dump ./*.gpidx ./*.log
# Column counts of compute pair/gran/local's keywords (history: 3 for tangential history).
declare -A size=([pos]=6 [vel]=6 [id]=3 [force]=3 [force_normal]=3 [force_tangential]=3
  [torque]=3 [history]=3 [contactArea]=1 [contactPoint]=3 [delta]=1)
run() {
  local name=$1 kw=$2 n=0 cols=""
  for k in $kw; do n=$((n + size[$k])); done
  for ((q = 1; q <= n; q++)); do cols="$cols c_cp[$q]"; done
  liggghts -in "$here/gran3d.in" -log "$name.log" -screen none \
    -var kw "$kw" -var out "$name" -var cols "$cols"
}
run all "pos vel id force force_normal force_tangential torque history contactArea contactPoint delta"
run reversed "delta contactPoint contactArea history torque force_tangential force_normal force id vel pos"
run some "force id delta"
# An oblique collision of two Hertz spheres, elastic and damped (tests/hertz_liggghts_test.cpp).
for e in 1.0 0.5; do
  liggghts -in "$here/hertz_pair.in" -log "hertz_pair_$e.log" -screen none \
    -var restitution "$e" -var out "hertz_pair_$e"
done
