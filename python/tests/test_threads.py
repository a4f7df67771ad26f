"""Threads: one Generator shared by two threads gives the serial results; threads=N inside
one call gives the results of one thread; generate() and voxelize() release the GIL while they
compute."""
import sys
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import mvp
from conftest import assert_identical

KEYS = ("virtual_points", "virtual_meta", "real_points", "real_points_indice")


def test_two_threads_equal_serial_calls(nuscenes):
    gen = mvp.Generator(nuscenes.cameras, seed=3)
    rle = [{"camera": d.camera, "class_id": d.class_id, "score": 0.7, "mask": d.to_rle()}
           for d in nuscenes.detections]
    jobs = [(sweep, nuscenes.detections if sweep % 2 else rle) for sweep in range(12)]
    serial = [gen.generate(nuscenes.points, dets, sweep=s) for s, dets in jobs]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = list(pool.map(lambda job: gen.generate(nuscenes.points, job[1], sweep=job[0]),
                                 jobs))
    for (sweep, _), a, b in zip(jobs, serial, parallel):
        for key in KEYS:
            assert_identical(b[key], a[key], f"sweep {sweep}: {key}")
    # Different sweeps draw different samples (the streams depend on the sweep).
    assert not np.array_equal(serial[0]["virtual_points"], serial[2]["virtual_points"])


def test_threads_inside_a_call_equal_one_thread(nuscenes):
    for parity in (False, True):
        one = mvp.Generator(nuscenes.cameras, seed=4, parity=parity)
        assert one.threads == 1
        a = one.generate(nuscenes.points, nuscenes.detections, sweep=2)
        for threads in (2, 6):
            gen = mvp.Generator(nuscenes.cameras, seed=4, parity=parity, threads=threads)
            assert gen.threads == threads
            b = gen.generate(nuscenes.points, nuscenes.detections, sweep=2)
            for key in KEYS + ("virtual_uv", "virtual_depth"):
                assert_identical(b[key], a[key], f"threads={threads} parity={parity}: {key}")
            for key in ("input_points", "projections", "samples", "virtual_points",
                        "frustum_hidden", "painted_points"):
                assert b["stats"][key] == a["stats"][key], key
    try:
        mvp.Generator(nuscenes.cameras, threads=0)
    except mvp.Error as e:
        assert "threads" in str(e) and "0" in str(e)
    else:
        raise AssertionError("threads=0 was accepted")


def test_voxelize_in_two_threads(nuscenes):
    clouds = [nuscenes.points[i::3] for i in range(3)] * 4
    serial = [mvp.voxelize(c, preset="pointpillars") for c in clouds]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = list(pool.map(lambda c: mvp.voxelize(c, preset="pointpillars"), clouds))
    for a, b in zip(serial, parallel):
        for key in ("voxels", "coords", "num_points"):
            assert_identical(b[key], a[key], key)


def other_thread_runs_during(call, repeats=3):
    """How often the main thread ran Python code while another thread was inside `call`.

    The switch interval is set far beyond the calls' duration: a thread that held the GIL
    through its C++ work would then never be interrupted, and the count would be 0. A call
    that releases the GIL lets the main thread in at once (it waits on the GIL, and gives it
    back every 0.2 ms)."""
    state = {"inside": False, "done": False}

    def worker():
        for _ in range(repeats):
            state["inside"] = True
            call()
            state["inside"] = False
        state["done"] = True

    old = sys.getswitchinterval()
    sys.setswitchinterval(30.0)
    try:
        t = threading.Thread(target=worker)
        seen = 0
        wake = threading.Event()
        t.start()
        while not state["done"]:
            seen += state["inside"]
            wake.wait(0.0002)  # releases the GIL while it waits
        t.join()
    finally:
        sys.setswitchinterval(old)
    return seen


def test_generate_releases_the_gil(nuscenes):
    gen = mvp.Generator(nuscenes.cameras, points_per_mask=20000)  # a long call: 1.5 M samples
    assert other_thread_runs_during(lambda: gen.generate(nuscenes.points, nuscenes.detections)) > 3


def test_voxelize_releases_the_gil(nuscenes):
    big = np.concatenate([nuscenes.points + np.float32(0.01 * k) for k in range(40)])
    assert other_thread_runs_during(
        lambda: mvp.voxelize(big, [0.075, 0.075, 0.2], [-54, -54, -5, 54, 54, 3], mode="mean")) > 3
