#!/usr/bin/python3
"""Writes the nuScenes frame's derived masks as COCO RLE counts, for bench/ab/*_variant.cpp.

    /usr/bin/python3 bench/ab/coco_rle_masks.py DATA_DIR OUT_FILE

One line per mask, cameras by name, masks in the order of masks_derived/<camera>.txt:
camera class_id height width n c0 c1 ... c(n-1), where class_id indexes mvp's default class list
(the 10 nuScenes classes; masks of other classes, such as "ignore", are left out, as
tools::load_derived_masks does) and the counts are the column-major run lengths starting with
0-pixels (pycocotools' encode), computed here by brute force from the label PNGs, so that the
benchmarks' input does not come from the code they measure. Needs numpy and PIL (Debian's).
"""
import pathlib
import sys

import numpy as np
from PIL import Image

CLASSES = ["car", "truck", "trailer", "bus", "construction_vehicle",
           "bicycle", "motorcycle", "pedestrian", "traffic_cone", "barrier"]

data, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
frame = data / "nuscenes" / "ca9a282c9e77460f8360f564131a8af5" / "masks_derived"
lines = []
for table in sorted(frame.glob("*.txt")):
    labels = np.asarray(Image.open(table.with_suffix(".png")))
    h, w = labels.shape
    for row in table.read_text().splitlines():
        if row.startswith("#") or not row.strip():
            continue
        value, _, name = row.split()[:3]
        if name not in CLASSES:
            continue
        column_major = (labels == int(value)).flatten(order="F").astype(np.int8)
        if not column_major.any():
            continue
        change = np.flatnonzero(np.diff(np.concatenate(([0], column_major, [1 - column_major[-1]]))))
        counts = np.diff(np.concatenate(([0], change)))
        assert counts.sum() == h * w
        lines.append(" ".join(map(str, [table.stem, CLASSES.index(name), h, w, len(counts), *counts])))
out.write_text("\n".join(lines) + "\n")
print(f"{len(lines)} masks, {sum(len(l.split()) - 5 for l in lines)} counts -> {out}")
