# The paper's stress statements against the readings of particle_stress's definitions
# (examples/paper/README.md, "Stress alignment: which reading"): one node per reading on the
# paper trajectory of ./run.sh. Run from the repository root, then tabulate:
#   build/granpipe run examples/paper/stress_readings.yaml -j 2
#   /usr/bin/python3 examples/paper/stress_readings.py results/paper/stress_readings
source:
  format: h5md
  path: ../../results/paper/biaxial.h5   # relative to this file
  rates: finite_difference               # not used by the stress; kept so that the frames
  rate_interval: 100                     # are those of pipeline.yaml (each with its rate pair)
nodes:
  coordination: {plugin: coordination, params: {min_contacts: 2}}
  space_cells: {plugin: delaunay_cells, inputs: {coordination: coordination.particles}}
  full: {plugin: particle_stress, inputs: {coordination: coordination.particles}}
  deviatoric:
    plugin: particle_stress
    inputs: {coordination: coordination.particles}
    params: {compare: deviatoric}
  symmetric:
    plugin: particle_stress
    inputs: {coordination: coordination.particles}
    params: {symmetric: true}
  independent:
    plugin: particle_stress
    inputs: {coordination: coordination.particles}
    params: {inner_product: independent}
  deviatoric_symmetric_independent:
    plugin: particle_stress
    inputs: {coordination: coordination.particles}
    params: {compare: deviatoric, symmetric: true, inner_product: independent}
  laguerre:
    plugin: particle_stress
    inputs: {coordination: coordination.particles, laguerre: space_cells.particles}
    params: {area: laguerre}
  laguerre_deviatoric:
    plugin: particle_stress
    inputs: {coordination: coordination.particles, laguerre: space_cells.particles}
    params: {area: laguerre, compare: deviatoric}
  half_branch:
    plugin: particle_stress
    inputs: {coordination: coordination.particles}
    params: {lever: half_branch}
  with_contacts:   # no coordination: statistics over every particle with a contact
    plugin: particle_stress
output:
  dir: results/paper/stress_readings
  want: [full, deviatoric, symmetric, independent, deviatoric_symmetric_independent, laguerre,
         laguerre_deviatoric, half_branch, with_contacts]
