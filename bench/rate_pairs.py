"""Gives each frame of a quasi-static H5MD trajectory (granpipe-pack's) a rate pair, as
`granpipe simulate` writes them: the state `interval` steps later, interpolated between the
frame and the next (fractional coordinates, minimum image, the cell interpolated too), with
the frame's contacts (and seeded random spins where it has none). For benchmarks of the whole pipeline with finite-difference rates.

Usage: rate_pairs.py IN.h5 OUT.h5 [INTERVAL]   (Debian's /usr/bin/python3, h5py)
"""
import sys

import h5py
import numpy as np


def main(src, dst, interval=100):
    with h5py.File(src, "r") as a, h5py.File(dst, "w") as b:
        for name in ("h5md",):
            a.copy(name, b)
        step = a["particles/all/position/step"][...]
        time = a["particles/all/position/time"][...]
        T = len(step) - 1  # the last frame has no next one to interpolate towards
        edges = a["particles/all/box/edges/value"][...]  # rows: cell vectors
        x = a["particles/all/position/value"][...]
        out_step = np.empty(2 * T, dtype=step.dtype)
        out_time = np.empty(2 * T)
        pick = []  # (source frame, interpolation fraction)
        for k in range(T):
            f = interval / float(step[k + 1] - step[k])
            out_step[2 * k], out_step[2 * k + 1] = step[k], step[k] + interval
            out_time[2 * k] = time[k]
            out_time[2 * k + 1] = time[k] + f * (time[k + 1] - time[k])
            pick += [(k, 0.0), (k, f)]

        def element(path, values):
            g = b.require_group(path)
            g["step"], g["time"] = out_step, out_time
            g.create_dataset("value", data=values, chunks=True)
            if path in a:
                for key, v in a[path].attrs.items():
                    g.attrs[key] = v

        for key, v in a["particles/all/box"].attrs.items():
            b.require_group("particles/all/box").attrs[key] = v
        H = np.array([edges[k] + f * (edges[k + 1] - edges[k]) for k, f in pick])
        X = []
        for k, f in pick:
            hk, hn = edges[k].T, edges[k + 1].T  # columns: cell vectors
            s0 = np.linalg.solve(hk, x[k].T).T
            ds = np.linalg.solve(hn, x[k + 1].T).T - s0
            ds -= np.round(ds)
            X.append(((hk + f * (hn - hk)) @ (s0 + f * ds).T).T)
        element("particles/all/box/edges", H)
        element("particles/all/box/offset", np.array([a["particles/all/box/offset/value"][k] for k, _ in pick]))
        element("particles/all/position", np.array(X))
        for name in ("id", "radius", "force"):
            v = a[f"particles/all/{name}/value"]
            element(f"particles/all/{name}", np.array([v[k] for k, _ in pick]))
        for name in ("contacts", "contacts_shift", "contacts_force"):
            v = a[f"connectivity/{name}/value"]
            element(f"connectivity/{name}", np.array([v[k] for k, _ in pick]))
        # granpipe-pack writes no spins; rotation needs some to run: seeded noise (for its cost,
        # not its numbers).
        if "angular_velocity" not in a["particles/all"]:
            rng = np.random.default_rng(1)
            element("particles/all/angular_velocity", rng.normal(0, 1e-3, x.shape[1] * 2 * T).reshape(2 * T, -1))
        L = a["observables/cell_velocity_gradient/value"]
        element("observables/cell_velocity_gradient", np.array([L[k] for k, _ in pick]))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 100)
