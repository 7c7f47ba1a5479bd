# Reanalysis of a LIGGGHTS granular run: coordination on the contact graph LIGGGHTS dumped.
# Made by run.sh (Debian's liggghts runs tests/liggghts/gran3d.in here first).
source:
  format: liggghts
  atoms: scene.atoms.dump
  contacts: scene.contacts.dump
  timestep: 1.0e-6
  velocity: peculiar            # fix deform ... remap x leaves the box's motion out
  # compute pair/gran/local's keywords, in any order: LIGGGHTS writes its columns in a
  # fixed order (io/LAMMPS_DUMPS.md, LIGGGHTS)
  contact_keywords: [pos, vel, id, force, force_normal, force_tangential, torque, history,
                     contactArea, contactPoint, delta]
nodes:
  coordination:
    plugin: coordination
    params: {min_contacts: 2}
output:
  dir: results/liggghts_reanalysis
  want: [coordination]
