"""The module's surface: stubs and docstrings that match it, cameras against numpy oracles,
masks in every form, and generation on scenes whose answer is known."""
import ast
import json
import os
import pathlib
import re

import numpy as np
import pytest

import mvp
from conftest import assert_identical, box_mask, nuscenes_dir, pinhole_camera, wall_points

STUB = pathlib.Path(os.environ.get("MVP_SOURCE_DIR", pathlib.Path(__file__).parents[2])) / \
    "python" / "mvp" / "__init__.pyi"
STUB_ALIASES = {"ArrayLike", "PathLike", "Mask", "DetectionLike"}


def signature_names(doc):
    """Parameter names of the first line of a pybind11 docstring, 'name(a: T, b: U = x) -> R'."""
    line = doc.splitlines()[0]
    inner, depth, parts, cur = line[line.index("(") + 1:], 0, [], ""
    for ch in inner:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            if depth == 0:
                break
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    return [p.split(":")[0].strip() for p in parts if p.strip() and p.split(":")[0].strip() != "self"]


def stub_tree():
    return ast.parse(STUB.read_text())


def stub_params(fn):
    return [a.arg for a in fn.args.args if a.arg != "self"]


def test_stubs_name_exactly_the_module():
    tree = stub_tree()
    top = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            top.add(node.target.id)
        elif isinstance(node, ast.Assign):
            top.update(t.id for t in node.targets)
    assert top - STUB_ALIASES == set(mvp.__all__) | {"__version__"}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            assert stub_params(node) == signature_names(getattr(mvp, node.name).__doc__), node.name
        if isinstance(node, ast.ClassDef) and node.name != "Error":
            cls = getattr(mvp, node.name)
            members = {f.name: f for f in node.body if isinstance(f, ast.FunctionDef)}
            public = {n for n in dir(cls) if not n.startswith("_")}
            assert set(members) - {"__init__"} == public, node.name
            for name, fn in members.items():
                if any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list):
                    continue
                doc = getattr(cls, name).__doc__
                assert stub_params(fn) == signature_names(doc), f"{node.name}.{name}"


def test_help_explains_every_argument():
    for fn, doc in [(mvp.Generator.__init__, mvp.Generator.__doc__),
                    (mvp.Generator.generate, mvp.Generator.generate.__doc__),
                    (mvp.voxelize, mvp.voxelize.__doc__),
                    (mvp.load_frame, mvp.load_frame.__doc__),
                    (mvp.Detection.__init__, mvp.Detection.__doc__),
                    (mvp.Camera.__init__, mvp.Camera.__doc__)]:
        body = doc.split("\n", 1)[1] if doc.startswith(fn.__name__) else doc
        for name in signature_names(fn.__doc__):
            assert re.search(rf"\b{name}\b", body), f"{fn.__qualname__}: {name} is not explained"


def test_choices_come_from_the_policy_lists():
    assert mvp.depth_strategies[:3] == ("nearest", "knn_idw", "bilinear")
    assert "foreground" in mvp.depth_strategies and mvp.samplers == ("uniform", "stratified")
    for name in mvp.depth_strategies + mvp.samplers:
        assert name in mvp.Generator.__doc__
    for name in mvp.voxel_modes:
        assert name in mvp.voxelize.__doc__
    for model in mvp.camera_models:
        assert getattr(mvp.Camera, model)(np.diag([100.0, 100, 1]), np.eye(4), (10, 10),
                                          [0.0] * {"pinhole": 0, "opencv": 4, "fisheye": 4}.get(
                                              model, 0)).model == model


