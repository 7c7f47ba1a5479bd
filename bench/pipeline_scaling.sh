#!/usr/bin/env bash
# How the whole paper pipeline's cost grows with N: bench/paper_pipeline.sh's packing (10,816
# disks with rate pairs) tiled K x K (tile_pairs.py: the periodic extension, so the same
# packing and statistics per particle), the nine measures with -j 1 at each K, every output
# written. Prints granpipe's own figures (time per frame per node, peak memory per node, the
# frame records' and results.h5's writing) and the process's wall time and peak resident
# memory, per particle.
#
# Usage: bench/pipeline_scaling.sh [BUILD] [K...]   (default K: 1 3 10, i.e. 10,816, 97,344
#   and 1,081,600 disks; two frame pairs each; the tiled files are kept in BUILD/bench_work)
set -euo pipefail
build=$(realpath "${1:-build}")
shift || true
tiles=("$@")
[ ${#tiles[@]} -gt 0 ] || tiles=(1 3 10)
here=$(cd "$(dirname "$0")" && pwd)
work="$build/bench_work/paper_pipeline"
if [ ! -f "$work/pairs.h5" ]; then
  "$here/paper_pipeline.sh" "$build" 0 >/dev/null  # makes the packing and its rate pairs
fi
for k in "${tiles[@]}"; do
  tiled="$work/tiled_$k.h5"
  [ -f "$tiled" ] || /usr/bin/python3 "$here/tile_pairs.py" "$work/pairs.h5" "$tiled" "$k" 4
  sed -e "s#path: pairs.h5#path: $tiled#" -e "s#dir: .*#dir: $work/out_tiled#" \
    "$work/pipeline.yaml" >"$work/tiled.yaml"
  n=$((10816 * k * k))
  rm -rf "$work/out_tiled"
  log="$work/tiled_$k.log"
  # The peak is granpipe's own: with -j 1 its per-node probes reset the kernel's peak, so
  # /usr/bin/time's %M would report only the peak since the last node began.
  /usr/bin/time -f "wall %e s" "$build/granpipe" run -j 1 "$work/tiled.yaml" >"$log" 2>&1
  echo "== N = $n (tiles $k x $k)"
  grep -E 'time per frame|largest memory|peak resident|assembled|wall' "$log" | sed 's/^\[info\] //'
  sed -n 's/.*peak resident memory of the process: \([0-9.e+]*\) MB.*/\1/p' "$log" |
    awk -v n="$n" '{ printf "per particle: %.0f bytes peak resident\n", $1 * 1e6 / n }'
  rm -rf "$work/out_tiled"
done
