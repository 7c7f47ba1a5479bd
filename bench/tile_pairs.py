"""Tiles a periodic 2D H5MD trajectory K x K: the periodic extension of the same packing, so
every frame has K^2 times the particles and contacts and the same statistics per particle
(its velocity field too: a copy k cells away moves as its original plus the cell's motion
times k, which is what the periodic images do). For measuring how the pipeline's cost grows
with N on the paper's own dense packing, not a convenient lattice.

A copy in tile (a, b) of particle id i has id i + (a K + b) S, where S exceeds every id of the
input; its position is x + a h1 + b h2 in each frame's own cell (h1, h2: the cell vectors,
rows of box/edges). A contact (i, j, shift s) of tile (a, b) joins the copy of j in tile
((a + s1) mod K, (b + s2) mod K), through the shift floor((a + s1) / K), floor((b + s2) / K)
of the K-times-larger cell.

Usage: tile_pairs.py IN.h5 OUT.h5 K [FRAMES] [--shuffle]   (Debian's /usr/bin/python3, h5py)
  FRAMES: keep the first FRAMES frames only (default all).
  --shuffle: the particles renumbered in a random order (seeded; the same in every frame),
  rows still in id order, as a dump sorted by id is once the ids no longer follow space: a
  tiled frame's rows are otherwise K^2 runs of the input's, near each other tile by tile.
"""
import sys

import h5py
import numpy as np


def tile_frame(values, edges, ids, contacts, shifts, K, stride):
    """The tiled frame's per-particle arrays (a dict of name -> array), ids and contacts."""
    a, b = np.divmod(np.arange(K * K), K)
    shift_xy = a[:, None] * edges[0][None, :] + b[:, None] * edges[1][None, :]  # (K^2, 2)
    out = {}
    for name, v in values.items():
        if name == "position":
            out[name] = (v[None, :, :] + shift_xy[:, None, :]).reshape(-1, 2)
        else:
            out[name] = np.broadcast_to(v, (K * K,) + v.shape).reshape((-1,) + v.shape[1:])
    tile = np.arange(K * K, dtype=np.int64)
    valid = ids >= 0
    tiled_ids = np.where(valid[None, :], ids[None, :] + tile[:, None] * stride, -1).reshape(-1)
    keep = contacts[:, 0] >= 0
    c, s = contacts[keep], shifts[keep].astype(np.int64)
    ta = (a[:, None] + s[None, :, 0])  # (K^2, M): the partner's tile before wrapping
    tb = (b[:, None] + s[None, :, 1])
    partner_tile = np.mod(ta, K) * K + np.mod(tb, K)
    first = c[None, :, 0] + tile[:, None] * stride
    second = c[None, :, 1] + partner_tile * stride
    tiled_contacts = np.stack([first, second], axis=-1).reshape(-1, 2)
    tiled_shifts = np.stack([np.floor_divide(ta, K), np.floor_divide(tb, K)], axis=-1).reshape(-1, 2)
    return out, tiled_ids, tiled_contacts, tiled_shifts.astype(np.int32), keep


def main(src, dst, K, frames=None, shuffle=False):
    with h5py.File(src, "r") as f, h5py.File(dst, "w") as g:
        f.copy("h5md", g)
        if f["particles/all/box"].attrs["dimension"] != 2:
            sys.exit(f"{src}: tile_pairs.py tiles 2D trajectories only")
        T = len(f["particles/all/position/step"]) if frames is None else int(frames)
        step = f["particles/all/position/step"][:T]
        time = f["particles/all/position/time"][:T]
        ids = f["particles/all/id/value"][:T]
        stride = int(ids.max()) + 1
        particle_cols = [n for n in ("position", "velocity", "force", "radius", "angular_velocity", "rotation")
                         if n in f["particles/all"]]
        contact_cols = [n for n in f["connectivity"] if n.startswith("contacts_") and n != "contacts_shift"]
        N, M = ids.shape[1] * K * K, f["connectivity/contacts/value"].shape[1] * K * K
        box = g.require_group("particles/all/box")
        for key, v in f["particles/all/box"].attrs.items():
            box.attrs[key] = v

        def element(path, shape, dtype, fill=None):
            e = g.require_group(path)
            e["step"], e["time"] = step, time
            chunk = (1,) + tuple(min(n, 1 << 16) for n in shape[1:])
            return e.create_dataset("value", shape=shape, dtype=dtype, chunks=chunk, fillvalue=fill)

        out = {n: element(f"particles/all/{n}", (T, N) + f[f"particles/all/{n}/value"].shape[2:],
                          f[f"particles/all/{n}/value"].dtype) for n in particle_cols}
        out_id = element("particles/all/id", (T, N), np.int64, -1)
        out_c = element("connectivity/contacts", (T, M, 2), np.int64, -1)
        out_s = element("connectivity/contacts_shift", (T, M, 2), np.int32, 0)
        out_cc = {n: element(f"connectivity/{n}", (T, M) + f[f"connectivity/{n}/value"].shape[2:],
                             f[f"connectivity/{n}/value"].dtype) for n in contact_cols}
        edges_out = element("particles/all/box/edges", (T, 2, 2), np.float64)
        offset_out = element("particles/all/box/offset", (T, 2), np.float64)
        order = np.random.default_rng(1).permutation(N) if shuffle else np.arange(N)
        for t in range(T):
            edges = f["particles/all/box/edges/value"][t]
            values = {n: f[f"particles/all/{n}/value"][t] for n in particle_cols}
            contacts = f["connectivity/contacts/value"][t]
            shifts = f["connectivity/contacts_shift/value"][t]
            tiled, tid, tc, ts, keep = tile_frame(values, edges, ids[t], contacts, shifts, K, stride)
            for n in particle_cols:
                out[n][t] = tiled[n][order]
            if shuffle:  # row k (the particle tiled at row order[k]) becomes id k
                new_id = np.full(int(tid.max()) + 1, -1, dtype=np.int64)
                new_id[tid[order]] = np.arange(N)
                tid, tc = np.arange(N, dtype=np.int64), new_id[tc]
            out_id[t] = tid
            out_c[t, : len(tc)] = tc
            out_s[t, : len(ts)] = ts
            for n in contact_cols:
                v = f[f"connectivity/{n}/value"][t][keep]
                out_cc[n][t, : K * K * len(v)] = np.broadcast_to(v, (K * K,) + v.shape).reshape((-1,) + v.shape[1:])
            edges_out[t] = K * edges
            offset_out[t] = f["particles/all/box/offset/value"][t]
        if "observables/cell_velocity_gradient" in f:
            L = f["observables/cell_velocity_gradient/value"][:T]
            e = g.require_group("observables/cell_velocity_gradient")
            e["step"], e["time"], e["value"] = step, time, L


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--shuffle"]
    if len(args) not in (3, 4):
        sys.exit(__doc__)
    main(args[0], args[1], int(args[2]), args[3] if len(args) > 3 else None,
         shuffle="--shuffle" in sys.argv[1:])
