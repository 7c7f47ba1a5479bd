"""A random sparse start for the paper's compaction, with the diameter distribution chosen:
10,816 disks placed at random without overlap (largest first) at solid fraction 0.4 in a
square periodic cell, written as granpipe H5MD (box, positions, radii, ids) to be given to a
scene as `initial: {from: OUT.h5, frame: 0}`. For measuring what the preparation does to the
compacted packing (README.md, "Where we disagree": the solid fraction).

  uniform   diameters uniform in [0.56, 1.7], rescaled to a mean of 1 (granpipe simulate's
            own start draws these)
  power     diameters on [0.56, 1.7] with a mean of exactly 1, as the paper words it: density
            proportional to D^-a, a = 1.2591 (skewed to the small ones), not rescaled

Usage: sparse_start.py uniform|power SEED OUT.h5   (Debian's /usr/bin/python3: numpy, h5py)
"""
import sys

import h5py
import numpy as np

N, PHI, LO, HI = 10816, 0.4, 0.56, 1.7
A = 1.2591409880382418  # the exponent whose density D^-A has mean 1 on [LO, HI]


def diameters(kind, rng):
    u = rng.random(N)
    if kind == "uniform":
        d = LO + (HI - LO) * u
        return d / d.mean()
    if kind == "power":
        b = 1 - A
        return (LO**b + u * (HI**b - LO**b)) ** (1 / b)
    sys.exit(f"unknown distribution '{kind}' (uniform or power)")


def main(kind, seed, out):
    rng = np.random.default_rng(seed)
    r = np.sort(diameters(kind, rng))[::-1] / 2
    L = np.sqrt(np.pi * np.sum(r * r) / PHI)
    nc = int(L // HI)
    cs = L / nc  # grid cells at least the largest diameter wide: neighbours in the 3 x 3 around
    grid, pos = {}, np.zeros((N, 2))
    for k in range(N):
        while True:
            p = rng.random(2) * L
            c = (int(p[0] // cs) % nc, int(p[1] // cs) % nc)
            near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                    for j in grid.get(((c[0] + dx) % nc, (c[1] + dy) % nc), ())]
            d = p - pos[near]
            d -= L * np.round(d / L)
            if not near or np.all(np.einsum("ij,ij->i", d, d) >= (r[k] + r[near]) ** 2):
                break
        pos[k] = p
        grid.setdefault(c, []).append(k)
    with h5py.File(out, "w") as f:
        f.create_group("h5md").attrs["version"] = np.array([1, 1])
        f.create_group("h5md/author").attrs["name"] = "sparse_start.py"
        creator = f.create_group("h5md/creator")
        creator.attrs["name"], creator.attrs["version"] = "sparse_start.py", "1"
        box = f.create_group("particles/all/box")
        box.attrs["dimension"] = 2
        box.attrs["boundary"] = np.array([b"periodic", b"periodic"])

        def element(path, value):
            e = f.create_group(path)
            e["step"], e["time"], e["value"] = np.array([0]), np.array([0.0]), value[None]

        element("particles/all/box/edges", np.diag([L, L]))
        element("particles/all/box/offset", np.zeros(2))
        element("particles/all/position", pos)
        element("particles/all/radius", r)
        element("particles/all/id", np.arange(1, N + 1, dtype=np.int64))
    print(f"{out}: {N} disks, {kind}, diameter Cov {np.std(2 * r) / np.mean(2 * r):.3f}, cell {L:.3f}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3])
