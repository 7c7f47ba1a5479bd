"""A random sparse start for the paper's compaction, with the diameter distribution chosen:
10,816 disks placed at random without overlap (largest first) at solid fraction 0.4 in a
square periodic cell, written as granpipe H5MD (box, positions, radii, ids) to be given to a
scene as `initial: {from: OUT.h5, frame: 0}`. For measuring what the preparation does to the
compacted packing (README.md, "Where we disagree": the solid fraction).

  uniform   diameters uniform in [0.56, 1.7], rescaled to a mean of 1 (granpipe simulate's
            own start draws these)
  power     diameters on [0.56, 1.7] with a mean of exactly 1, as the paper words it: density
            proportional to D^-a, a = 1.2591 (skewed to the small ones), not rescaled
  normal    a normal distribution truncated to [0.56, 1.7], its truncated mean exactly 1 and
            its coefficient of variation COV (default 0.213: the spread that the paper's
            "about 102 D" cell side implies at its solid fraction of 0.854, where the uniform
            one implies 104)
  discrete  K diameters (the fourth argument, default 3) equally spaced on [0.56, 1.7], as
            many disks of each (the paper's "disks of multiple diameters" read as a set of
            sizes), rescaled to a mean of 1

With --grid the disks sit instead at the nodes of a 104 x 104 square lattice (10,816 is
104^2, which suggests the paper began from one), in random order, the lattice spacing 1.05
times the largest diameter (solid fraction about 0.34 for the uniform diameters).

Usage: sparse_start.py uniform|power|normal|discrete SEED OUT.h5 [COV|K] [--grid]
       (Debian's /usr/bin/python3: numpy, h5py)
"""
import math
import sys

import h5py
import numpy as np

N, PHI, LO, HI = 10816, 0.4, 0.56, 1.7
A = 1.2591409880382418  # the exponent whose density D^-A has mean 1 on [LO, HI]


def truncated_moments(mu, sigma):
    """Mean and standard deviation of N(mu, sigma) truncated to [LO, HI]."""
    pdf = lambda x: math.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)
    cdf = lambda x: 0.5 * (1 + math.erf(x / math.sqrt(2)))
    a, b = (LO - mu) / sigma, (HI - mu) / sigma
    z = cdf(b) - cdf(a)
    m = (pdf(a) - pdf(b)) / z
    var = 1 + (a * pdf(a) - b * pdf(b)) / z - m * m
    return mu + sigma * m, sigma * math.sqrt(var)


def bisect(f, lo, hi):
    """The root of an increasing f on [lo, hi]."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def normal_parameters(cov):
    """The parent normal's (mu, sigma) whose truncation has mean 1 and the given Cov."""
    mu_for = lambda sigma: bisect(lambda mu: truncated_moments(mu, sigma)[0] - 1, LO, HI)
    sigma = bisect(lambda s: truncated_moments(mu_for(s), s)[1] - cov, 1e-3, 2.0)
    return mu_for(sigma), sigma


def diameters(kind, rng, cov):
    if kind == "normal":
        mu, sigma = normal_parameters(cov)
        d = np.empty(0)
        while d.size < N:  # rejection: about 2% fall outside at the default
            x = rng.normal(mu, sigma, N)
            d = np.concatenate([d, x[(x >= LO) & (x <= HI)]])
        return d[:N]
    if kind == "discrete":
        k = int(cov)
        if k < 2 or k != cov:
            sys.exit(f"discrete: K must be a whole number >= 2 (got {cov})")
        d = np.linspace(LO, HI, k)[np.arange(N) % k]
        return d / d.mean()
    u = rng.random(N)
    if kind == "uniform":
        d = LO + (HI - LO) * u
        return d / d.mean()
    if kind == "power":
        b = 1 - A
        return (LO**b + u * (HI**b - LO**b)) ** (1 / b)
    sys.exit(f"unknown distribution '{kind}' (uniform, power, normal or discrete)")


def grid_start(r, rng):
    """The disks at the nodes of a SIDE x SIDE square lattice in random order."""
    side = math.isqrt(N)
    spacing = 1.05 * 2 * r.max()
    ij = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1).reshape(-1, 2)
    return side * spacing, (ij[rng.permutation(N)] + 0.5) * spacing


def main(kind, seed, out, cov, grid_placement):
    rng = np.random.default_rng(seed)
    r = np.sort(diameters(kind, rng, cov))[::-1] / 2
    if grid_placement:
        L, pos = grid_start(r, rng)
        write(out, kind, r, L, pos)
        return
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
    write(out, kind, r, L, pos)


def write(out, kind, r, L, pos):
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
    d = 2 * r
    print(f"{out}: {N} disks, {kind}, diameter mean {d.mean():.4f} Cov {d.std() / d.mean():.3f}"
          f" <D^2>/mean^2 {np.mean(d * d) / d.mean()**2:.4f}, cell {L:.3f},"
          f" solid fraction {np.pi * np.sum(r * r) / L**2:.3f}")


if __name__ == "__main__":
    grid_placement = "--grid" in sys.argv
    args = [a for a in sys.argv[1:] if a != "--grid"]
    if len(args) not in (3, 4):
        sys.exit(__doc__)
    default = 3 if args and args[0] == "discrete" else 0.213
    main(args[0], int(args[1]), args[2], float(args[3]) if len(args) == 4 else default,
         grid_placement)
