#!/usr/bin/env bash
# The trade users make (issue "The DEM producer"): shorter runs by loading faster. Runs the
# paper's protocol on a 2,500-disk version of its scene with the shear stage to eps_yy = -0.01
# in 25k, 50k, 100k, 200k and 400k steps, then prints the wall time of each shear stage and
# the deviation from the slowest run of the stress-strain curve, of n_eff (coordination on
# the load-bearing graph) and of the unbalanced-force ratio, at common strains.
# The shear stage's wall time is the one granpipe simulate reports for the stage.
# Usage: bench/loading_rate_trade.sh [WORKDIR]   (about 20 minutes on this machine)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${GRANPIPE_BUILD:-$root/build}/granpipe"
work="${1:-/tmp/granpipe_loading_rate}"
mkdir -p "$work"
for steps in 400000 200000 100000 50000 25000; do
  d="$work/s$steps"
  mkdir -p "$d"
  cat > "$d/scene.yaml" <<SCENE
particles: {count: 2500, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 1, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0}
time_step: 0.2
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 1.0e-3, steps: 2000000}
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, steps: $steps}
output: {trajectory: t.h5, thermo: t.csv, thermo_every: $((steps / 100)), frames_every: $((steps / 10)), rate_interval: 0}
SCENE
  if [ ! -f "$d/t.h5" ]; then
    "$bin" simulate "$d/scene.yaml" --out "$d" > "$d/log.txt" 2>&1
  fi
  cat > "$d/p.yaml" <<PIPE
source: {format: h5md, path: t.h5}
nodes: {coordination: {plugin: coordination}}
output: {dir: $d/out, want: [coordination]}
PIPE
  "$bin" run -q "$d/p.yaml" > /dev/null
done
/usr/bin/python3 - "$work" <<'PY'
import csv, sys, os
work = sys.argv[1]
runs = [400000, 200000, 100000, 50000, 25000]
def load(steps):
    d = f"{work}/s{steps}"
    rows = [r for r in csv.DictReader(open(f"{d}/t.csv")) if r["stage"] == "biaxial"]
    coord = list(csv.DictReader(open(f"{d}/out/series/coordination.csv")))
    return rows, coord
def interp(xs, ys, x):
    pts = sorted(zip(xs, ys))
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 <= x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 > x0 else y0
    return float("nan")
import re
def shear_seconds(steps):
    for line in open(f"{work}/s{steps}/log.txt"):
        m = re.search(r"stage biaxial: \d+ steps in ([0-9.]+) s", line)
        if m:
            return float(m.group(1))
    return float("nan")
ref_rows, ref_coord = load(runs[0])
grid = [-0.001 * k for k in range(1, 11)]
def curve(rows):
    e = [float(r["strain_yy"]) for r in rows]
    q = [(float(r["stress_yy"]) - float(r["stress_xx"])) / 2 for r in rows]
    u = [float(r["unbalanced_force_ratio"]) for r in rows]
    return e, q, u
re_, rq, ru = curve(ref_rows)
qmax = max(abs(v) for v in rq)
ref_n = [float(r["n_eff_mean"]) for r in ref_coord][1:]
print("| shear steps | wall time of the shear stage | max |q - q_ref| / max q_ref | max |n_eff - n_eff,ref| | mean unbalanced-force ratio |")
print("| --- | --- | --- | --- | --- |")
for steps in runs:
    rows, coord = load(steps)
    e, q, u = curve(rows)
    dq = max(abs(interp(e, q, x) - interp(re_, rq, x)) for x in grid) / qmax
    n = [float(r["n_eff_mean"]) for r in coord][1:]
    dn = max(abs(a - b) for a, b in zip(n, ref_n)) if len(n) == len(ref_n) else float("nan")
    shear = shear_seconds(steps)
    print(f"| {steps:,} | {shear:.1f} s | {dq:.3f} | {dn:.3f} | {sum(u)/len(u):.2e} |")
PY
