# A quasi-static shear: FIRE to rest after every 50 loading steps (sim/README.md "Quasi-static loading").
particles: {count: 60, dimension: 2, seed: 3, solid_fraction: 0.4}
material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7}
stages:
  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, mean_stress: 5.0e-4, tolerance: 0.02, unbalanced: 1.0e-3, steps: 100000}
  - {name: shear, strain: {yy: -0.002}, stress: {xx: initial}, steps: 500, relax_every: 50, unbalanced: 1.0e-4, tolerance: 0.01, relaxation: fire, fire_max_step: 0.8, relax_limit: 2000}
output: {thermo_every: 50, frames_every: 250, rate_interval: 50}
