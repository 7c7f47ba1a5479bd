#!/usr/bin/env bash
# Runs Debian's LIGGGHTS on the test scene in OUTDIR: the contact compute with all keywords
# in the documented order, the same reversed, and one with a few keywords (about 3 s in all).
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
