#!/usr/bin/env python3
"""How far two results directories' numbers are apart: for every numeric dataset under
nodes/ present in both results.h5 (optionally one node's), the largest difference relative to
max(1, |a|, |b|), and whether NaNs sit in the same places. For a change that is meant to move
results by rounding only (bench/README.md states each one's tolerance). Exits 1 when shapes or
NaN places differ or a difference exceeds --tolerance, 2 when a file lacks the group asked.
Usage: results_diff.py A B [--node NAME] [--tolerance T]"""
import argparse
import sys

import h5py
import numpy as np


def datasets(f, root):
    out = {}
    f[root].visititems(
        lambda name, obj: out.__setitem__(name, obj) if isinstance(obj, h5py.Dataset) else None)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--node", default=None)
    ap.add_argument("--tolerance", type=float, default=1e-9)
    args = ap.parse_args()
    root = "nodes" + ("/" + args.node if args.node else "")
    bad = False
    worst = (0.0, "")
    with h5py.File(f"{args.a}/results.h5", "r") as fa, h5py.File(f"{args.b}/results.h5", "r") as fb:
        for path, f in ((args.a, fa), (args.b, fb)):
            if root not in f:
                print(f"{path}/results.h5 has no group {root}", file=sys.stderr)
                return 2
        da, db = datasets(fa, root), datasets(fb, root)
        for name in sorted(set(da) | set(db)):
            if name not in da or name not in db:
                print(f"{root}/{name}: only in {'A' if name in da else 'B'}")
                bad = True
                continue
            a, b = da[name][()], db[name][()]
            if a.dtype.kind not in "fiu" or b.dtype.kind not in "fiu":
                continue
            if a.shape != b.shape:
                print(f"{root}/{name}: shape {a.shape} against {b.shape}")
                bad = True
                continue
            a, b = a.astype(float), b.astype(float)
            if not np.array_equal(np.isnan(a), np.isnan(b)):
                print(f"{root}/{name}: NaN in different places")
                bad = True
                continue
            ok = ~np.isnan(a) & (a != b)  # equal values (infinities too) differ by nothing
            if not ok.any():
                continue
            if np.isinf(a[ok]).any() or np.isinf(b[ok]).any():
                print(f"{root}/{name}: an infinity against a finite value")
                bad = True
                continue
            rel = np.abs(a[ok] - b[ok]) / np.maximum(1.0, np.maximum(np.abs(a[ok]), np.abs(b[ok])))
            if rel.max() > worst[0]:
                worst = (float(rel.max()), name)
            if rel.max() > args.tolerance:
                print(f"{root}/{name}: differs by {rel.max():.3g} (relative)")
                bad = True
    print(f"largest relative difference {worst[0]:.3g} ({root}/{worst[1]})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
