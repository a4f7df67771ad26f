"""NumPy's side of tests/test_tool_dataset.cpp.

usage:
  dataset_check.py load OUT
      Every *.pkl.npy under OUT loads with np.load(allow_pickle=True).item() as CenterPoint's
      loader does: the keys virtual_points, real_points, real_points_indice in that order,
      float32 [M, 14] / float32 [P, 15] / int64 [P], and np.save of the same dict (arrays
      copied, so NumPy pickles fresh objects) writes exactly our bytes.
  dataset_check.py compare PKL GENERATE_DIR FIELDS [ATOL]
      PKL holds what `mvp generate` wrote into GENERATE_DIR for the same frame and options:
      virtual_points equal, real_points = painted_points[:, :4] || painted_points[:, FIELDS:]
      (FIELDS = the lidar file's field count), real_points_indice = painted_index; bit for bit,
      or with ATOL the points within ATOL (the indices still exactly).
Exit status 0 only if every check passed.
"""
import glob
import os
import sys
import tempfile

import numpy as np

KEYS = ["virtual_points", "real_points", "real_points_indice"]


def load(out):
    files = sorted(glob.glob(os.path.join(out, "**", "*.pkl.npy"), recursive=True))
    if not files:
        print(f"no *.pkl.npy under {out}")
        return 1
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for f in files:
            d = np.load(f, allow_pickle=True).item()
            problems = []
            if list(d.keys()) != KEYS:
                problems.append(f"keys {list(d.keys())}")
            else:
                v, r, i = (d[k] for k in KEYS)
                if v.dtype != np.float32 or v.ndim != 2 or v.shape[1] != 14:
                    problems.append(f"virtual_points {v.dtype} {v.shape}")
                if r.dtype != np.float32 or r.ndim != 2 or r.shape[1] != 15:
                    problems.append(f"real_points {r.dtype} {r.shape}")
                if i.dtype != np.int64 or i.shape != (r.shape[0],):
                    problems.append(f"real_points_indice {i.dtype} {i.shape}")
                if len(i) and (np.any(np.diff(i) <= 0) or i[0] < 0):
                    problems.append("real_points_indice not ascending")
                if v.shape[0] and not np.allclose(v[:, 3:13].sum(axis=1), 1):
                    problems.append("virtual one-hot rows do not sum to 1")
                again = os.path.join(tmp, "again.pkl.npy")
                np.save(again, {k: np.array(d[k], copy=True) for k in KEYS})
                if open(again, "rb").read() != open(f, "rb").read():
                    problems.append("np.save of the same dict gives other bytes")
            if problems:
                bad += 1
                print(f"FAIL {f}: {'; '.join(problems)}")
    print(f"{len(files)} files loaded with NumPy {np.__version__}, {bad} bad")
    return 1 if bad else 0


def compare(pkl, gen_dir, fields, atol=None):
    d = np.load(pkl, allow_pickle=True).item()
    virtual = np.load(os.path.join(gen_dir, "virtual_points.npy"))
    painted = np.load(os.path.join(gen_dir, "painted_points.npy"))
    index = np.load(os.path.join(gen_dir, "painted_index.npy"))
    real = np.concatenate([painted[:, :4], painted[:, fields:]], axis=1)
    problems = []
    for name, ours, theirs in (("virtual_points", d["virtual_points"], virtual),
                               ("real_points", d["real_points"], real),
                               ("real_points_indice", d["real_points_indice"], index)):
        if ours.dtype != theirs.dtype or ours.shape != theirs.shape:
            problems.append(f"{name}: {ours.dtype}{ours.shape} vs generate's {theirs.dtype}{theirs.shape}")
        elif atol is not None and ours.dtype == np.float32:
            if not np.allclose(ours, theirs, rtol=0, atol=atol):
                problems.append(f"{name}: differ by {np.abs(ours.astype(float) - theirs).max()} > {atol}")
        elif ours.tobytes() != theirs.tobytes():
            problems.append(f"{name}: values differ (max {np.abs(ours.astype(float) - theirs).max()})")
    if virtual.shape[0] == 0:
        problems.append("no virtual points: the comparison would prove nothing")
    for p in problems:
        print(f"FAIL {pkl}: {p}")
    how = "bit for bit" if atol is None else f"within {atol}"
    print(f"{pkl}: {virtual.shape[0]} virtual, {painted.shape[0]} painted points compared with "
          f"{gen_dir} {how}: {'equal' if not problems else 'DIFFERENT'}")
    return 1 if problems else 0


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "load":
        return load(sys.argv[2])
    if len(sys.argv) in (5, 6) and sys.argv[1] == "compare":
        atol = float(sys.argv[5]) if len(sys.argv) == 6 else None
        return compare(sys.argv[2], sys.argv[3], int(sys.argv[4]), atol)
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main())
