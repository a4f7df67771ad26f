"""mvp.voxelize: every mode equals the C++ library called without the bindings
(pool_reference.cpp) bit for bit; hard and dynamic equal numpy oracles written here from the
spconv/mmcv/det3d definitions, mean and split equal numpy means to float precision."""
import subprocess

import numpy as np
import pytest

import mvp
from conftest import assert_identical, executable

SIZE = [0.5, 0.5, 0.4]
RANGE = [-10.0, -10.0, -2.0, 10.0, 10.0, 2.0]
ORDERS = ["sorted", "first_seen", "first_seen_det3d"]


def clustered(n=4000, fields=5, seed=0):
    """Points in clusters (several per voxel), a few NaN, outside and on-boundary points."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform([-11, -11, -2.5], [11, 11, 2.5], size=(60, 3))
    xyz = centres[rng.integers(0, 60, n)] + rng.normal(0, 0.3, size=(n, 3))
    pts = np.concatenate([xyz, rng.uniform(0, 1, size=(n, fields - 3))], axis=1).astype(np.float32)
    pts[::97, 1] = np.nan
    pts[5::131, 0] = np.inf
    pts[7::113, :3] = [10.0, 0.25, 2.0]  # on the max faces (inside only for the closed rule)
    pts[9::89, :3] = [-10.0, -10.0, -2.0]  # on the min corner
    pts[11::71, :3] = [0.5, 1.0, 0.4]  # on interior boundaries
    return pts


def reference(mode, points, virtual=None, size=SIZE, point_range=RANGE, closed=False,
              max_points=35, max_voxels=20000, order="sorted", tmp=None):
    """The C++ library's arrays for the same call (pool_reference.cpp)."""
    np.save(tmp / "points.npy", np.ascontiguousarray(points, dtype=np.float32))
    vpath = "-"
    if virtual is not None:
        np.save(tmp / "virtual.npy", np.ascontiguousarray(virtual, dtype=np.float32))
        vpath = tmp / "virtual.npy"
    out = tmp / f"ref_{mode}"
    out.mkdir(exist_ok=True)
    args = [executable("MVP_POOL_REFERENCE"), mode, tmp / "points.npy", vpath, out,
            *point_range, *size, int(closed), max_points, max_voxels, ORDERS.index(order)]
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    arrays = {f.stem: np.load(f) for f in out.glob("*.npy")}
    names = ["num_points", "non_finite", "out_of_range", "rejected", "num_voxels",
             "dropped_voxels", "dropped_points"]
    arrays["stats"] = dict(zip(names, arrays.pop("stats").tolist()))
    return arrays


def compare_with_reference(got, ref, what):
    for key, value in ref.items():
        if key == "stats":
            assert got["stats"] == value, what
        else:
            assert_identical(got[key], value, f"{what}: {key}")


# --- numpy oracles ------------------------------------------------------------------------

def voxel_coords(points, size=SIZE, point_range=RANGE, closed=False):
    """(z, y, x) int32 rows and the inside mask, in float32 as the library and the reference."""
    p = points[:, :3].astype(np.float32)
    lo = np.array(point_range[:3], dtype=np.float32)
    hi = np.array(point_range[3:], dtype=np.float32)
    s = np.array(size, dtype=np.float32)
    with np.errstate(invalid="ignore"):
        inside = np.all((p >= lo) & ((p <= hi) if closed else (p < hi)), axis=1)
        c = np.floor((p - lo) / s)
    dims = np.round((hi.astype(np.float64) - lo) / s.astype(np.float64)).astype(np.int64)
    c = np.where(inside[:, None], c, 0).astype(np.int64)
    if not closed:
        c = np.minimum(c, dims - 1)  # a quotient that rounds up to dims stays in the last voxel
    return c[:, ::-1].astype(np.int32), inside


def dynamic_oracle(points, **grid):
    zyx, inside = voxel_coords(points, **grid)
    coords, inverse, counts = np.unique(zyx[inside], axis=0, return_inverse=True,
                                        return_counts=True)
    point_voxel = np.full(len(points), -1, dtype=np.int32)
    point_voxel[inside] = inverse.ravel()
    return {"point_voxel": point_voxel, "coords": coords.astype(np.int32),
            "num_points": counts.astype(np.int32)}


