# The paper's expeize (examples/paper/README.md has its d run.
# Run: ./examples/paper/run.sh (README.md there): simulate with -j 4 (7 min 48 s here), then
# every measure, the figures and rep: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, local_damping: 0.1, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 1.0e-3, steps: 2000000}
  - {name: biaxial,  {xx: initial}, steps: 200000}
output: {trajectory: biaxial.h5, thermo: biaxial.csv, thermo_every: 1000, frames_every: 10000, rate_interval: 100, checkpoint_every: 20000}
