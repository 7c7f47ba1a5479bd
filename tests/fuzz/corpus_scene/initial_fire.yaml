initial: {from: packing.data, frame: -1, format: lammps_data}
particles: {dimension: 2}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7}
stages:
  - {name: c, type: compaction, friction: 0.0, relaxation: fire, fire_max_step: 0.5, mean_stress: 5.0e-4, unbalanced: 1.0e-4, steps: 1000}
  - {name: shear, strain: {yy: -0.001}, stress: {xx: initial}, steps: 200}
output: {trajectory: out.h5, frames_every: 100, rate_interval: 10}