def hard_oracle(points, max_points, max_voxels, order, **grid):
    """spconv/mmcv hard voxelization, point by point as they define it."""
    zyx, inside = voxel_coords(points, **grid)
    keys = [tuple(k) for k in zyx]
    if order == "sorted":
        kept = sorted({keys[i] for i in np.flatnonzero(inside)})[:max_voxels]
        slot = {k: v for v, k in enumerate(kept)}
        stop = len(points)
    else:
        slot, stop = {}, len(points)
        for i in np.flatnonzero(inside):
            if keys[i] not in slot:
                if len(slot) == max_voxels:
                    if order == "first_seen_det3d":  # det3d's points_to_voxel: break
                        stop = i
                        break
                    continue  # mmcv: a point of a new voxel past the cap is skipped
                slot[keys[i]] = len(slot)
    m = len(slot)
    voxels = np.zeros((m, max_points, points.shape[1]), dtype=np.float32)
    num = np.zeros(m, dtype=np.int32)
    coords = np.zeros((m, 3), dtype=np.int32)
    for i in np.flatnonzero(inside[:stop]):
        v = slot.get(keys[i])
        if v is None:
            continue
        coords[v] = keys[i]
        if num[v] < max_points:
            voxels[v, num[v]] = points[i]
            num[v] += 1
    return {"voxels": voxels, "coords": coords, "num_points": num}


def mean_oracle(groups, **grid):
    """Per voxel of all groups' points: the float64 mean of each group's fields (zeros for a
    group with no point in the voxel) and the counts."""
    zyx = [voxel_coords(g, **grid) for g in groups]
    coords, inverse = np.unique(np.concatenate([z[inside] for z, inside in zyx]), axis=0,
                                return_inverse=True)
    inverse = inverse.ravel()
    features, counts, start = [], [], 0
    for g, (z, inside) in zip(groups, zyx):
        idx = inverse[start:start + np.count_nonzero(inside)]
        start += len(idx)
        sums = np.zeros((len(coords), g.shape[1]))
        np.add.at(sums, idx, g[inside].astype(np.float64))
        n = np.bincount(idx, minlength=len(coords))
        features.append(np.where(n[:, None] > 0, sums / np.maximum(n, 1)[:, None], 0))
        counts.append(n)
    return coords.astype(np.int32), np.concatenate(features, axis=1), counts


# --- tests --------------------------------------------------------------------------------

@pytest.mark.parametrize("closed", [False, True])
def test_dynamic(closed, tmp_path):
    pts = clustered()
    got = mvp.voxelize(pts, SIZE, RANGE, mode="dynamic", boundary="closed" if closed else None)
    compare_with_reference(got, reference("dynamic", pts, closed=closed, tmp=tmp_path), "dynamic")
    for key, value in dynamic_oracle(pts, closed=closed).items():
        assert_identical(got[key], value, f"dynamic oracle: {key}")
    s = got["stats"]
    assert s["non_finite"] == np.count_nonzero(~np.isfinite(pts[:, :3]).all(axis=1))
    assert s["num_points"] == s["non_finite"] + s["out_of_range"] + s["rejected"] + \
        np.count_nonzero(got["point_voxel"] >= 0)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("caps", [(35, 20000), (3, 40)])
def test_hard(order, caps, tmp_path):
    pts = clustered()
    max_points, max_voxels = caps
    got = mvp.voxelize(pts, SIZE, RANGE, mode="hard", max_points=max_points,
                       max_voxels=max_voxels, order=order)
    ref = reference("hard", pts, max_points=max_points, max_voxels=max_voxels, order=order,
                    tmp=tmp_path)
    compare_with_reference(got, ref, f"hard {order} {caps}")
    for key, value in hard_oracle(pts, max_points, max_voxels, order).items():
        assert_identical(got[key], value, f"hard oracle {order} {caps}: {key}")
    if caps == (3, 40):
        assert got["stats"]["dropped_voxels"] > 0 and got["stats"]["dropped_points"] > 0


