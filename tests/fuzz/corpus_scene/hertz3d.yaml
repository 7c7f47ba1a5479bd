particles: {count: 80, dimension: 3, seed: 11, solid_fraction: 0.3}
material: {model: hertz, youngs_modulus: 1.0e5, poisson_ratio: 0.3, restitution: 0.5, tangential_damping: false, friction: 0.3, local_damping: 0.3}
time_step: 0.2
stages:
  - {name: compaction, type: compaction, friction: 0.0, mean_stress: 1.0e-4, tolerance: 0.03, unbalanced: 5.0e-3, steps: 300000}
  - {name: shear, strain: {zz: -0.01}, stress: {xx: initial, yy: initial}, steps: 3000}
output: {thermo_every: 100, frames_every: 1000, rate_interval: 50}
