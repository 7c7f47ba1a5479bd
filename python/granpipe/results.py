"""Read access to a finished run's results.h5 (its layout: granpipe's README, "Results")."""

import os

import h5py
import numpy as np
import pandas as pd


def _text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def _components(dataset, width):
    """The names of a dataset's components from its `components` attribute ("xx xy yx yy",
    or for /frames "xx xy yx yy (row-major: ...)"), or 0, 1, ... when it has none."""
    names = _text(dataset.attrs.get("components", "")).split(" (")[0].split()
    return names if len(names) == width else [str(k) for k in range(width)]


def _columns(group, rows=None):
    """A group's datasets as flat columns: a vector or tensor column becomes NAME_xx, ..."""
    data, units, descriptions = {}, {}, {}
    for name, ds in group.items():
        if not isinstance(ds, h5py.Dataset) or ds.ndim == 0:
            continue
        values = ds[...]
        if rows is not None and values.shape[0] != rows:
            continue
        if values.dtype.kind in "SO":
            values = np.array([_text(v) for v in values.ravel()]).reshape(values.shape)
        unit = _text(ds.attrs.get("unit", ""))
        description = _text(ds.attrs.get("description", ""))
        if values.ndim == 1:
            data[name], units[name], descriptions[name] = values, unit, description
            continue
        flat = values.reshape(values.shape[0], -1)
        for k, comp in enumerate(_components(ds, flat.shape[1])):
            column = f"{name}_{comp}"
            data[column], units[column], descriptions[column] = flat[:, k], unit, description
    return data, units, descriptions


def _frame(data, units, descriptions):
    df = pd.DataFrame(data)
    df.attrs["units"] = units
    df.attrs["descriptions"] = descriptions
    return df


class Results:
    """A finished run: `open(path)` with a results folder or its results.h5."""

    def __init__(self, path):
        path = os.fspath(path)
        self.path = os.path.join(path, "results.h5") if os.path.isdir(path) else path
        if not os.path.exists(self.path):
            raise FileNotFoundError(f"{self.path}: no results file (is this a granpipe run's folder?)")
        self._file = h5py.File(self.path, "r")

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def nodes(self):
        """The nodes whose results the file holds, in its (alphabetical) order."""
        return list(self._file["nodes"].keys()) if "nodes" in self._file else []

    def outputs(self, node):
        """A node's outputs: frame series and per-frame tables (not `summary`)."""
        return [k for k in self._group(f"nodes/{node}").keys() if k != "summary"]

    @property
    def frames(self):
        """A row per finished frame: position, index, step, time, the cell's volume and h,
        the strain since the first frame (engineering and logarithmic, every component) and
        the mean field L-bar."""
        df = _frame(*_columns(self._file["frames"]))
        first = ["position", "index", "step", "time"]
        return df[[c for c in first if c in df] + [c for c in df if c not in first]]

    def series(self, node, output="scalars"):
        """A node's frame series as a DataFrame, a row per frame, beside the frame's step,
        time and strain; `df.attrs["units"]` and `["descriptions"]` hold each column's."""
        frames = self.frames
        data, units, desc = _columns(self._group(f"nodes/{node}/{output}"), rows=len(frames))
        keep = ["position", "step", "time"] + [c for c in frames if c.startswith("strain_")]
        df = pd.concat([frames[keep], pd.DataFrame(data)], axis=1)
        df.attrs["units"] = {**{c: frames.attrs["units"].get(c, "") for c in keep}, **units}
        df.attrs["descriptions"] = desc
        return df

    def table(self, node, output, frame):
        """A node's per-frame table at frame position `frame` (per-particle tables carry the
        particles' `id`)."""
        group = self._group(f"nodes/{node}/{output}/frame_{int(frame):08d}")
        return _frame(*_columns(group))

    def summary(self, node, table):
        """A node's cross-frame reduction `table`."""
        return _frame(*_columns(self._group(f"nodes/{node}/summary/{table}")))

    @property
    def failures(self):
        """What failed: a row per (node, frame), and per failure of the run (position -1)."""
        if "failures" not in self._file:
            return pd.DataFrame(columns=["position", "index", "step", "node", "plugin", "message"])
        return _frame(*_columns(self._file["failures"]))

    @property
    def provenance(self):
        """The run's provenance attributes (versions, host, times, command line)."""
        return {k: _text(v) for k, v in self._file["provenance"].attrs.items()}

    @property
    def timings(self):
        """What each frame cost: a row per frame (position), `read_seconds`, and per node
        `NODE_seconds` and `NODE_peak_bytes` (-1: not measured, as with -j > 1)."""
        g = self._group("provenance/timings")
        cols = {"position": g["position"][...], "read_seconds": g["read_seconds"][...]}
        for node in g["nodes"]:
            for name in ("seconds", "peak_bytes"):
                cols[f"{node}_{name}"] = g[f"nodes/{node}/{name}"][...]
        return pd.DataFrame(cols)

    def _group(self, path):
        if path not in self._file:
            raise KeyError(f"{self.path}: no {path}")
        return self._file[path]


def open(path):  # noqa: A001 - the package's verb, as h5py.File / xarray.open_dataset
    """Opens a finished run: a results folder or its results.h5."""
    return Results(path)
