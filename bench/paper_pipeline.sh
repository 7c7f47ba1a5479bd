#!/usr/bin/env bash
# The whole paper pipeline at paper size, timed by granpipe itself (results.h5's
# /provenance/timings, the run's closing log line): 10,816 polydisperse disks packed by
# granpipe-pack (n about 3.87, phi 0.849; made once and kept, about 7 minutes), each frame
# given a rate pair 100 steps later (rate_pairs.py), then all nine measures with -j 1.
#
# Usage: bench/paper_pipeline.sh [BUILD] [RUNS] [OLD_PLUGIN_DIR]
#   OLD_PLUGIN_DIR: plugins of another build (e.g. one plugin before a change): the runs
#   alternate between it (first on the plugin path) and BUILD's own, in one invocation.
set -euo pipefail
build=$(realpath "${1:-build}")
runs=${2:-2}
old=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
work="$build/bench_work/paper_pipeline"
mkdir -p "$work"
if [ ! -f "$work/pack.h5" ]; then
  echo "packing 10,816 disks (once; kept in $work/pack.h5)"
  "$build/granpipe-pack" -o "$work/pack.h5.tmp" -n 10816 --frames 6 --seed 5 >/dev/null 2>&1
  mv "$work/pack.h5.tmp" "$work/pack.h5"
fi
[ -f "$work/pairs.h5" ] || /usr/bin/python3 "$here/rate_pairs.py" "$work/pack.h5" "$work/pairs.h5"
cat >"$work/pipeline.yaml" <<YAML
source: {format: h5md, path: pairs.h5, rates: finite_difference, rate_interval: 100}
nodes:
  coordination: {plugin: coordination, params: {min_contacts: 2}}
  mean_field: {plugin: mean_field}
  fabric: {plugin: fabric, inputs: {graph: coordination}}
  stress: {plugin: particle_stress, inputs: {coordination: coordination.particles}}
  rotation: {plugin: rotation, inputs: {coordination: coordination.particles}, params: {sign: ccw}}
  void_cells: {plugin: void_cells, inputs: {graph: coordination}}
  space_cells: {plugin: delaunay_cells, inputs: {coordination: coordination.particles}}
  deformation: {plugin: cell_gradient, inputs: {cells: void_cells.cells, vertices: void_cells.vertices}}
  motion: {plugin: discrete_metric, inputs: {graph: coordination}, params: {rho_max: 10}}
output:
  dir: $work/out
  want: [coordination, mean_field, fabric, stress, rotation, void_cells, space_cells, deformation, motion]
  csv: false
YAML
for ((r = 1; r <= runs; r++)); do
  for side in new ${old:+old}; do
    rm -rf "$work/out"
    extra=()
    [ "$side" = old ] && extra=(--plugin-path "$old")
    "$build/granpipe" run -j 1 "${extra[@]}" "$work/pipeline.yaml" 2>&1 |
      grep -E 'time per frame|largest memory' | sed "s/^\[info\] /$side run $r: /"
  done
done
