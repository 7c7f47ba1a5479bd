# The paper's experiment at full size (examples/paper/README.md has its numbers):
# 10,816 polydisperse disks (diameters uniform in 0.56-1.7 x the mean) from a random sparse
# start, frictionless isotropic compaction to a mean stress of 5e-4 kn, then biaxial
# compression with friction 0.5 and kt = kn: eps_yy = -0.01 in 200,000 steps at constant
# sigma_xx. A frame every 10,000 steps, each with its rate pair 100 steps later.
# The compaction stops at an unbalanced-force ratio of 1e-3: with the paper's 1e-4 (and a 1%
# stress tolerance) a first run was still at 0.012 after 170,000 steps.
# The compaction damps at 0.1 (0.7 over-damps the soft modes; sim/README.md) with its own,
# frictionless time step. Checkpoints every 20,000 steps: --resume continues a stopped run.
# Run: ./examples/paper/run.sh (README.md there): simulate with -j 2 (7 min 48 s here), then
# every measure, the figures and report.html (13 s).
particles: {count: 10816, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 1, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0}
time_step: 0.2
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, local_damping: 0.1, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 1.0e-3, steps: 2000000}
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, steps: 200000}
output: {trajectory: biaxial.h5, thermo: biaxial.csv, thermo_every: 1000, frames_every: 10000, rate_interval: 100, checkpoint_every: 20000}
