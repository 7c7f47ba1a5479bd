#!/usr/bin/env bash
# The speed/accuracy trade at the paper's size: the biaxial shear of 10,816 disks (the paper
# example's, sim/README.md) from one compacted packing, run
#   - at the paper's time step (0.2 of critical) in 25k, 50k, 100k, 200k and 400k steps to
#     eps_yy = -0.01 (the loading rate), and
#   - at 0.05, 0.1, 0.2, 0.4 and 0.8 of the critical step, at the paper's physical loading
#     rate (800k, 400k, 200k, 100k and 50k steps: the time step),
#   - at 0.8 of critical in 200k and 600k steps (a quarter and a twelfth of the paper's rate),
#   - quasi-static (relax_every, sim/README.md "Quasi-static loading"): FIRE brought to rest
#     (unbalanced-force ratio 1e-4) after every increment of the rate pair's strain, in 200k
#     to 50k loading steps, FIRE's longest step 0.5 or 0.8 of critical,
#   - with contact dashpots (material.normal_damping 0.3) at 0.8 of critical, and with them
#     and density scaling (material.min_mass 1.0) at 0.6, in 50k to 200k steps, against the
#     dynamic run at 900k steps without either (examples/paper/biaxial.yaml's until then),
# each with 21 frames (every delta eps_yy = -0.0005) and their rate pairs over the same strain
# increment (steps / 2000, the paper's 100 steps of 200k). Every run is analysed by
# coordination and discrete_metric (rho = 1), and compared with the slowest run of its table
# at the same strains: q = (sigma_yy - sigma_xx) / 2 (largest gap over max q_ref), n_eff,
# Mean(v.L l) at rho = 1 and the share of contacts moving against the mean field (largest
# gaps over the frames, "gap"); with the shear stage's wall time and the unbalanced-force
# ratio (mean and max over the thermo rows).
# Usage: bench/speed_accuracy_trade.sh PACKING.h5 [WORKDIR] [THREADS] [TABLES]
#   PACKING.h5: frame 0 is the start (results/paper/biaxial.h5 of examples/paper/run.sh: the
#   compacted state); WORKDIR default /tmp/granpipe_trade; THREADS default 2; TABLES a
#   comma-separated choice of rate, dt, qs, slow, damped (default all of them).
# About an hour on this machine with 2 threads (the damped table alone 7 minutes). A
# finished run is not repeated.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${GRANPIPE_BUILD:-$root/build}/granpipe"
packing="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
work="${2:-/tmp/granpipe_trade}"
threads="${3:-2}"
tables="${4:-rate,dt,qs,slow,damped}"
mkdir -p "$work"
want() { [[ ",$tables," == *",$1,"* ]]; }
run() {  # NAME TIME_STEP STEPS [STAGE_KEYS [RATE_INTERVAL [MATERIAL_KEYS]]]
  local d="$work/$1" frac="$2" steps="$3" keys="${4:-}" interval="${5:-$(($3 / 2000))}"
  local material="${6:-}"
  mkdir -p "$d"
  cat > "$d/scene.yaml" <<SCENE
initial: {from: $packing, frame: 0}
particles: {dimension: 2}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0$material}
time_step: $frac
skin: 0.1
stages:
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, steps: $steps$keys}
output: {trajectory: t.h5, thermo: t.csv, thermo_every: $((steps / 100)), frames_every: $((steps / 20)), rate_interval: $interval, checkpoint_every: 0}
SCENE
  if [ ! -f "$d/t.h5" ]; then
    "$bin" simulate "$d/scene.yaml" --out "$d" -j "$threads" > "$d/log.txt" 2>&1
  fi
  cat > "$d/p.yaml" <<PIPE
source: {format: h5md, path: t.h5, rates: finite_difference, rate_interval: $interval}
nodes:
  coordination: {plugin: coordination, params: {min_contacts: 2}}
  motion: {plugin: discrete_metric, inputs: {graph: coordination}, params: {rho_max: 1}}
output: {dir: $d/out, want: [coordination, motion]}
PIPE
  [ -f "$d/out/series/motion.csv" ] || "$bin" run -q -j "$threads" "$d/p.yaml" > /dev/null
}
if want rate || want dt || want qs || want slow; then
  for steps in 400000 200000 100000 50000 25000; do run "rate_$steps" 0.2 "$steps"; done
