#!/usr/bin/python3
"""Writes the nuScenes frame's derived masks as COCO RLE counts, for bench/ab/coco_rle_variant.cpp.

    /usr/bin/python3 bench/ab/coco_rle_masks.py DATA_DIR OUT_FILE

One line per mask: height width n c0 c1 ... c(n-1), the column-major run lengths starting with
0-pixels (pycocotools' encode), computed here by brute force from the label PNGs, so that the
benchmark's input does not come from the code it measures. Needs numpy and PIL (Debian's).
"""
import pathlib
import sys

import numpy as np
from PIL import Image

data, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
frame = data / "nuscenes" / "ca9a282c9e77460f8360f564131a8af5" / "masks_derived"
lines = []
for png in sorted(frame.glob("*.png")):
    labels = np.asarray(Image.open(png))
    h, w = labels.shape
    for value in np.unique(labels):
        if value == 0:
            continue
        column_major = (labels == value).flatten(order="F").astype(np.int8)
        change = np.flatnonzero(np.diff(np.concatenate(([0], column_major, [1 - column_major[-1]]))))
        counts = np.diff(np.concatenate(([0], change)))
        assert counts.sum() == h * w
        lines.append(" ".join(map(str, [h, w, len(counts), *counts])))
out.write_text("\n".join(lines) + "\n")
print(f"{len(lines)} masks, {sum(len(l.split()) - 3 for l in lines)} counts -> {out}")
