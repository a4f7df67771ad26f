"""Independent check of the files `mvp generate` / `mvp demo` write, with numpy's own reader.

usage: /usr/bin/python3 check_outputs.py DIR NUM_CLASSES PAINTED_FIELDS NUM_POINTS NUM_CAMERAS

Asserts the documented dtypes and shapes (docs/FORMATS.md) and the invariants that hold for
any run: one-hot rows, scores in the last column, sorted unique painted indices inside the
cloud, camera indices inside the rig, and that summary.json counts match the arrays.
"""
import json
import os
import sys

import numpy as np


def main():
    out, k, f, n, cams = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
    v = np.load(os.path.join(out, "virtual_points.npy"))
    meta = np.load(os.path.join(out, "virtual_meta.npy"))
    p = np.load(os.path.join(out, "painted_points.npy"))
    idx = np.load(os.path.join(out, "painted_index.npy"))
    with open(os.path.join(out, "summary.json")) as fh:
        summary = json.load(fh)

    assert v.dtype == np.float32 and v.ndim == 2 and v.shape[1] == 3 + k + 1, (v.dtype, v.shape)
    assert meta.dtype == np.int32 and meta.shape == (v.shape[0], 3), (meta.dtype, meta.shape)
    assert p.dtype == np.float32 and p.ndim == 2 and p.shape[1] == f + k + 1, (p.dtype, p.shape)
    assert idx.dtype == np.int64 and idx.shape == (p.shape[0],), (idx.dtype, idx.shape)
    assert v.flags["C_CONTIGUOUS"] and not np.isfortran(v)

    assert np.all(np.isfinite(v)) and np.all(np.isfinite(p))
    onehot = v[:, 3:3 + k]
    assert np.all((onehot == 0) | (onehot == 1)) and np.all(onehot.sum(axis=1) == 1)
    assert np.all((meta[:, 0] >= 0) & (meta[:, 0] < cams))
    assert np.all(meta[:, 1] >= 0) and np.all(meta[:, 2] >= 0) and np.all(meta[:, 2] < n)
    assert np.all(np.diff(idx) > 0) and (idx.size == 0 or (idx[0] >= 0 and idx[-1] < n))
    assert np.all(p[:, f:f + k].max(axis=1) == 1) if p.shape[0] else True

    t = summary["totals"]
    assert t["virtual_points"] == v.shape[0], (t["virtual_points"], v.shape)
    assert t["painted_points"] == p.shape[0]
    assert t["input_points"] == n
    assert len(summary["cameras"]) == cams
    assert sum(d["virtual_points"] for d in summary["detections"]) == v.shape[0]
    print("ok", v.shape, p.shape)


if __name__ == "__main__":
    main()
