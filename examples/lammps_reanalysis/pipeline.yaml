# Reanalysis of a LAMMPS granular run: coordination on the contact graph that LAMMPS dumped.
# Made by run.sh (Debian's lmp runs gran2d.in here first).
source:
  format: lammps
  atoms: gran2d.atoms.dump
  contacts: gran2d.contacts.dump
  dimension: 2
  timestep: 0.001
  contact_columns:
    id1: "c_ppl[1]"
    id2: "c_ppl[2]"
    force: ["c_pl[2]+c_pl[5]", "c_pl[3]+c_pl[6]"]   # normal (fx fy) + tangential (p1 p2)
    force_on: id1
nodes:
  coordination:
    plugin: coordination
    params: {min_contacts: 2}
output:
  dir: results/lammps_reanalysis
  want: [coordination]
