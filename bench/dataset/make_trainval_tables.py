#!/usr/bin/env python3
"""Writes nuScenes tables of v1.0-trainval's size, for the peak-memory measurement of
`mvp dataset nuscenes --dry-run` (docs/BENCHMARKS.md "mvp dataset").

usage: make_trainval_tables.py ROOT [--scenes 850] [--seconds 20]

ROOT/v1.0-trainval/ gets sensor, calibrated_sensor, log, scene, sample, sample_data and
ego_pose .json. Per scene of 20 s: 40 samples (2 Hz), 400 LIDAR_TOP sweeps (20 Hz), 6 cameras
at 12 Hz (1440 images), 5 radars at 13 Hz (1300 records): 850 scenes give 34,000 samples and
2,660,000 sample_data records (trainval: 34,149 and 2,631,083), each with its own ego pose.
Records are written one by one in the tables' pretty-printed layout (no file is written for
them: a dry run reads only the tables). Deterministic (random.Random(0)).
"""
import argparse
import os
import random

CAMERAS = ["CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_BACK_RIGHT", "CAM_BACK", "CAM_BACK_LEFT", "CAM_FRONT_LEFT"]
RADARS = ["RADAR_FRONT", "RADAR_FRONT_LEFT", "RADAR_FRONT_RIGHT", "RADAR_BACK_LEFT", "RADAR_BACK_RIGHT"]

rng = random.Random(0)


def token():
    return "%032x" % rng.getrandbits(128)


def record(fields):
    body = ",\n".join(f'"{k}": {v}' for k, v in fields)
    return "{\n" + body + "\n}"


class Table:
    def __init__(self, path):
        self.f = open(path, "w")
        self.f.write("[\n")
        self.first = True

    def add(self, fields):
        if not self.first:
            self.f.write(",\n")
        self.first = False
        self.f.write(record(fields))

    def close(self):
        self.f.write("\n]\n")
        self.f.close()


def q(s):
    return '"' + s + '"'


def main():
    p = argparse.ArgumentParser()
    p.add_argument("root")
    p.add_argument("--scenes", type=int, default=850)
    p.add_argument("--seconds", type=int, default=20)
    a = p.parse_args()
    d = os.path.join(a.root, "v1.0-trainval")
    os.makedirs(d, exist_ok=True)

    channels = [("LIDAR_TOP", "lidar", 20.0)] + [(c, "camera", 12.0) for c in CAMERAS] + [(r, "radar", 13.0) for r in RADARS]
    sensor, calib = Table(os.path.join(d, "sensor.json")), Table(os.path.join(d, "calibrated_sensor.json"))
    calib_of = {}
    for name, modality, _ in channels:
        st, ct = token(), token()
        sensor.add([("token", q(st)), ("channel", q(name)), ("modality", q(modality))])
        k = "[[1266.4, 0.0, 816.3], [0.0, 1266.4, 491.5], [0.0, 0.0, 1.0]]" if modality == "camera" else "[]"
        calib.add([("token", q(ct)), ("sensor_token", q(st)), ("translation", "[0.94, 0.0, 1.84]"),
                   ("rotation", "[0.7071067811865476, 0.0, 0.0, -0.7071067811865476]"), ("camera_intrinsic", k)])
        calib_of[name] = ct
    sensor.close()
    calib.close()

    log, scene, sample = (Table(os.path.join(d, n)) for n in ("log.json", "scene.json", "sample.json"))
    sd, ego = Table(os.path.join(d, "sample_data.json")), Table(os.path.join(d, "ego_pose.json"))
    n_sd = 0
    for s in range(a.scenes):
        lt, scene_token = token(), token()
        logname = "n%03d-2018-07-24-11-22-45+0800" % (s % 1000)
        log.add([("token", q(lt)), ("logfile", q(logname)), ("vehicle", q("n015")),
                 ("date_captured", q("2018-07-24")), ("location", q("singapore-onenorth"))])
        t0 = 1532402927000000 + s * 100000000
        n_samples = 2 * a.seconds
        samples = [token() for _ in range(n_samples)]
        sample_t = [t0 + 500000 * k for k in range(n_samples)]
        scene.add([("token", q(scene_token)), ("log_token", q(lt)), ("nbr_samples", n_samples),
                   ("first_sample_token", q(samples[0])), ("last_sample_token", q(samples[-1])),
                   ("name", q("scene-%04d" % s)), ("description", q("generated"))])
        for k in range(n_samples):
            sample.add([("token", q(samples[k])), ("timestamp", sample_t[k]),
                        ("prev", q(samples[k - 1] if k else "")),
                        ("next", q(samples[k + 1] if k + 1 < n_samples else "")), ("scene_token", q(scene_token))])
        for ci, (name, modality, hz) in enumerate(channels):
            period = int(1e6 / hz)
            phase = 0 if modality == "lidar" else (7000 * ci) % 40000
            times = list(range(t0 + phase, t0 + a.seconds * 1000000, period))
            toks = [token() for _ in times]
            key = {}
            for k, ts in enumerate(sample_t):
                j = min(range(len(times)), key=lambda i: abs(times[i] - ts)) if modality != "lidar" else min(len(times) - 1, k * 10)
                key[j] = k
            for j, ts in enumerate(times):
                is_key = j in key
                smp = samples[key[j]] if is_key else samples[min(n_samples - 1, (ts - t0) // 500000)]
                folder = "samples" if is_key else "sweeps"
                ext = {"lidar": ".pcd.bin", "camera": ".jpg", "radar": ".pcd"}[modality]
                w, h = (1600, 900) if modality == "camera" else (0, 0)
                pose = token()
                sd.add([("token", q(toks[j])), ("sample_token", q(smp)), ("ego_pose_token", q(pose)),
                        ("calibrated_sensor_token", q(calib_of[name])), ("timestamp", ts),
                        ("fileformat", q(ext.split(".")[1])), ("is_key_frame", "true" if is_key else "false"),
                        ("height", h), ("width", w),
                        ("filename", q(f"{folder}/{name}/{logname}__{name}__{ts}{ext}")),
                        ("prev", q(toks[j - 1] if j else "")), ("next", q(toks[j + 1] if j + 1 < len(toks) else ""))])
                x = 400.0 + (ts - t0) * 1e-5
                ego.add([("token", q(pose)), ("timestamp", ts),
                         ("rotation", "[0.9238795325112867, 0.0, 0.0, 0.3826834323650898]"),
                         ("translation", f"[{x:.6f}, 1180.5, 0.0]")])
                n_sd += 1
    for t in (log, scene, sample, sd, ego):
        t.close()
    print(f"{d}: {a.scenes} scenes, {a.scenes * 2 * a.seconds} samples, {n_sd} sample_data and ego_pose records")


if __name__ == "__main__":
    main()
