"""A 2D trajectory converted with `granpipe convert --as-3d T` reads in MDAnalysis's H5MD
reader, which refuses 2D boxes: the same particles at z = 0 in a box T thick, and granpipe's
own measures give the same numbers on it as on the 2D original. With `--units si --to-units
real` it reads with MDAnalysis's defaults (convert_units=True), and MDAnalysis's own unit
conversion gives back the SI numbers.

Usage: h5md_as_3d.py BUILD_DIR WORKDIR   (run with Debian's /usr/bin/python3)
"""
import os
import subprocess
import sys
import warnings

import numpy as np

warnings.filterwarnings("ignore")
import h5py  # noqa: E402
from MDAnalysis.coordinates.H5MD import H5MDReader  # noqa: E402


def main():
    build, work = sys.argv[1], sys.argv[2]
    gp = os.path.join(build, "granpipe")
    os.makedirs(work, exist_ok=True)
    t2, t3 = os.path.join(work, "t2.h5"), os.path.join(work, "t3.h5")
    subprocess.run([os.path.join(build, "granpipe-pack"), "-o", t2, "-n", "300", "--frames", "2",
                    "--seed", "3"], check=True, capture_output=True)
    subprocess.run([gp, "-q", "convert", t2, t3, "--as-3d", "1.5"], check=True)

    with h5py.File(t2, "r") as a, h5py.File(t3, "r") as b:
        p2, p3 = a["particles/all/position/value"][...], b["particles/all/position/value"][...]
        assert p3.shape == p2.shape[:2] + (3,), p3.shape
        assert np.array_equal(p3[..., :2], p2) and not p3[..., 2].any()
        e2, e3 = a["particles/all/box/edges/value"][...], b["particles/all/box/edges/value"][...]
        assert np.array_equal(e3[:, :2, :2], e2) and np.array_equal(e3[:, 2], [[0, 0, 1.5]] * len(e3))
        assert int(b["particles/all/box"].attrs["dimension"]) == 3
        s2, s3 = a["connectivity/contacts_shift/value"][...], b["connectivity/contacts_shift/value"][...]
        assert np.array_equal(s3[..., :2], s2) and not s3[..., 2].any()

    traj = H5MDReader(t3, convert_units=False)
    assert traj.n_frames == 3 and traj.n_atoms == 300, (traj.n_frames, traj.n_atoms)
    for t, ts in enumerate(traj):
        assert np.allclose(ts.positions[:, :2], p2[t], rtol=0, atol=1e-4), t
        assert np.allclose(ts.dimensions[2:], [1.5, 90, 90, 90]), ts.dimensions

    # The measures see the same packing: coordination's series equal, 2D and 3D (with the
    # removal threshold fixed: its default is the dimension's, 2 in 2D and 3 in 3D).
    for name, traj_path in (("2d", t2), ("3d", t3)):
        with open(os.path.join(work, name + ".yaml"), "w") as f:
            f.write(f"source: {{format: h5md, path: {traj_path}}}\n"
                    "nodes: {coordination: {plugin: coordination, params: {min_contacts: 2}}}\n"
                    f"output: {{dir: {work}/{name}, want: [coordination]}}\n")
        subprocess.run([gp, "run", "-q", os.path.join(work, name + ".yaml")], check=True,
                       capture_output=True)
    with h5py.File(f"{work}/2d/results.h5", "r") as a, h5py.File(f"{work}/3d/results.h5", "r") as b:
        for col in ("n_mean", "n_eff_mean", "contacts"):
            x, y = a[f"nodes/coordination/scalars/{col}"][...], b[f"nodes/coordination/scalars/{col}"][...]
            assert np.array_equal(x, y), (col, x, y)
    check_units(gp, work, t2, t3)
    # 0 is no thickness: refused by the command line.
    bad = subprocess.run([gp, "convert", t2, os.path.join(work, "t0.h5"), "--as-3d", "0"],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "--as-3d" in bad.stdout + bad.stderr, bad
    print("1 passed, 0 failed")


def check_units(gp, work, t2, t3):
    # The DEM's numbers are reduced (lj): no unit to convert, so MDAnalysis's defaults refuse
    # them, as they should.
    try:
        H5MDReader(t3)
        raise AssertionError("MDAnalysis read reduced units with convert_units=True")
    except ValueError as e:
        assert "units" in str(e), e
    # Declared as SI and rescaled into LAMMPS real (A, fs, kcal/mol/A): MDAnalysis converts
    # those to its own (A, ps, kJ/mol/A) by itself.
    tr = os.path.join(work, "t3_real.h5md")
    subprocess.run([gp, "-q", "convert", t2, tr, "--as-3d", "1.5", "--units", "si",
                    "--to-units", "real"], check=True)
    with h5py.File(t2, "r") as a:
        x, f = a["particles/all/position/value"][...], a["particles/all/force/value"][...]
        time = a["particles/all/position/time"][...]
        edges = a["particles/all/box/edges/value"][...]
    n_avogadro, kj = 6.02214076e23, 1000.0
    traj = H5MDReader(tr)  # the defaults
    assert traj.units == {"time": "fs", "length": "Angstrom", "velocity": None,
                          "force": "kcal/(mol*Angstrom)"}, traj.units
    for t, ts in enumerate(traj):
        # float32 in MDAnalysis: 1e-6 relative.
        assert np.allclose(ts.positions[:, :2], x[t] * 1e10, rtol=1e-6, atol=0), t
        assert np.allclose(ts.dimensions[:3], [edges[t][0][0] * 1e10, edges[t][1][1] * 1e10,
                                               1.5e10], rtol=1e-6), ts.dimensions
        assert np.isclose(ts.time, time[t] * 1e12, rtol=1e-12), (ts.time, time[t])  # s -> ps
        f_kj = f[t] / (kj / n_avogadro / 1e-10)  # N -> kJ/(mol A)
        assert np.allclose(ts.forces[:, :2], f_kj, rtol=1e-5, atol=1e-3 * np.abs(f_kj).max()), t
    with h5py.File(tr, "r") as b:
        assert b["h5md/modules/units"].attrs["system"] == b"real"
        assert b["particles/all/position/value"].attrs["unit"] == "Angstrom"
        assert b["particles/all/force/value"].attrs["unit"] == "kcal mol-1 Angstrom-1"
        assert b["particles/all/position/time"].attrs["unit"] == "fs"
    # Refusals: rescaling reduced numbers nobody declared, and redeclaring declared ones.
    bad = subprocess.run([gp, "convert", t2, os.path.join(work, "x.h5"), "--to-units", "real"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "declare what they stand for with --units" in bad.stderr, bad
    bad = subprocess.run([gp, "convert", tr, os.path.join(work, "y.h5"), "--units", "metal"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "says its numbers are in real units" in bad.stderr, bad
    out = subprocess.run([gp, "inspect", tr], capture_output=True, text=True, check=True).stdout
    assert "units: real" in out, out


if __name__ == "__main__":
    main()
