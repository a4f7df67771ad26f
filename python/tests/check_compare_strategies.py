"""CTest check of examples/python/compare_strategies.py: its figure is written and its error
statistics equal those of `mvp eval-depth --demo` (the tool's exact-depth evaluation of the
same virtual points), strategy by strategy. Exits 77 (CTest: skipped) when the example does,
i.e. when matplotlib is missing.

usage: /usr/bin/python3 check_compare_strategies.py OUT_DIR   (environment as the pytest tests)
"""
import json
import math
import os
import pathlib
import subprocess
import sys


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    source = pathlib.Path(os.environ["MVP_SOURCE_DIR"])
    example = subprocess.run([sys.executable, source / "examples/python/compare_strategies.py",
                              "--out", out])
    if example.returncode == 77:
        return 77
    assert example.returncode == 0, f"the example failed ({example.returncode})"
    assert (out / "depth_error_vs_distance.png").stat().st_size > 10000
    subprocess.run([os.environ["MVP_TOOL"], "eval-depth", "--demo", "--out", out / "tool.json"],
                   check=True, capture_output=True)
    tool = {s["strategy"]: s for s in json.loads((out / "tool.json").read_text())["exact_depth"]}
    ours = json.loads((out / "depth_error.json").read_text())["strategies"]
    assert set(ours) == set(tool), (set(ours), set(tool))
    for name, s in ours.items():
        assert s["count"] == tool[name]["count"], name
        for key in ("mae_m", "rmse_m", "median_m", "within_0_1m", "within_0_5m"):
            assert math.isclose(s[key], tool[name][key], rel_tol=1e-9, abs_tol=1e-12), (name, key)
    print("compare_strategies.py agrees with mvp eval-depth --demo for", ", ".join(ours))
    return 0


if __name__ == "__main__":
    sys.exit(main())
