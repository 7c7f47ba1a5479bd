#!/usr/bin/env bash
# Real outside scenes at the size users have, made by Debian's lmp in OUTDIR (about 30 s):
#  deform1.*  10,816 disks in a box that deforms between frames (3 MB frames), 1 process
#  deform2.*  the same written by 2 MPI processes, atoms not sorted by id
#  flip.*     150 disks sheared across a tilt flip (fix deform ... flip yes)
#  restarted.atoms.dump  a run continued from a restart and appended to its dump
set -euo pipefail
here="$(cd "$(dirname "$0")/outside" && pwd)"
out=$1
mkdir -p "$out"
cd "$out"
rm -f ./*.dump ./*.gpidx ./*.log ./*.restart
cp "$here"/*.in .
/usr/bin/python3 "$here/make_disks.py" 10816 4242 disks.data
/usr/bin/python3 "$here/make_disks.py" 150 7 flip.data
/usr/bin/python3 "$here/make_disks.py" 400 11 restart.data
lmp -in deform2d.in -var out deform1 -var sort yes -log deform1.log -screen none
mpi=(mpirun -np 2 --oversubscribe)  # 2 ranks even where OpenMPI counts fewer slots
[ "$(id -u)" -ne 0 ] || mpi+=(--allow-run-as-root)
"${mpi[@]}" lmp -in deform2d.in -var out deform2 -var sort no -log deform2.log -screen none
lmp -in flip2d.in -log flip.log -screen none
lmp -in restart_a.in -log restart_a.log -screen none
lmp -in restart_b.in -log restart_b.log -screen none