def test_mean(tmp_path):
    pts = clustered(fields=6)
    got = mvp.voxelize(pts, SIZE, RANGE, mode="mean")
    compare_with_reference(got, reference("mean", pts, tmp=tmp_path), "mean")
    coords, features, (count,) = mean_oracle([pts])
    assert_identical(got["coords"], coords, "mean coords")
    assert_identical(got["num_points"], count.astype(np.int32), "mean num_points")
    np.testing.assert_allclose(got["features"], features, rtol=1e-5, atol=2e-6)


def test_split(tmp_path):
    real = clustered(n=3000, fields=5, seed=1)
    virt = clustered(n=1500, fields=16, seed=2)
    got = mvp.voxelize(real, SIZE, RANGE, mode="split", virtual=virt)
    compare_with_reference(got, reference("split", real, virt, tmp=tmp_path), "split")
    coords, features, (n_real, n_virtual) = mean_oracle([real, virt])
    assert_identical(got["coords"], coords, "split coords")
    assert_identical(got["num_real"], n_real.astype(np.int32), "num_real")
    assert_identical(got["num_virtual"], n_virtual.astype(np.int32), "num_virtual")
    assert got["real_channels"] == 5 and got["features"].shape == (len(coords), 21)
    np.testing.assert_allclose(got["features"], features, rtol=1e-5, atol=2e-6)
    # An empty virtual cloud: the real means and zeros.
    empty = mvp.voxelize(real, SIZE, RANGE, mode="split", virtual=np.zeros((0, 16), np.float32))
    assert np.all(empty["features"][:, 5:] == 0) and np.all(empty["num_virtual"] == 0)


def centerpoint_rows(n=3000, seed=4):
    """The reference's 16-field layout: real (indicator 1), painted (0), virtual (-1) rows,
    and a few with an invalid indicator."""
    rng = np.random.default_rng(seed)
    rows = np.zeros((n, 16), dtype=np.float32)
    rows[:, :3] = rng.uniform([-53, -53, -4.9], [53, 53, 2.9], size=(n, 3)) / 50  # dense
    kind = rng.choice([1.0, 0.0, -1.0], size=n, p=[0.6, 0.15, 0.25]).astype(np.float32)
    rows[:, 3] = rng.uniform(0, 1, n)
    onehot = np.eye(10, dtype=np.float32)[rng.integers(0, 10, n)]
    rows[:, 3:13] = np.where(kind[:, None] == 1, 1, onehot)
    rows[kind == 1, 3] = rng.uniform(0, 1, np.count_nonzero(kind == 1))  # intensity
    rows[:, 13] = np.where(kind == 1, 1, rng.uniform(0.05, 1, n))
    rows[:, 14] = kind
    rows[:, 15] = rng.choice([0.0, 0.05, 0.1], size=n)
    rows[::53, 14] = 0.5  # rejected
    return rows


def test_centerpoint_preset(tmp_path):
    rows = centerpoint_rows()
    got = mvp.voxelize(rows, preset="centerpoint")
    ref = reference("split_centerpoint", rows, size=[0.075, 0.075, 0.2],
                    point_range=[-54, -54, -5, 54, 54, 3], closed=True, tmp=tmp_path)
    compare_with_reference(got, ref, "centerpoint")
    assert got["features"].shape[1] == 21 and got["real_channels"] == 5
    assert got["stats"]["rejected"] == len(rows[::53])
    # The 21 channels from their definition (docs/POOLING.md), in numpy.
    ok = np.isin(rows[:, 14], [1.0, 0.0, -1.0])
    real = rows[ok & (rows[:, 14] == 1)][:, [0, 1, 2, 3, 15]]
    other = rows[ok & (rows[:, 14] != 1)]
    virt = np.concatenate([other[:, :14], other[:, 15:16], other[:, 14:15] + 1], axis=1)
    grid = dict(size=[0.075, 0.075, 0.2], point_range=[-54, -54, -5, 54, 54, 3], closed=True)
    coords, features, _ = mean_oracle([real, virt], **grid)
    assert_identical(got["coords"], coords, "centerpoint coords")
    np.testing.assert_allclose(got["features"], features, rtol=1e-5, atol=2e-6)
    # mode='split' with the preset is the same thing.
    same = mvp.voxelize(rows, preset="centerpoint", mode="split")
    assert_identical(same["features"], got["features"], "preset mode=split")


