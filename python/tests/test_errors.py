"""Every bad input gives its exception, with a message that names the argument; none crashes
the interpreter. mvp.Error is a ValueError."""
import shutil

import numpy as np
import pytest

import mvp
from conftest import box_mask, frame_dir, pinhole_camera, wall_points

CAMERA = pinhole_camera()
K = [[50, 0, 32], [0, 50, 24], [0, 0, 1]]
T = np.eye(4)


def test_error_is_a_value_error():
    assert issubclass(mvp.Error, ValueError)


@pytest.fixture(scope="module")
def gen():
    return mvp.Generator([CAMERA], depth="nearest")


def detection(**kw):
    d = {"camera": 0, "class_id": 0, "score": 0.9, "mask": box_mask()}
    d.update(kw)
    return d


@pytest.mark.parametrize("points, error, match", [
    (np.zeros(12, np.float32), mvp.Error, r"shape \(12,\)"),
    (np.zeros((4, 2), np.float32), mvp.Error, "fewer than 3 fields"),
    (np.zeros((2, 3, 4), np.float32), mvp.Error, "shape"),
    (np.zeros((4, 3)), TypeError, "float64"),
    ("points", TypeError, "dtype"),
    (None, TypeError, "dtype|float32"),
    (np.zeros((4, 3), np.float32)[::-1], TypeError, "strides"),
])
def test_bad_points(gen, points, error, match):
    with pytest.raises(error, match=match):
        gen.generate(points, [detection()])
    with pytest.raises(error, match=match):
        mvp.voxelize(points, [1, 1, 1], [0, 0, 0, 4, 4, 4])


def test_non_finite_points_are_counted_not_fatal(gen):
    pts = wall_points()
    pts[::3, 0] = np.nan
    pts[1::7, 2] = np.inf
    out = gen.generate(pts, [detection()])
    assert out["stats"]["non_finite_points"] == np.count_nonzero(~np.isfinite(pts[:, :3]).all(1))
    assert np.all(np.isfinite(out["virtual_points"]))
    vox = mvp.voxelize(pts, [1, 1, 1], [0, -5, -5, 20, 5, 5], mode="dynamic")
    assert vox["stats"]["non_finite"] == out["stats"]["non_finite_points"]


@pytest.mark.parametrize("kw, error, match", [
    ({"mask": np.zeros((47, 64), bool)}, mvp.Error, "mask size 64x47 differs"),
    ({"camera": 1}, mvp.Error, "camera index 1 outside"),
    ({"class_id": 10}, mvp.Error, "class id 10 outside"),
    ({"camera": -1}, mvp.Error, "camera"),
    ({"score": float("nan")}, mvp.Error, "score"),
    ({"score": "high"}, TypeError, "score"),
    ({"camera": 0.5}, TypeError, "camera"),
    ({"mask": np.zeros((48, 64), np.float32)}, TypeError, "dtype float32"),
    ({"mask": np.zeros((2, 48, 64), bool)}, mvp.Error, "3-d array"),
    ({"mask": None}, mvp.Error, "missing"),
    ({"mask": {"size": [48, 64], "counts": "0O"}}, mvp.Error, "counts"),  # not summing to H*W
    ({"mask": {"size": [48, 64], "counts": "\x7f\x7f"}}, mvp.Error, "character"),
    ({"mask": {"size": [48, 64], "counts": "W"}}, mvp.Error, "ends inside"),  # truncated
    ({"mask": {"size": [48, 64], "counts": [3072, -1, 1]}}, mvp.Error, "negative"),
    ({"mask": {"size": [48, 64], "counts": [1.5]}}, mvp.Error, "counts"),
    ({"mask": {"size": [48], "counts": "0"}}, mvp.Error, "size"),
    ({"mask": {"counts": "0"}}, mvp.Error, "size"),
    ({"mask": {"size": [-48, 64], "counts": []}}, mvp.Error, "size"),
    ({"mask": None, "labels": np.zeros((48, 64), np.uint16)}, mvp.Error, "value"),
    ({"mask": None, "labels": np.zeros((48, 64), np.float32), "value": 1}, TypeError, "integer"),
])
def test_bad_detections(gen, kw, error, match):
    pts = wall_points()
    with pytest.raises(error, match=match):
        gen.generate(pts, [detection(), detection(**kw)])
    if match not in ("camera index 1 outside", "class id 10 outside", "mask size 64x47 differs"):
        fields = {k: v for k, v in detection(**kw).items()}
        with pytest.raises(error):  # the same checks when a Detection is made
            mvp.Detection(**fields)


@pytest.mark.parametrize("detections, error, match", [
    ("abc", TypeError, "list"),
    ({"camera": 0}, TypeError, "list"),
    (5, TypeError, "list"),
    ([5], TypeError, r"detections\[0\]"),
    ([{"class_id": 0, "mask": box_mask()}], mvp.Error, "camera"),
    ([{"camera": 0, "mask": box_mask()}], mvp.Error, "class_id"),
])
def test_bad_detection_lists(gen, detections, error, match):
    with pytest.raises(error, match=match):
        gen.generate(wall_points(), detections)


def test_bad_samples(gen):
    with pytest.raises(mvp.Error, match=r"samples: expected int32 \[S, 3\]"):
        gen.generate(wall_points(), [detection()], samples=np.zeros((4, 2), np.int32))
    with pytest.raises(mvp.Error, match="samples: .*detection index 3 outside"):
        gen.generate(wall_points(), [detection()], samples=np.array([[3, 1, 1]], np.int32))


