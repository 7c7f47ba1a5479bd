"""Outside readers agree: h5py and MDAnalysis's H5MD reader open a 3D file granpipe wrote.

Usage: h5md_crossread.py WRITER_BINARY WORKDIR   (run with Debian's /usr/bin/python3)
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
    writer, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    h5 = os.path.join(work, "sample.h5")
    txt = os.path.join(work, "expected.txt")
    subprocess.run([writer, h5, txt], check=True)
    expected = np.loadtxt(txt).reshape(4, 50, 3)

    with h5py.File(h5, "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1], f["h5md"].attrs["version"]
        pos = f["particles/all/position/value"][...]
        assert pos.shape == (4, 50, 3), pos.shape
        assert np.array_equal(pos, expected), "h5py positions differ"
        assert list(f["particles/all/position/step"][...]) == [0, 1000, 2000, 3000]
        edges = f["particles/all/box/edges/value"][0]
        assert np.allclose(edges[1], [1.5, 20.0, 0.0]), edges  # rows are the cell vectors

    # MDAnalysis's own H5MD reader (its topology guesser looks only for particles/trajectory,
    # so the reader is used directly, as a Universe with a topology file would).
    traj = H5MDReader(h5, convert_units=False)
    assert traj.n_frames == 4, traj.n_frames
    assert traj.n_atoms == 50, traj.n_atoms
    for t, ts in enumerate(traj):
        # MDAnalysis stores float32 positions: compare at single precision.
        assert np.allclose(ts.positions, expected[t], rtol=0, atol=1e-5), f"MDAnalysis frame {t} differs"
        assert ts.velocities is not None
    # Box: |a| = 20, |b| = sqrt(1.5^2 + 20^2), gamma = angle(a, b).
    dims = traj[0].dimensions
    assert np.isclose(dims[0], 20.0) and np.isclose(dims[1], np.hypot(1.5, 20.0)), dims
    assert np.isclose(dims[5], np.degrees(np.arctan2(20.0, 1.5)), atol=1e-4), dims
    print("1 passed, 0 failed")


if __name__ == "__main__":
    main()
