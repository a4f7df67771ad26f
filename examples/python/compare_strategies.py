"""Every depth-completion strategy on the synthetic scene of `mvp demo`, against exact depth.

For each strategy in mvp.depth_strategies, virtual points are generated on the demo scene (50
uniform samples per mask, seed 0: the defaults) and each one's camera depth is compared with the
scene's exact depth at its pixel. Prints the error statistics (the numbers of
`mvp eval-depth --demo`, exact-depth part) and draws the error against distance with matplotlib.

usage: /usr/bin/python3 examples/python/compare_strategies.py [--out DIR] [--dilate PX]
  --out DIR     where depth_error_vs_distance.png and depth_error.json go (default: .)
  --dilate PX   grow the exact masks by PX pixels, as a segmentation that bleeds over edges
Needs the mvp module on PYTHONPATH (build/python, docs/PYTHON.md), numpy and matplotlib
(Debian: python3-matplotlib). Exits with 77 when matplotlib is missing.
"""
import argparse
import json
import pathlib
import sys

import numpy as np

import mvp

BINS = [0, 10, 20, 30, 40, 60, np.inf]  # metres of exact camera depth


def depth_errors(scene, depth, seed=0):
    """Absolute depth errors (m) of the virtual points of one strategy, and their exact depths."""
    out = mvp.Generator(scene.cameras, depth=depth, seed=seed).generate(scene.points,
                                                                        scene.detections)
    camera = out["virtual_meta"][:, 0]
    truth = np.empty(len(camera), np.float32)
    for c in np.unique(camera):
        at = camera == c
        truth[at] = scene.depth_at(int(c), out["virtual_uv"][at, 0], out["virtual_uv"][at, 1])
    seen = np.isfinite(truth)  # no sky
    error = np.abs(out["virtual_depth"][seen].astype(np.float64) - truth[seen].astype(np.float64))
    return error, truth[seen]


def summary(error):
    return {"count": int(error.size), "mae_m": float(np.mean(error)),
            "rmse_m": float(np.sqrt(np.mean(error ** 2))), "median_m": float(np.median(error)),
            "within_0_1m": float(np.mean(error <= 0.1)), "within_0_5m": float(np.mean(error <= 0.5))}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("."))
    parser.add_argument("--dilate", type=int, default=0)
    args = parser.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("SKIPPED: matplotlib is not installed (Debian: apt-get install python3-matplotlib)",
              file=sys.stderr)
        return 77

    scene = mvp.demo_scene(mask_dilation_px=args.dilate)
    results = {}
    print(f"{'strategy':22}{'points':>8}{'mae_m':>9}{'rmse_m':>9}{'median_m':>10}"
          f"{'<=0.1m':>9}{'<=0.5m':>9}")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    centres = [(lo + min(hi, 80)) / 2 for lo, hi in zip(BINS[:-1], BINS[1:])]
    for depth in mvp.depth_strategies:
        error, truth = depth_errors(scene, depth)
        s = summary(error)
        which = np.digitize(truth, BINS[1:-1])
        s["mae_by_distance_m"] = [float(error[which == b].mean()) if np.any(which == b) else None
                                  for b in range(len(BINS) - 1)]
        results[depth] = s
        print(f"{depth:22}{s['count']:8d}{s['mae_m']:9.3f}{s['rmse_m']:9.3f}{s['median_m']:10.3f}"
              f"{100 * s['within_0_1m']:8.1f}%{100 * s['within_0_5m']:8.1f}%")
        ax.plot(centres, [np.nan if v is None else v for v in s["mae_by_distance_m"]], marker="o",
                label=depth)
    ax.set_xlabel("exact camera depth (m), bins " + ", ".join(
        f"{lo:g}-{hi:g}" for lo, hi in zip(BINS[:-1], BINS[1:])))
    ax.set_ylabel("mean |depth error| (m)")
    ax.set_yscale("log")
    ax.set_title(f"virtual point depth error on the demo scene (masks dilated {args.dilate} px)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "depth_error_vs_distance.png", dpi=100)
    (args.out / "depth_error.json").write_text(json.dumps(
        {"mask_dilation_px": args.dilate, "distance_bins_m": [b if np.isfinite(b) else None
                                                              for b in BINS],
         "strategies": results}, indent=1))
    print(f"wrote {args.out / 'depth_error_vs_distance.png'} and {args.out / 'depth_error.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
