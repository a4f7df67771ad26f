#!/usr/bin/env python3
"""Runs the shards of one `mvp dataset` command on a Dask cluster (docs/DATASET.md).

    python3 mvp_dask.py [--scheduler ADDRESS | --local-workers N] [--shards N] [--jobs J]
                        [--mvp PATH] [--verify] -- nuscenes --root ROOT --detections DET --out OUT ...

Everything after `--` is the `mvp dataset` command line without `--shard` and `--jobs`: the
driver submits one task per shard, `mvp dataset ... --shard I/N --jobs J`, and each task runs
that command on whichever worker gets it. OUT (and ROOT, DET) must be on a file system every
worker sees. Dask schedules; mvp does the rest: the shards of a run never overlap (the token-sorted
sweeps are split into N contiguous parts), each shard's outputs depend only on its sweeps, so the
union equals a single-process run byte for byte, and a task that is retried (a lost worker) resumes
from its shard's manifest instead of starting over.

--scheduler ADDRESS   an existing cluster (dask-scheduler, dask-jobqueue, Kubernetes, ...)
--local-workers N     a LocalCluster of N single-threaded worker processes on this machine
--shards N            tasks to submit (default: 4 per worker)
--jobs J              threads per shard (default 1: the cluster's workers give the parallelism)
--verify              run `mvp dataset verify --out OUT` at the end
Exit status 0 only if every shard (and the verification) succeeded.

Needs Dask's `distributed` package (Debian: python3-distributed).
"""
import argparse
import os
import shutil
import subprocess
import sys


def run_shard(mvp, dataset_args, index, count, jobs):
    """One task: `mvp dataset ... --shard index/count` on the worker that runs it."""
    cmd = [mvp, "dataset", *dataset_args, "--shard", f"{index}/{count}", "--jobs", str(jobs),
           "--progress-interval", "0"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    return {"shard": index, "returncode": proc.returncode, "stdout": proc.stdout,
            "stderr": proc.stderr, "worker_pid": os.getpid()}


def out_dir(dataset_args):
    for i, a in enumerate(dataset_args):
        if a == "--out" and i + 1 < len(dataset_args):
            return dataset_args[i + 1]
        if a.startswith("--out="):
            return a.split("=", 1)[1]
    return None


def run(client, mvp, dataset_args, shards, jobs, retries=2):
    """Submits the shards to `client` and waits; returns the per-shard results in order."""
    futures = [
        client.submit(run_shard, mvp, dataset_args, i, shards, jobs, key=f"mvp-dataset-shard-{i}-of-{shards}",
                      pure=False, retries=retries)
        for i in range(shards)
    ]
    return client.gather(futures)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if "--" not in argv:
        print(__doc__, file=sys.stderr)
        return 2
    split = argv.index("--")
    parser = argparse.ArgumentParser(prog="mvp_dask.py", description="mvp dataset shards on Dask")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler")
    where.add_argument("--local-workers", type=int)
    parser.add_argument("--shards", type=int)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--mvp", default=shutil.which("mvp") or "mvp")
    parser.add_argument("--verify", action="store_true")
    args = parser.parse_args(argv[:split])
    dataset_args = argv[split + 1:]
    if any(a == "--shard" or a.startswith("--shard=") or a == "--jobs" for a in dataset_args):
        parser.error("give --shards and --jobs to the driver, not to mvp dataset")
    if not dataset_args or dataset_args[0] not in ("nuscenes", "kitti"):
        parser.error("after --: nuscenes or kitti, then the mvp dataset options")

    from distributed import Client, LocalCluster  # imported late: --help works without Dask

    cluster = None
    if args.local_workers:
        cluster = LocalCluster(n_workers=args.local_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(args.scheduler)
    try:
        if cluster is not None:
            client.wait_for_workers(args.local_workers)
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        print(f"cluster: {workers} workers")
        shards = args.shards or 4 * workers
        results = run(client, args.mvp, dataset_args, shards, args.jobs)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    failed = [r for r in results if r["returncode"] != 0]
    for r in results:
        last = r["stdout"].strip().splitlines()[-1:] or [""]
        print(f"shard {r['shard']}/{shards} (worker pid {r['worker_pid']}): exit {r['returncode']}: "
              f"{last[0]}")
        if r["returncode"] != 0:
            sys.stderr.write(r["stderr"])
    status = 1 if failed else 0
    if args.verify:
        out = out_dir(dataset_args)
        if out is None:
            parser.error("--verify needs --out in the mvp dataset options")
        status |= subprocess.run([args.mvp, "dataset", "verify", "--out", out], check=False).returncode
    return status


if __name__ == "__main__":
    sys.exit(main())
