"""A torch.utils.data.Dataset that computes virtual points and split voxels on the fly.

Each item is one frame directory of the layout in data/ (docs/FORMATS.md): its lidar sweep, its
cameras and its instance masks (masks_derived/, or COCO RLE detections next to it). The item
holds the real points, the painted and virtual points, and CenterPoint's 21-channel split voxels
(DynamicVoxelEncoder(virtual=True), mvp.voxelize(preset="centerpoint")), as torch tensors made
with torch.from_numpy: no copy of mvp's output arrays.

usage: /usr/bin/python3 examples/python/torch_dataset.py FRAME_DIR... [--workers N] [--check]
  --workers N  DataLoader worker processes (default 0: in the main process)
  --check      assert the documented shapes and invariants of every batch (CI runs this)
Needs the mvp module on PYTHONPATH (build/python, docs/PYTHON.md) and torch (Debian:
python3-torch). Exits with 77 when torch is missing.
"""
import argparse
import pathlib
import sys

import numpy as np

import mvp

try:
    import torch
    from torch.utils.data import DataLoader, Dataset
except ImportError:
    torch = None
    Dataset = object


def centerpoint_rows(real, painted, virtual, num_fields, time_lag=0.0):
    """The reference's 16-field point layout (docs/POOLING.md) from mvp's arrays:
    real     x y z intensity, ones (fields 4..13), indicator 1, time
    painted  x y z one-hot(10) score, indicator 0, time   (a real foreground point again)
    virtual  x y z one-hot(10) score, indicator -1, time"""
    def rows(xyz_and_features, indicator):
        n = len(xyz_and_features)
        return np.concatenate([xyz_and_features, np.full((n, 1), indicator, np.float32),
                               np.full((n, 1), time_lag, np.float32)], axis=1)

    ones = np.ones((len(real), 10), np.float32)
    real_rows = rows(np.concatenate([real[:, :4], ones], axis=1), 1.0)
    painted_rows = rows(np.concatenate([painted[:, :3], painted[:, num_fields:]], axis=1), 0.0)
    virtual_rows = rows(virtual, -1.0)
    return np.concatenate([real_rows, painted_rows, virtual_rows])


class VirtualPointDataset(Dataset):
    """Frames in, real + virtual points and split voxels out. The Generator of a frame's rig is
    built on first use in each worker (mvp objects are not sent between processes)."""

    def __init__(self, frame_dirs, depth="foreground", points_per_mask=50, seed=0):
        self.frame_dirs = [pathlib.Path(d) for d in frame_dirs]
        self.options = {"depth": depth, "points_per_mask": points_per_mask, "seed": seed}

    def __len__(self):
        return len(self.frame_dirs)

    def __getitem__(self, index):
        frame = mvp.load_frame(self.frame_dirs[index])
        gen = mvp.Generator(frame.cameras, classes=frame.classes, **self.options)
        # The sweep index selects the random streams: each frame its own samples, reproducibly.
        out = gen.generate(frame.points, frame.detections, sweep=index)
        rows = centerpoint_rows(frame.points, out["real_points"], out["virtual_points"],
                                frame.points.shape[1])
        vox = mvp.voxelize(rows, preset="centerpoint")
        return {
            "frame": str(self.frame_dirs[index]),
            "points": torch.from_numpy(frame.points.copy()),  # the frame's view: copied once
            "virtual_points": torch.from_numpy(out["virtual_points"]),
            "painted_points": torch.from_numpy(out["real_points"]),
            "painted_index": torch.from_numpy(out["real_points_indice"]),
            "voxel_features": torch.from_numpy(vox["features"]),  # [V, 21]
            "voxel_coords": torch.from_numpy(vox["coords"]),      # [V, 3] z y x
            "voxel_counts": torch.from_numpy(np.stack([vox["num_real"], vox["num_virtual"]], 1)),
        }


def collate(items):
    """Concatenates a batch, det3d-style: voxel coordinates get the batch index as first column
    (b, z, y, x); point tensors stay a list (they differ in width between datasets)."""
    coords = [torch.nn.functional.pad(i["voxel_coords"], (1, 0), value=b)
              for b, i in enumerate(items)]
    return {
        "frames": [i["frame"] for i in items],
        "points": [i["points"] for i in items],
        "virtual_points": [i["virtual_points"] for i in items],
        "voxel_features": torch.cat([i["voxel_features"] for i in items]),
        "voxel_coords": torch.cat(coords),
        "voxel_counts": torch.cat([i["voxel_counts"] for i in items]),
    }


def check(batch, items):
    """The documented shapes and invariants (what --check asserts)."""
    feats, coords, counts = batch["voxel_features"], batch["voxel_coords"], batch["voxel_counts"]
    assert feats.dtype == torch.float32 and feats.shape[1] == 21, feats.shape
    assert coords.dtype == torch.int32 and coords.shape == (len(feats), 4)
    assert torch.all(counts.sum(1) > 0)
    # A voxel without real points has zero real channels, and likewise for virtual ones.
    assert torch.all(feats[counts[:, 0] == 0, :5] == 0)
    assert torch.all(feats[counts[:, 1] == 0, 5:] == 0)
    # The painted fraction (last channel) is in [0, 1]; one-hot means sum to 1 where virtual.
    has_virtual = counts[:, 1] > 0
    assert torch.all((feats[:, 20] >= 0) & (feats[:, 20] <= 1))
    assert torch.allclose(feats[has_virtual, 8:18].sum(1), torch.ones(int(has_virtual.sum())),
                          atol=1e-5)
    for i in items:
        v = i["virtual_points"]
        assert v.shape[1] == 14 and torch.all(v[:, 3:13].sum(1) == 1)
        assert torch.all(i["painted_index"][1:] > i["painted_index"][:-1])
    for b in range(len(batch["frames"])):
        assert torch.any(coords[:, 0] == b)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("frames", nargs="+", type=pathlib.Path)
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--batch-size", type=int, default=2)
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    if torch is None:
        print("SKIPPED: torch is not installed (Debian: apt-get install python3-torch)",
              file=sys.stderr)
        return 77
    dataset = VirtualPointDataset(args.frames)
    loader = DataLoader(dataset, batch_size=args.batch_size, num_workers=args.workers,
                        collate_fn=lambda items: (collate(items), items))
    for batch, items in loader:
        if args.check:
            check(batch, items)
        for f, v, p in zip(batch["frames"], batch["virtual_points"], batch["points"]):
            print(f"{f}: {len(p)} points, {len(v)} virtual points")
        print(f"  batch: {len(batch['voxel_features'])} split voxels x 21 channels")
    return 0


if __name__ == "__main__":
    sys.exit(main())
