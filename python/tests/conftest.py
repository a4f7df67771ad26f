"""Shared fixtures of the Python module's tests (run by CTest: python/CMakeLists.txt).

The real frames of data/ are required: a test that needs them and cannot find them fails (never
skips). MVP_DATA_DIR overrides the directory CMake configured (MVP_DEFAULT_DATA_DIR); MVP_TOOL
is the `mvp` executable, MVP_POOL_REFERENCE the C++ pooling oracle (pool_reference.cpp).
"""
import os
import pathlib
import subprocess

import numpy as np
import pytest

import mvp

FRAME_IDS = ["kitti/000000", "kitti/000001", "kitti/000002", "kitti/000008",
             "nuscenes/ca9a282c9e77460f8360f564131a8af5"]


def data_dir():
    d = os.environ.get("MVP_DATA_DIR") or os.environ.get("MVP_DEFAULT_DATA_DIR")
    if not d or not (pathlib.Path(d) / "kitti").is_dir() or not (pathlib.Path(d) / "nuscenes").is_dir():
        pytest.fail(f"test data not found at {d!r} (expected kitti/ and nuscenes/; set MVP_DATA_DIR)")
    return pathlib.Path(d)


def frame_dir(frame_id):
    return data_dir() / frame_id


def nuscenes_dir():
    return frame_dir(FRAME_IDS[-1])


def executable(variable):
    path = os.environ.get(variable)
    if not path or not os.access(path, os.X_OK):
        pytest.fail(f"{variable} is not set to an executable ({path!r}); run the tests through ctest")
    return path


def run_tool(*args):
    """Runs `mvp ARGS...`, failing the test with its output if it fails."""
    r = subprocess.run([executable("MVP_TOOL"), *map(str, args)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.fail(f"mvp {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r


def assert_identical(a, b, what=""):
    """Same dtype, shape and bytes: equality bit for bit (NaN payloads and -0 included)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype, f"{what}: dtype {a.dtype} != {b.dtype}"
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    assert np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes(), \
        f"{what}: values differ at {np.argwhere(a != b)[:5].tolist()}"


@pytest.fixture(scope="session")
def nuscenes():
    return mvp.load_frame(nuscenes_dir())


def pinhole_camera(width=64, height=48, f=50.0):
    """A small pinhole camera looking along lidar +x (camera z = lidar x)."""
    K = [[f, 0, width / 2], [0, f, height / 2], [0, 0, 1]]
    T = [[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]]
    return mvp.Camera.pinhole(K, T, (width, height))


def wall_points(x=10.0, n=21, extent=2.0):
    """A wall of points at lidar x, spanning y and z, with intensity: float32 [n * n, 4]."""
    ys, zs = np.meshgrid(np.linspace(-extent, extent, n), np.linspace(-extent, extent, n))
    pts = np.stack([np.full(ys.size, x), ys.ravel(), zs.ravel(), np.linspace(0, 1, ys.size)], axis=1)
    return pts.astype(np.float32)


def box_mask(width=64, height=48, x0=16, y0=12, x1=48, y1=36):
    m = np.zeros((height, width), dtype=bool)
    m[y0:y1, x0:x1] = True
    return m
