# The paper's experiment at full size (examples/paper/README.md has its numbers):
# 10,816 polydisperse disks (diameters uniform in 0.56-1.7 x the mean) from a random sparse
# start, frictionless isotropic compaction to a mean stress of 1e-3 kn, then biaxial
# compression with friction 0.5 and kt = kn to eps_yy = -0.01 at constant sigma_xx, in the
# paper's 200,000 steps.
# The paper says 5e-4 kn, but also a mean overlap of about 9e-4 D and n 3.95, which the
# linear law puts at 1e-3 kn of our sigma = (1/A) sum f (x) l; compacted to 5e-4 kn the
# packing has half the overlap and n 3.85 (README.md there, "Where we disagree").
# The compaction comes to rest by FIRE (relaxation: fire; sim/README.md) to the paper's
# unbalanced-force ratio of 1e-4. The paper's shear kept the imbalance below 1e-4 on average
# in about 200,000 steps; here the same steps do with two settings that leave the
# quasi-static result as it was (sim/README.md "Towards the paper's quasi-static quality" has
# the measured tables):
#   - contact dashpots in the shear (normal_damping 0.3, a damping ratio): they damp the
#     contacts' own ringing, which is most of the imbalance of an undamped shear;
#   - density scaling (material.min_mass 1.0): disks lighter than the mean take the mean
#     mass, so the critical step is 2.1x longer; 0.6 of it is stable with so many disks of
#     one mass (0.7 is not).
# Without them the same imbalance took 900,000 steps at 0.8 of the critical step.
# A frame every 10,000 steps (every delta eps_yy = -0.0005), each with its rate pair 100
# steps later: the paper's 100 steps.
# Checkpoints every 50,000 steps: --resume continues a stopped run.
# Run: ./examples/paper/run.sh (README.md there): simulate with -j 2, then every measure,
# the figures and report.html with every statistic's interval.
particles: {count: 10816, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 1, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0, min_mass: 1.0}
time_step: 0.6
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, mean_stress: 1.0e-3, tolerance: 0.02, unbalanced: 1.0e-4, steps: 2000000}
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, normal_damping: 0.3, steps: 200000}
output: {trajectory: biaxial.h5, thermo: biaxial.csv, thermo_every: 1000, frames_every: 10000, rate_interval: 100, checkpoint_every: 50000}
