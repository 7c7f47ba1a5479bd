# The paper's experiment at full size (examples/paper/README.md has its numbers):
# 10,816 polydisperse disks (diameters uniform in 0.56-1.7 x the mean) from a random sparse
# start, frictionless isotropic compaction to a mean stress of 1e-3 kn, then biaxial
# compression with friction 0.5 and kt = kn to eps_yy = -0.01 at constant sigma_xx.
# The paper says 5e-4 kn, but also a mean overlap of about 9e-4 D and n 3.95, which the
# linear law puts at 1e-3 kn of our sigma = (1/A) sum f (x) l; compacted to 5e-4 kn the
# packing has half the overlap and n 3.85 (README.md there, "Where we disagree").
# The compaction comes to rest by FIRE (relaxation: fire; sim/README.md) to the paper's
# unbalanced-force ratio of 1e-4. The paper's shear kept the imbalance below 1e-4 on average;
# here that takes 900,000 steps at 0.8 of the critical step (an eighteenth of the loading
# rate of 200,000 steps at 0.2; sim/README.md "Towards the paper's quasi-static quality" has
# the measured table: 600,000 steps gave 1.17e-4 and 700,000 1.12e-4, 200,000 at 0.2 1.34e-3).
# A frame every 45,000 steps (every delta eps_yy = -0.0005), each with its rate pair 450
# steps later: the paper's strain increment of 100 steps in 200,000.
# Checkpoints every 50,000 steps: --resume continues a stopped run.
# Run: ./examples/paper/run.sh (README.md there): simulate with -j 2, then every measure,
# the figures and report.html with every statistic's interval.
particles: {count: 10816, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 1, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0}
time_step: 0.8
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, mean_stress: 1.0e-3, tolerance: 0.02, unbalanced: 1.0e-4, steps: 2000000}
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, steps: 900000}
output: {trajectory: biaxial.h5, thermo: biaxial.csv, thermo_every: 1000, frames_every: 45000, rate_interval: 450, checkpoint_every: 50000}
