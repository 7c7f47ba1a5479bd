# The quickstart: coordination of a 1,000-disk packing under biaxial strain.
# The trajectory is made by examples/quickstart/make_trajectory.sh (granpipe-pack).
source:
  format: h5md
  path: trajectory.h5        # relative to this file
  frames: {start: 0, stop: null, step: 1}
nodes:
  coordination:
    plugin: coordination
    params: {min_contacts: 2}
output:
  dir: results/quickstart    # relative to the current directory
  want: [coordination]