def test_camera_properties_and_pinhole_projection():
    K = np.array([[500.0, 0, 320.5], [0, 480.0, 240.25], [0, 0, 1]])
    R = rotation(0.3, -0.2, 0.1)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, [0.1, -0.2, 0.3]
    cam = mvp.Camera.pinhole(K, T, (640, 480))
    assert cam.model == "pinhole" and cam.size == (640, 480) and cam.distortion == []
    assert np.array_equal(cam.K, K) and np.array_equal(cam.T_cam_from_lidar, T)
    rng = np.random.default_rng(1)
    pts = np.concatenate([rng.uniform(-20, 20, (2000, 3)), rng.uniform(0, 1, (2000, 1))], 1)
    pts = pts.astype(np.float32)
    proj = cam.project(pts)
    p_cam = pts[:, :3].astype(np.float64) @ R.T + T[:3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * p_cam[:, 0] / p_cam[:, 2] + K[0, 2]
        v = K[1, 1] * p_cam[:, 1] / p_cam[:, 2] + K[1, 2]
    inside = (p_cam[:, 2] > 0) & (u >= 0) & (u < 640) & (v >= 0) & (v < 480)
    near_edge = (np.abs(u) < 1e-3) | (np.abs(u - 640) < 1e-3) | (np.abs(v) < 1e-3) | (np.abs(v - 480) < 1e-3)
    got = np.zeros(len(pts), bool)
    got[proj["index"]] = True
    assert np.array_equal(got[~near_edge], inside[~near_edge])
    assert np.all(np.diff(proj["index"]) > 0)
    np.testing.assert_allclose(proj["uv"][:, 0], u[proj["index"]], atol=2e-3)
    np.testing.assert_allclose(proj["uv"][:, 1], v[proj["index"]], atol=2e-3)
    np.testing.assert_allclose(proj["depth"], p_cam[proj["index"], 2], rtol=1e-6, atol=1e-5)


def test_opencv_projection_against_numpy():
    K = np.array([[400.0, 0, 300], [0, 400, 200], [0, 0, 1]])
    k1, k2, p1, p2, k3 = -0.2, 0.05, 1e-3, -2e-3, 1e-3
    cam = mvp.Camera.opencv(K, np.eye(4), (600, 400), [k1, k2, p1, p2, k3])
    rng = np.random.default_rng(2)
    p = np.stack([rng.uniform(-0.5, 0.5, 500), rng.uniform(-0.4, 0.4, 500), np.ones(500)], 1) * \
        rng.uniform(2, 30, (500, 1))
    proj = cam.project(p.astype(np.float32))
    x, y = p[:, 0] / p[:, 2], p[:, 1] / p[:, 2]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    i = proj["index"]
    assert len(i) > 400
    np.testing.assert_allclose(proj["uv"][:, 0], 400 * xd[i] + 300, atol=2e-3)
    np.testing.assert_allclose(proj["uv"][:, 1], 400 * yd[i] + 200, atol=2e-3)


def rotation(a, b, c):
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def rigid(a, b, c, t):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rotation(a, b, c), t
    return m


def test_motion_compensation_is_the_chain():
    A, B, C, D = (rigid(0.1, 0.2, 0.3, [1, 2, 3]), rigid(-0.3, 0.1, 2.0, [400, 1100, 8]),
                  rigid(-0.31, 0.1, 2.01, [400.4, 1100.2, 8]), rigid(0, 0, 1.57, [0.9, 0, 1.8]))
    np.testing.assert_allclose(mvp.motion_compensated(A, B, C, D), A @ np.linalg.inv(B) @ C @ D,
                               atol=1e-9)


def test_motion_compensation_reproduces_the_nuscenes_calibration():
    calib = json.loads((nuscenes_dir() / "calib.json").read_text())
    lidar = calib["lidar"]
    for name, c in calib["cameras"].items():
        T = mvp.motion_compensated(np.linalg.inv(c["T_ego_from_cam"]),
                                   c["T_global_from_ego_at_cam_time_derived"],
                                   lidar["T_global_from_ego"], lidar["T_ego_from_lidar"])
        # The derived pose and the matrices are float32-rounded (data/README.md).
        np.testing.assert_allclose(T, c["T_cam_from_lidar"], atol=5e-4, err_msg=name)


def test_masks_in_every_form_are_the_same_mask():
    mask = np.zeros((48, 64), bool)
    mask[5:20, 3:9] = True
    mask[30, 40:60] = True
    mask[0, 0] = mask[47, 63] = True
    labels = np.zeros((48, 64), np.int32)
    labels[mask] = 7
    labels[40:45, 10:20] = 3
    ref = mvp.Detection(0, 1, 0.5, mask)
    rle = ref.to_rle()
    forms = {"uint8": mask.astype(np.uint8) * 9, "Fortran": np.asfortranarray(mask),
             "strided": np.repeat(mask, 2, axis=1)[:, ::2], "rle bytes": rle,
             "rle str": {"size": rle["size"], "counts": rle["counts"].decode()},
             "rle list": {"size": list(rle["size"]), "counts": column_runs(mask)}}
    for name, m in forms.items():
        d = mvp.Detection(0, 1, 0.5, m)
        assert_identical(d.to_array(), mask, name)
    for dtype in (np.uint8, np.uint16, np.int32, np.int64):
        assert_identical(mvp.Detection(0, 1, labels=labels.astype(dtype), value=7).to_array(), mask,
                         f"labels {dtype}")
    assert ref.num_pixels == mask.sum() and ref.box == (0, 0, 64, 48) and ref.size == (64, 48)
    assert (ref.camera, ref.class_id, ref.score) == (0, 1, 0.5)


def column_runs(mask):
    flat = mask.ravel(order="F").astype(np.int8)
    change = np.flatnonzero(np.diff(np.concatenate([[0], flat, [1 - flat[-1]]])))
    return np.diff(np.concatenate([[0], change])).tolist()


def test_rle_of_a_small_mask_by_hand():
    # Column-major: column 0 is empty, column 1 has rows 0 and 1, column 2 is empty, so the runs
    # are 3 zeros, 2 ones, 4 zeros; compressed, each count below 16 is one character '0' + c.
    mask = np.array([[0, 1, 0], [0, 1, 0], [0, 0, 0]], bool)
    assert mvp.Detection(0, 0, 1.0, mask).to_rle() == {"size": (3, 3), "counts": b"324"}
    assert_identical(mvp.Detection(0, 0, 1.0, {"size": [3, 3], "counts": "324"}).to_array(), mask)


def test_a_wall_gets_its_virtual_points_on_it():
    """A camera looking at a flat wall 10 m ahead: every virtual point of a mask on the wall lies
    on it, with the mask's class and score, for every strategy."""
    cam = pinhole_camera()
    dets = [mvp.Detection(0, 3, 0.8, box_mask())]
    for depth in mvp.depth_strategies:
        out = mvp.Generator([cam], depth=depth, seed=1).generate(wall_points(), dets)
        v = out["virtual_points"]
        assert v.shape == (50, 14), depth
        np.testing.assert_allclose(v[:, 0], 10.0, atol=1e-4, err_msg=depth)
        assert np.all(v[:, 3 + 3] == 1) and np.all(v[:, 3:13].sum(1) == 1) and np.all(v[:, 13] == np.float32(0.8))
        np.testing.assert_allclose(out["virtual_depth"], 10.0, atol=1e-4)
        uv = out["virtual_uv"]
        assert np.all((uv[:, 0] >= 16) & (uv[:, 0] < 48) & (uv[:, 1] >= 12) & (uv[:, 1] < 36))
        assert np.all(out["virtual_meta"][:, :2] == 0)
    # Painted points: the wall points whose pixel is inside the box.
    proj = cam.project(wall_points())
    px = np.floor(proj["uv"]).astype(int)
    inside = proj["index"][(px[:, 0] >= 16) & (px[:, 0] < 48) & (px[:, 1] >= 12) & (px[:, 1] < 36)]
    assert_identical(out["real_points_indice"], inside.astype(np.int64))
    assert_identical(out["real_points"][:, :4], wall_points()[inside], "painted fields")


def test_seeds_and_sweeps_select_the_samples():
    cam, dets = pinhole_camera(), [mvp.Detection(0, 0, 1.0, box_mask())]
    run = lambda seed, sweep=0: mvp.Generator([cam], seed=seed).generate(  # noqa: E731
        wall_points(), dets, sweep=sweep)["virtual_uv"]
    assert_identical(run(4), run(4))
    assert not np.array_equal(run(4), run(5)) and not np.array_equal(run(4), run(4, sweep=1))


def test_frame_and_demo_scene():
    frame = mvp.load_frame(nuscenes_dir())
    lines = [l for l in (nuscenes_dir() / "boxes.txt").read_text().splitlines() if l and l[0] != "#"]
    assert frame.boxes.shape == (len(lines), 7) and len(frame.box_classes) == len(lines)
    assert frame.points.dtype == np.float32 and frame.points.shape == (34688, 5)
    assert frame.fields[:4] == ["x", "y", "z", "intensity"] and frame.dataset == "nuscenes"
    assert [c.size for c in frame.cameras] == [(1600, 900)] * 6
    demo = mvp.demo_scene()
    assert demo.points.shape[1] == 5 and len(demo.cameras) == 6 and len(demo.detections) > 50
    # The exact depth at the pixel of a lidar point the camera sees is that point's depth, up to
    # the lidar's 2 cm range noise, wherever the camera sees the same surface (the lidar sits
    # elsewhere, so not everywhere).
    proj = demo.cameras[0].project(demo.points)
    truth = demo.depth_at(0, proj["uv"][:, 0], proj["uv"][:, 1])
    close = np.abs(truth - proj["depth"]) < 0.1
    assert close.mean() > 0.9
    with pytest.raises(mvp.Error):
        demo.depth_at(6, [1.0], [1.0])


def test_readme_python_example(capsys, monkeypatch):
    """The README's Python block runs from the repository root and prints what it says."""
    readme = (STUB.parents[2] / "README.md").read_text()
    block = readme.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(STUB.parents[2])
    exec(compile(block, "README.md", "exec"), {})
    assert capsys.readouterr().out.strip() == "(3150, 14) (1682, 16)"
