"""Zero-copy in, owning arrays out, lifetimes and reference counts."""
import gc
import resource
import sys

import numpy as np
import pytest

import mvp
from conftest import assert_identical


def address(a):
    return a.__array_interface__["data"][0]


def test_float32_inputs_are_read_in_place():
    base = np.arange(40 * 8, dtype=np.float32).reshape(40, 8)
    cases = {
        "C-contiguous": (base, 8, 1),
        "padded rows": (base[:, :5], 8, 1),
        "every other column": (base[:, ::2], 8, 2),
        "every third row": (base[::3], 24, 1),
        "column-major": (np.asfortranarray(base), 1, 40),
        "one point": (base[3:4, :4], 4, 1),
    }
    for name, (a, point_stride, field_stride) in cases.items():
        layout = mvp.point_layout(a)
        assert layout["address"] == address(a), name
        assert not layout["copied"], name
        assert (layout["point_stride"], layout["field_stride"]) == (point_stride, field_stride), name
        assert (layout["num_points"], layout["num_fields"]) == a.shape, name


def test_other_inputs_raise_or_are_converted_once():
    a = np.arange(30, dtype=np.float32).reshape(10, 3)
    for name, bad in {"float64": a.astype(np.float64), "big-endian": a.astype(">f4"),
                      "int32": a.astype(np.int32), "a list": a.tolist()}.items():
        with pytest.raises(TypeError, match="dtype"):
            mvp.point_layout(bad)
        layout = mvp.point_layout(bad, copy=True)
        assert layout["copied"], name
        assert layout["point_stride"] == 3 and layout["field_stride"] == 1, name
    with pytest.raises(TypeError, match="strides"):
        mvp.point_layout(a[::-1])
    assert mvp.point_layout(a[::-1], copy=True)["copied"]
    unaligned = np.frombuffer(bytearray(4 * 31), dtype=np.uint8)[1:121].view(np.float32).reshape(10, 3)
    with pytest.raises(TypeError, match="strides"):
        mvp.point_layout(unaligned)


def test_torch_tensors_are_read_in_place():
    torch = pytest.importorskip("torch", reason="torch not installed (Debian: python3-torch)")
    t = torch.arange(60, dtype=torch.float32).reshape(20, 3)
    assert mvp.point_layout(t)["address"] == t.data_ptr()
    assert not mvp.point_layout(t)["copied"]
    out = mvp.voxelize(t, [1, 1, 1], [0, 0, 0, 60, 60, 60], mode="dynamic")
    back = torch.from_numpy(out["point_voxel"])
    assert back.data_ptr() == address(out["point_voxel"])  # no copy


def test_layouts_give_the_same_output(nuscenes):
    gen = mvp.Generator(nuscenes.cameras)
    pts = nuscenes.points
    ref = gen.generate(pts, nuscenes.detections)
    padded = np.zeros((len(pts), 9), np.float32)
    padded[:, :5] = pts
    for name, view in [("copy", pts.copy()), ("padded", padded[:, :5]),
                       ("column-major", np.asfortranarray(pts))]:
        out = gen.generate(view, nuscenes.detections)
        for key in ("virtual_points", "virtual_meta", "real_points", "real_points_indice"):
            assert_identical(out[key], ref[key], f"{name}: {key}")


def test_outputs_own_their_buffers(nuscenes):
    out = mvp.Generator(nuscenes.cameras).generate(nuscenes.points, nuscenes.detections)
    vox = mvp.voxelize(nuscenes.points, [0.2, 0.2, 0.2], [-50, -50, -5, 50, 50, 3], mode="hard")
    arrays = [v for k, v in out.items() if k != "stats"] + \
             [v for k, v in vox.items() if isinstance(v, np.ndarray)]
    for a in arrays:
        assert type(a.base).__name__ == "PyCapsule", a.base  # the C++ vector, not a copy
        assert not a.flags.owndata and a.flags.c_contiguous and a.flags.writeable
        assert a.flags.aligned


def test_outputs_outlive_the_generator_and_the_frame(nuscenes):
    frame = mvp.load_frame(nuscenes.dir)
    points = frame.points
    assert points.base is frame  # a view of the frame's storage, which it keeps alive
    gen = mvp.Generator(frame.cameras)
    out = gen.generate(points, frame.detections)
    kept = {k: v.copy() for k, v in out.items() if k != "stats"}
    expected_points = points.copy()
    del gen, frame
    gc.collect()
    garbage = [np.full(100000, 7.0) for _ in range(20)]  # reuse freed memory, if any
    for key, value in kept.items():
        assert_identical(out[key], value, key)
    assert_identical(points, expected_points, "frame.points after del frame")
    del garbage


def test_reference_counts_are_unchanged(nuscenes):
    gen = mvp.Generator(nuscenes.cameras)
    pts = nuscenes.points.copy()
    dets = list(nuscenes.detections)
    rle = [{"camera": d.camera, "class_id": d.class_id, "score": 0.5, "mask": d.to_rle()}
           for d in dets[:5]]
    watched = [pts, dets, dets[0], rle, rle[0], rle[0]["mask"], gen]
    before = [sys.getrefcount(o) for o in watched]
    for _ in range(3):
        gen.generate(pts, dets)
        gen.generate(pts, rle)
        mvp.voxelize(pts, [0.5, 0.5, 0.5], [-50, -50, -5, 50, 50, 3], mode="mean")
        with pytest.raises(TypeError):
            gen.generate(pts.astype(np.float64), dets)
        with pytest.raises(mvp.Error):
            gen.generate(pts, [{"camera": 9, "class_id": 0, "mask": d.to_rle()} for d in dets[:1]])
    assert [sys.getrefcount(o) for o in watched] == before


def test_repeated_calls_do_not_leak(nuscenes):
    gen = mvp.Generator(nuscenes.cameras)
    rle = [{"camera": d.camera, "class_id": d.class_id, "mask": d.to_rle()}
           for d in nuscenes.detections]

    def run(n):
        for _ in range(n):
            gen.generate(nuscenes.points, rle)
            mvp.voxelize(nuscenes.points, preset="pointpillars")

    run(20)
    gc.collect()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    run(200)  # outputs of about 0.5 MB per call: a leak would add 100 MB
    gc.collect()
    grown_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert grown_kb < 20000, f"max RSS grew by {grown_kb} kB over 200 calls"
