"""Generator.generate against `mvp generate`: on every frame of data/, for the same options and
seed, the four arrays equal the tool's .npy files bit for bit (docs/FORMATS.md), with masks from
masks_derived/ (load_frame), from COCO RLE dicts, and with given samples."""
import json

import numpy as np
import pytest

import mvp
from conftest import FRAME_IDS, assert_identical, frame_dir, run_tool

# Options as Generator keywords; the tool's spelling is the same with dashes.
CONFIGS = {
    "default": {},
    "parity": {"parity": True},
    "knn_stratified": {"depth": "knn_idw", "sampler": "stratified", "seed": 7, "sweep": 3,
                       "points_per_mask": 20, "pad": True},
    "bilinear_classes": {"depth": "bilinear", "max_pixel_distance": 4.0, "seed": 11,
                         "classes": ["pedestrian", "car", "bicycle", "truck"]},
}

OUTPUTS = {"virtual_points": "virtual_points.npy", "virtual_meta": "virtual_meta.npy",
           "real_points": "painted_points.npy", "real_points_indice": "painted_index.npy"}


def tool_args(options):
    args = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif key == "classes":
            args += [flag, ",".join(value)]
        else:
            args += [flag, value]
    return args


def generator_options(options):
    return {k: v for k, v in options.items() if k not in ("sweep", "classes")}


def compare(out, tool_dir, what):
    for key, file in OUTPUTS.items():
        assert_identical(out[key], np.load(tool_dir / file), f"{what}: {key}")
    summary = json.loads((tool_dir / "summary.json").read_text())
    for key, value in summary["totals"].items():
        assert out["stats"][key] == value, f"{what}: stats[{key!r}]"


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_derived_masks(frame_id, config, tmp_path):
    options = CONFIGS[config]
    run_tool("generate", "--frame", frame_dir(frame_id), "--out", tmp_path, *tool_args(options))
    frame = mvp.load_frame(frame_dir(frame_id), classes=options.get("classes"))
    gen = mvp.Generator(frame.cameras, classes=frame.classes, **generator_options(options))
    out = gen.generate(frame.points, frame.detections, sweep=options.get("sweep", 0))
    compare(out, tmp_path, f"{frame_id} {config}")
    assert out["virtual_points"].shape[0] > 0 and out["real_points"].shape[0] > 0
    # A warm generator (its pooled workspace reused) gives the same arrays again.
    again = gen.generate(frame.points, frame.detections, sweep=options.get("sweep", 0))
    for key in OUTPUTS:
        assert_identical(again[key], out[key], f"{frame_id} {config} second call: {key}")


@pytest.mark.parametrize("depth", mvp.depth_strategies)
def test_every_strategy_on_nuscenes(depth, tmp_path):
    frame_id = FRAME_IDS[-1]
    run_tool("generate", "--frame", frame_dir(frame_id), "--out", tmp_path, "--depth", depth)
    frame = mvp.load_frame(frame_dir(frame_id))
    out = mvp.Generator(frame.cameras, depth=depth).generate(frame.points, frame.detections)
    compare(out, tmp_path, f"{frame_id} {depth}")


@pytest.mark.parametrize("parity", [False, True])
@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_rle_dicts(frame_id, parity, tmp_path):
    """The frame's masks as COCO RLE (compressed strings and uncompressed counts) in a results
    JSON for the tool, and as dicts for generate(), in the order the tool sorts them."""
    frame = mvp.load_frame(frame_dir(frame_id))
    rng = np.random.default_rng(5)
    entries = []
    for i, d in enumerate(frame.detections):
        rle = d.to_rle()
        counts = rle["counts"].decode() if i % 2 == 0 else rle_counts(d)
        entries.append({"camera": frame.camera_names[d.camera], "category_id": d.class_id,
                        "score": float(np.float32(rng.uniform(0.05, 1.0))),
                        "segmentation": {"size": list(rle["size"]), "counts": counts}})
    path = tmp_path / "detections.json"
    path.write_text(json.dumps(entries))
    out_dir = tmp_path / "out"
    run_tool("generate", "--frame", frame_dir(frame_id), "--out", out_dir, "--detections", path,
             *(["--parity"] if parity else []))
    # The tool orders detections by camera, then by descending score (stable).
    index = {n: c for c, n in enumerate(frame.camera_names)}
    ordered = sorted(entries, key=lambda e: (index[e["camera"]], -e["score"]))
    dicts = [{"camera": index[e["camera"]], "category_id": e["category_id"], "score": e["score"],
              "segmentation": e["segmentation"]} for e in ordered]
    out = mvp.Generator(frame.cameras, parity=parity).generate(frame.points, dicts)
    compare(out, out_dir, f"{frame_id} RLE parity={parity}")
    # load_frame reads the same file as the tool does.
    loaded = mvp.load_frame(frame_dir(frame_id), detections=path)
    again = mvp.Generator(loaded.cameras, parity=parity).generate(loaded.points, loaded.detections)
    for key in OUTPUTS:
        assert_identical(again[key], out[key], f"{frame_id} load_frame(detections=): {key}")


def rle_counts(detection):
    """Uncompressed COCO counts of a mask, computed here from its dense array (column-major runs
    starting with zeros), independently of mvp's encoder."""
    flat = detection.to_array().ravel(order="F").astype(np.int8)
    change = np.flatnonzero(np.diff(np.concatenate([[0], flat, [1 - flat[-1]]])))
    runs = np.diff(np.concatenate([[0], change]))
    return [int(r) for r in runs] if flat.size else []


@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_given_samples(frame_id, tmp_path):
    frame = mvp.load_frame(frame_dir(frame_id))
    rng = np.random.default_rng(3)
    rows = []
    for i, d in enumerate(frame.detections):
        mask = d.to_array()
        vs, us = np.nonzero(mask)
        for k in rng.choice(len(us), size=min(7, len(us)), replace=False):
            rows.append((i, us[k], vs[k]))
    samples = np.array(rows, dtype=np.int32)
    np.save(tmp_path / "samples.npy", samples)
    out_dir = tmp_path / "out"
    run_tool("generate", "--frame", frame_dir(frame_id), "--out", out_dir, "--samples",
             tmp_path / "samples.npy", "--parity")
    out = mvp.Generator(frame.cameras, parity=True).generate(frame.points, frame.detections,
                                                             samples=samples)
    compare(out, out_dir, f"{frame_id} samples")
    # Every given sample of a detection with lidar points in its mask is used.
    per = out["stats"]["per_detection"]
    used = np.bincount(samples[:, 0], minlength=len(frame.detections))
    assert np.array_equal(per["samples"][~per["empty_frustum"]], used[~per["empty_frustum"]])
