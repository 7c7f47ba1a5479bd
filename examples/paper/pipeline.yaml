# The paper: every measure on the full-size biaxial test (10,816 disks) simulated by
# granpipe simulate examples/paper/biaxial.yaml --out results/paper -j 2 (about 1 min here).
source:
  format: h5md
  path: ../../results/paper/biaxial.h5   # relative to this file
  frames: {start: 0, stop: null, step: 1}
  rates: finite_difference              # as the paper: positions differenced over the frame's
  rate_interval: 100                    # rate pair, 100 steps later (the DEM writes them)
# Every heterogeneity statistic with its 95% interval (bootstrap: 1000 replicates of a spatial
# block bootstrap, blocks 4 mean spacings wide; discrete_metric's pairs reach 10 contacts, so
# its blocks are 10 wide): about a quarter more time than without (bench/README.md).
nodes:
  coordination: {plugin: coordination, params: {min_contacts: 2, bootstrap: 1000}}
  mean_field: {plugin: mean_field}
  fabric: {plugin: fabric, inputs: {graph: coordination}, params: {bootstrap: 1000}}
  stress:
    plugin: particle_stress
    inputs: {coordination: coordination.particles}
    params: {bootstrap: 1000}
  rotation:
    plugin: rotation
    inputs: {coordination: coordination.particles}
    params: {sign: ccw, bootstrap: 1000}
  void_cells: {plugin: void_cells, inputs: {graph: coordination}, params: {bootstrap: 1000}}
  space_cells: {plugin: delaunay_cells, inputs: {coordination: coordination.particles}}
  deformation:
    plugin: cell_gradient
    inputs: {cells: void_cells.cells, vertices: void_cells.vertices}
    params: {bootstrap: 1000}
  motion:
    plugin: discrete_metric
    inputs: {graph: coordination}
    params: {rho_max: 10, bootstrap: 1000, bootstrap_block: 10}
output:
  dir: results/paper/analysis  # relative to the current directory
  want: [coordination, mean_field, fabric, stress, rotation, void_cells, space_cells, deformation, motion]
  figures: [png, svg]          # every measure's figures, the profile's, and report.html
  report: {profile: report_profile.yaml}   # the paper's figures and numbers
