#!/usr/bin/env python3
"""Exits 0 when two results directories hold the same results: every group, dataset (bytes,
dtype, shape) and attribute of results.h5, and every series CSV byte for byte. Only the
provenance's clock and memory readings (start_time, end_time, peak_resident_bytes, and the
values of provenance/timings: times and memory peaks, which must still have the same shape
and type) may differ, and with
--command-line-differs its command line. Usage: same_results.py [--command-line-differs] A B"""
import sys
from pathlib import Path

import h5py
import numpy as np

CLOCK = {"start_time", "end_time", "peak_resident_bytes"}


def walk(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj))
    return out


def attrs(obj, path):
    return {k: obj.attrs[k] for k in obj.attrs if not (path == "provenance" and k in CLOCK)}


def same(a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype == object or b.dtype == object:  # strings (enumerations): by value
            return a.dtype == b.dtype and a.shape == b.shape and a.tolist() == b.tolist()
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return a == b


def main(a_dir, b_dir):
    problems = []
    with h5py.File(Path(a_dir) / "results.h5", "r") as fa, h5py.File(Path(b_dir) / "results.h5", "r") as fb:
        wa, wb = walk(fa), walk(fb)
        for name in sorted(set(wa) ^ set(wb)):
            problems.append(f"{name}: only in {'A' if name in wa else 'B'}")
        for name in sorted(set(wa) & set(wb)):
            oa, ob = wa[name], wb[name]
            if isinstance(oa, h5py.Dataset):
                va, vb = oa[()], ob[()]
                clock = name.startswith("provenance/timings/") and name != "provenance/timings/position"
                if oa.dtype != ob.dtype or oa.shape != ob.shape or not (clock or same(va, vb)):
                    problems.append(f"{name}: dataset differs")
            aa, ab = attrs(oa, name), attrs(ob, name)
            for k in sorted(set(aa) | set(ab)):
                if k not in aa or k not in ab or not same(aa[k], ab[k]):
                    problems.append(f"{name}: attribute {k} differs")
        aa, ab = attrs(fa, ""), attrs(fb, "")
        if set(aa) != set(ab) or any(not same(aa[k], ab[k]) for k in aa):
            problems.append("/: attributes differ")
    sa = sorted(p.name for p in (Path(a_dir) / "series").glob("*.csv"))
    sb = sorted(p.name for p in (Path(b_dir) / "series").glob("*.csv"))
    if sa != sb:
        problems.append(f"series: {sa} against {sb}")
    for n in set(sa) & set(sb):
        if (Path(a_dir) / "series" / n).read_bytes() != (Path(b_dir) / "series" / n).read_bytes():
            problems.append(f"series/{n}: differs")
    for p in problems:
        print(p)
    print(f"{a_dir} and {b_dir}: " + ("the same" if not problems else f"{len(problems)} difference(s)"))
    return 1 if problems else 0


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--command-line-differs":
        CLOCK.add("command_line")
        args = args[1:]
    sys.exit(main(args[0], args[1]))
