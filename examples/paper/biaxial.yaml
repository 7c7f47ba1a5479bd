# The paper's experiment at full size (examples/paper/README.md has its numbers):
# 10,816 polydisperse disks (diameters uniform in 0.56-1.7 x the mean) from a random sparse
# start, frictionless isotropic compaction to a mean stress of 5e-4 kn, then biaxial
# compression with friction 0.5 and kt = kn: eps_yy = -0.01 in 200,000 steps at constant
# sigma_xx. A frame every 10,000 steps, each with its rate pair 100 steps later.
# The compaction comes to rest by FIRE (relaxation: fire; sim/README.md) to the paper's
# unbalanced-force ratio of 1e-4: 120,155 steps in 58 s here, where local damping 0.1 took
# 284,220 steps and 135 s to the same ratio, and 270,557 steps to 1e-3.
# Checkpoints every 20,000 steps: --resume continues a stopped run.
# Run: ./examples/paper/run.sh (README.md there): simulate with -j 2 (about 2 min here), then
# every measure, the figures and report.html with every statistic's interval (16 s).
particles: {count: 10816, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 1, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0}
time_step: 0.2
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 1.0e-4, steps: 2000000}
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, steps: 200000}
output: {trajectory: biaxial.h5, thermo: biaxial.csv, thermo_every: 1000, frames_every: 10000, rate_interval: 100, checkpoint_every: 20000}