fi
if want dt; then
  run dt_0.05 0.05 800000
  run dt_0.1 0.1 400000
  run dt_0.4 0.4 100000
fi
if want dt || want slow; then run dt_0.8 0.8 50000; fi
# Towards the paper's imbalance (1e-4 on average in 200,000 steps): 0.8 of critical, at a
# quarter and a twelfth of the paper's rate.
if want slow || want qs; then
  run slow_0.8_200000 0.8 200000
  run slow_0.8_600000 0.8 600000
fi
qs() {  # STEPS RELAX_EVERY FIRE_MAX_STEP
  run "qs_$1_$3" 0.2 "$1" ", relax_every: $2, unbalanced: 1.0e-4, relaxation: fire, fire_max_step: $3" "$2"
}
if want qs; then
  qs 200000 100 0.5
  qs 200000 100 0.8
  qs 100000 50 0.8
  qs 50000 25 0.8
fi
# The paper's imbalance in the paper's 200,000 steps: contact dashpots damp the contacts'
# own ringing, and density scaling lengthens the step (sim/README.md, "Measured").
if want damped; then
  run slow_0.8_900000 0.8 900000
  run slow_0.8_600000 0.8 600000  # two runs without dashpots: how far apart slow runs fall
  run damped_0.8_600000 0.8 600000 "" "" ", normal_damping: 0.3"
  for steps in 200000 100000 50000; do
    run "damped_0.8_$steps" 0.8 "$steps" "" "" ", normal_damping: 0.3"
    run "scaled_0.6_$steps" 0.6 "$steps" "" "" ", normal_damping: 0.3, min_mass: 1.0"
  done
fi
/usr/bin/python3 - "$work" "$tables" <<'PY'
import csv, re, sys
work = sys.argv[1]
tables = sys.argv[2].split(",")
def load(name):
    d = f"{work}/{name}"
    rows = [r for r in csv.DictReader(open(f"{d}/t.csv")) if r["stage"] == "biaxial"]
    coord = list(csv.DictReader(open(f"{d}/out/series/coordination.csv")))
    motion = list(csv.DictReader(open(f"{d}/out/series/motion.csv")))
    secs = float("nan")
    rest = None
    for line in open(f"{d}/log.txt"):
        m = re.search(r"stage biaxial: \d+ steps in ([0-9.]+) s", line)
        if m:
            secs = float(m.group(1))
        m = re.search(r"stage biaxial: (\d+) relaxations in (\d+) steps.* ratio of ([0-9.e+-]+) "
                      r"on average, ([0-9.e+-]+) at most", line)
        if m:
            rest = (int(m.group(1)), int(m.group(2)), float(m.group(3)), float(m.group(4)))
    return rows, coord, motion, secs, rest
def interp(xs, ys, x):
    pts = sorted(zip(xs, ys))
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 <= x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 > x0 else y0
    return float("nan")
grid = [-0.001 * k for k in range(1, 11)]
def curve(rows):
    e = [float(r["strain_yy"]) for r in rows]
    q = [(float(r["stress_yy"]) - float(r["stress_xx"])) / 2 for r in rows]
    u = [float(r["unbalanced_force_ratio"]) for r in rows]
    return e, q, u
def col(table, name):
    return [float(r[name]) for r in table]
def gap(a, b):
    return max(abs(x - y) for x, y in zip(a, b)) if len(a) == len(b) else float("nan")