@pytest.mark.parametrize("kw, error, match", [
    ({"depth": "deepest"}, mvp.Error, "depth: unknown strategy 'deepest' \\(nearest, knn_idw"),
    ({"sampler": "random"}, mvp.Error, "sampler: unknown sampler 'random' \\(uniform"),
    ({"points_per_mask": 0}, mvp.Error, "points_per_mask: 0"),
    ({"parity": True, "depth": "bilinear"}, mvp.Error, "parity"),
    ({"classes": ["car", "car"]}, mvp.Error, "appears twice"),
    ({"classes": []}, mvp.Error, "no classes"),
    ({"max_pixel_distance": -1.0}, mvp.Error, "max_pixel_distance"),
    ({"seed": -1}, TypeError, ""),
])
def test_bad_generator_options(kw, error, match):
    with pytest.raises(error, match=match):
        mvp.Generator([CAMERA], **kw)


def test_bad_camera_lists():
    with pytest.raises(mvp.Error, match="cameras is empty"):
        mvp.Generator([])
    with pytest.raises(TypeError, match=r"cameras\[1\]: expected mvp.Camera"):
        mvp.Generator([CAMERA, "front"])
    with pytest.raises(TypeError, match="cameras"):
        mvp.Generator(CAMERA)


@pytest.mark.parametrize("args, kw, error, match", [
    (([[1, 0], [0, 1]], T, (64, 48)), {}, mvp.Error, "K: shape 2x2, expected 3x3"),
    (([[50, 1, 32], [0, 50, 24], [0, 0, 1]], T, (64, 48)), {}, mvp.Error, "skew|K"),
    ((K, np.diag([2.0, 1, 1, 1]), (64, 48)), {}, mvp.Error, "T_cam_from_lidar: rotation is not orthonormal"),
    ((K, np.diag([-1.0, 1, 1, 1]), (64, 48)), {}, mvp.Error, "T_cam_from_lidar"),
    ((K, np.ones((4, 4)), (64, 48)), {}, mvp.Error, "T_cam_from_lidar: last row"),
    ((K, np.full((4, 4), np.nan), (64, 48)), {}, mvp.Error, "not finite"),
    ((K, np.eye(3), (64, 48)), {}, mvp.Error, "T_cam_from_lidar: shape 3x3"),
    ((K, T, (0, 48)), {}, mvp.Error, "image size 0x48"),
    ((K, T, (64,)), {}, TypeError, "size"),
    ((K, T, (64, 48)), {"distortion": [0.1]}, mvp.Error, "distortion"),
])
def test_bad_cameras(args, kw, error, match):
    with pytest.raises(error, match=match):
        mvp.Camera.pinhole(*args, **kw)


def test_bad_camera_models():
    with pytest.raises(mvp.Error, match=r"camera model 'orthographic' is unknown \(pinhole, opencv, fisheye\)"):
        mvp.Camera("orthographic", K, T, (64, 48))
    with pytest.raises(mvp.Error, match="need 4: k1 k2 p1 p2"):
        mvp.Camera.opencv(K, T, (64, 48), [0.1, 0.2, 0.3])
    with pytest.raises(mvp.Error, match="exactly 4"):
        mvp.Camera.fisheye(K, T, (64, 48), [0.1])


def test_bad_motion_compensation():
    with pytest.raises(mvp.Error, match="global_from_ego_at_lidar"):
        mvp.motion_compensated(T, T, np.diag([1.0, 1, 3, 1]), T)


def test_bad_frames(tmp_path):
    with pytest.raises(mvp.Error, match="not a frame directory"):
        mvp.load_frame(tmp_path / "missing")
    broken = tmp_path / "frame"
    shutil.copytree(frame_dir("kitti/000001"), broken)
    data = (broken / "lidar.bin").read_bytes()
    (broken / "lidar.bin").write_bytes(data[:-6])
    with pytest.raises(mvp.Error, match="lidar.bin"):
        mvp.load_frame(broken)
    (broken / "lidar.bin").write_bytes(data)
    (broken / "calib.json").write_text("{")
    with pytest.raises(mvp.Error, match="calib.json"):
        mvp.load_frame(broken)


@pytest.mark.parametrize("kw, match", [
    ({"mode": "median"}, "mode: unknown mode 'median' \\(mean, split, hard, dynamic"),
    ({"mode": "hard", "order": "random"}, "order: unknown value 'random'"),
    ({"boundary": "open"}, "boundary: unknown value 'open'"),
    ({"voxel_size": [1, 1]}, "voxel_size: expected 3 numbers"),
    ({"point_range": [0, 0, 0, 4.5, 4, 4], "voxel_size": [1, 1, 1]}, "not a whole number"),
    ({"voxel_size": [0, 1, 1]}, "voxel_size.x"),
    ({"point_range": [0, 0, 0, 0, 4, 4]}, "range_max.x"),
    ({"mode": "hard", "max_points": 0}, "max_points = 0"),
    ({"mode": "hard", "max_voxels": 0}, "max_voxels = 0"),
    ({"mode": "split"}, "virtual: mode='split' needs"),
    ({"virtual": np.zeros((3, 3), np.float32)}, "virtual: only mode='split'"),
    ({"max_points": 5}, "max_points: only mode='hard'"),
    ({"preset": "voxelnet"}, "preset: unknown preset 'voxelnet'"),
    ({"preset": "centerpoint"}, "num_fields\\(\\) = 4"),
    ({"preset": "centerpoint", "mode": "hard"}, "does not go with preset"),
    ({"voxel_size": None}, "needs voxel_size and point_range"),
])
def test_bad_voxelize_arguments(kw, match):
    args = {"voxel_size": [1, 1, 1], "point_range": [0, 0, 0, 4, 4, 4]}
    args.update(kw)
    if "preset" in kw:
        args.pop("voxel_size")
        args.pop("point_range")
    with pytest.raises(mvp.Error, match=match):
        mvp.voxelize(np.zeros((10, 4), np.float32), **args)