def test_pointpillars_preset(tmp_path):
    pts = clustered(n=6000, fields=4) * np.float32(4)
    got = mvp.voxelize(pts, preset="pointpillars")
    ref = reference("hard", pts, size=[0.2, 0.2, 8], point_range=[-51.2, -51.2, -5, 51.2, 51.2, 3],
                    max_points=20, max_voxels=30000, order="first_seen_det3d", tmp=tmp_path)
    compare_with_reference(got, ref, "pointpillars")
    small = mvp.voxelize(pts, preset="pointpillars", max_voxels=50)
    oracle = hard_oracle(pts, 20, 50, "first_seen_det3d", size=[0.2, 0.2, 8],
                         point_range=[-51.2, -51.2, -5, 51.2, 51.2, 3])
    for key, value in oracle.items():
        assert_identical(small[key], value, f"pointpillars max_voxels=50: {key}")


@pytest.mark.parametrize("mode", ["mean", "hard", "dynamic"])
def test_real_sweep(mode, nuscenes, tmp_path):
    """The nuScenes sweep of data/ on CenterPoint's grid, against the C++ library."""
    grid = dict(size=[0.075, 0.075, 0.2], point_range=[-54, -54, -5, 54, 54, 3])
    got = mvp.voxelize(nuscenes.points, grid["size"], grid["point_range"], mode=mode)
    ref = reference(mode, nuscenes.points, tmp=tmp_path, **grid)
    compare_with_reference(got, ref, f"nuScenes {mode}")
    assert got["stats"]["num_voxels"] > 10000


def test_strided_inputs_give_the_same_voxels():
    pts = clustered(fields=5)
    base = mvp.voxelize(pts, SIZE, RANGE, mode="mean")
    padded = np.zeros((len(pts), 8), np.float32)
    padded[:, :5] = pts
    fortran = np.asfortranarray(pts)
    for name, view in [("padded rows", padded[:, :5]), ("column-major", fortran)]:
        got = mvp.voxelize(view, SIZE, RANGE, mode="mean")
        for key in ("features", "coords", "num_points"):
            assert_identical(got[key], base[key], f"{name}: {key}")


@pytest.mark.parametrize("mode", ["mean", "split", "hard", "dynamic"])
def test_recycled_buffers_hold_no_stale_values(mode, tmp_path):
    """Output vectors go back to voxelize when numpy frees them; a later call on a smaller cloud
    reuses them (already sized, not cleared) and must still equal a fresh C++ call."""
    big, small = clustered(n=6000, fields=5, seed=8), clustered(n=700, fields=5, seed=9)
    virt_big, virt_small = clustered(n=3000, fields=16, seed=10), clustered(n=200, fields=16, seed=11)
    kw = {"mode": mode, **({"virtual": virt_big} if mode == "split" else {})}
    for _ in range(3):  # fill both kept vectors of every field with the big cloud's values
        first = mvp.voxelize(big, SIZE, RANGE, **kw)
        second = mvp.voxelize(big, SIZE, RANGE, **kw)
        del first, second
    kw = {"mode": mode, **({"virtual": virt_small} if mode == "split" else {})}
    got = mvp.voxelize(small, SIZE, RANGE, **kw)
    ref = reference(mode, small, virt_small if mode == "split" else None, tmp=tmp_path)
    compare_with_reference(got, ref, f"recycled {mode}")
    keep = got["coords"]
    del got
    again = mvp.voxelize(big, SIZE, RANGE, mode=mode,
                         **({"virtual": virt_big} if mode == "split" else {}))
    assert not np.shares_memory(keep, again["coords"])  # a live array's buffer is never reused