def table(title, names, labels, averages=False):
    ref = load(names[0])
    re_, rq, _ = curve(ref[0])
    qmax = max(abs(v) for v in rq)
    print(f"\n{title} (reference: {labels[0]})\n")
    print("| run | shear wall time | gap in q / max q_ref | gap in n_eff | "
          "gap in Mean(v.Ll), rho 1 | gap in the share against the mean, rho 1 | "
          "unbalanced-force ratio, mean / max | n_eff, end | Mean(v.Ll) rho 1, end | "
          "share against, last 10 frames: median [min, max] |" +
          (" Mean(v.Ll) rho 1 / share against, averaged over the frames after the first |"
           if averages else ""))
    print("| --- " * (11 if averages else 10) + "|")
    for name, label in zip(names, labels):
        rows, coord, motion, secs, rest = load(name)
        e, q, u = curve(rows)
        dq = max(abs(interp(e, q, x) - interp(re_, rq, x)) for x in grid) / qmax
        dn = gap(col(coord, "n_eff_mean"), col(ref[1], "n_eff_mean"))
        dp = gap(col(motion, "par_mean_rho1"), col(ref[2], "par_mean_rho1"))
        dneg = gap(col(motion, "neg_frac_rho1"), col(ref[2], "neg_frac_rho1"))
        ratio = f"{sum(u) / len(u):.2e} / {max(u):.2e}"
        if rest:  # quasi-static: the relaxations, and the ratio at rest beside the thermo's
            label += f" + {rest[1]:,} relaxing in {rest[0]:,}"
            ratio = f"at rest {rest[2]:.2e} / {rest[3]:.2e}; all rows {ratio}"
        late = sorted(col(motion, "neg_frac_rho1")[-10:])
        print(f"| {label} | {secs:.1f} s | {dq:.3f} | {dn:.3f} | {dp:.3f} | {100 * dneg:.1f} pp | "
              f"{ratio} | {col(coord, 'n_eff_mean')[-1]:.3f} | "
              f"{col(motion, 'par_mean_rho1')[-1]:.3f} | "
              f"{100 * (late[4] + late[5]) / 2:.0f}% [{100 * late[0]:.0f}, {100 * late[-1]:.0f}] |" +
              (f" {sum(col(motion, 'par_mean_rho1')[1:]) / (len(motion) - 1):.3f} / "
               f"{100 * sum(col(motion, 'neg_frac_rho1')[1:]) / (len(motion) - 1):.1f}% |"
               if averages else ""))
if "rate" in tables:
  table("Loading rate, 0.2 of the critical step",
        [f"rate_{s}" for s in (400000, 200000, 100000, 50000, 25000)],
        [f"{s:,} steps" for s in (400000, 200000, 100000, 50000, 25000)])
if "dt" in tables:
  table("Time step, the paper's loading rate",
        ["dt_0.05", "dt_0.1", "rate_200000", "dt_0.4", "dt_0.8"],
        ["0.05 (800,000 steps)", "0.1 (400,000)", "0.2 (200,000)", "0.4 (100,000)",
         "0.8 (50,000)"])
if "qs" in tables:
  table("Quasi-static (FIRE to 1e-4 after every increment), and the dynamic runs against it",
        ["qs_200000_0.8", "qs_200000_0.5", "qs_100000_0.8", "qs_50000_0.8",
         "slow_0.8_600000", "rate_400000", "rate_200000"],
        ["200,000 loading steps, FIRE 0.8", "200,000, FIRE 0.5", "100,000, FIRE 0.8",
         "50,000, FIRE 0.8", "dynamic, 0.8 of critical, 600,000", "dynamic 400,000",
         "dynamic 200,000 (the paper's)"])
if "slow" in tables:
  table("Dynamic, towards the paper's imbalance (0.8 of critical)",
        ["slow_0.8_600000", "slow_0.8_200000", "dt_0.8", "rate_200000"],
        ["600,000 steps (1/12 of the paper's rate)", "200,000 (1/4)",
         "50,000 (the paper's rate)", "0.2 of critical, 200,000 (the paper's)"])
if "damped" in tables:
  table("Contact dashpots (normal_damping 0.3) and density scaling (min_mass 1.0)",
        ["slow_0.8_900000", "slow_0.8_600000", "damped_0.8_600000"] +
        [f"{k}_{s}" for s in (200000, 100000, 50000) for k in ("damped_0.8", "scaled_0.6")],
        ["no dashpots, 0.8 of critical, 900,000 steps", "no dashpots, 600,000 steps",
         "600,000 steps, dashpots, 0.8"] +
        [f"{s} steps, {k}" for s in ("200,000", "100,000", "50,000")
         for k in ("dashpots, 0.8", "dashpots and min_mass, 0.6")], averages=True)
PY
