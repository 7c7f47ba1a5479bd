# The quickstart's scene: the paper's protocol (examples/paper/biaxial.yaml) at 1,000 disks and
# a fifth of the loading steps: compaction to 5e-4 kn, then biaxial compression to
# eps_yy = -0.01 in 40,000 steps. A frame every 4,000 steps with its rate pair 100 steps later.
# About 6 s here: build/granpipe simulate examples/quickstart/scene.yaml --out examples/quickstart
particles: {count: 1000, dimension: 2, diameter: {min: 0.56, max: 1.7}, seed: 1, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7, density: 1.0}
time_step: 0.2
skin: 0.1
stages:
  - {name: compaction, type: compaction, friction: 0.0, local_damping: 0.1, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 2.0e-3, steps: 400000}
  - {name: biaxial, strain: {yy: -0.01}, stress: {xx: initial}, steps: 40000}
output: {trajectory: trajectory.h5, thermo: thermo.csv, thermo_every: 1000, frames_every: 4000, rate_interval: 100, checkpoint_every: 20000}
