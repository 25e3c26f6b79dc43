"""Measure the Python package against the CLI, and stardec.batch on Dask.

    python3 python/bench/measure.py [--model PATH] [--repeat N] [--workers 1,2] [--no-dask]

1. Overhead: `stardec run MODEL -o DIR` (the CLI, a subprocess) against
   `stardec.run(MODEL, out=DIR)` (this process), interleaved `--repeat` times, same
   default options; prints each time, the medians and the ratio, and checks the two
   result.json files are byte-identical.
2. Dask: `stardec.batch` over the shared models (../shared/models/*, not bad/) on a
   LocalCluster of 1 and of 2 workers (1 thread each; each task's stardec uses every core),
   into fresh directories; prints the wall time and the records' statuses.

Prints only (nothing is written into the repository).
"""

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import stardec

REPO = Path(__file__).resolve().parents[2]


def find_cli() -> str:
    for c in [os.environ.get("STARDEC_BIN"),
              os.environ.get("CARGO_TARGET_DIR") and Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "stardec",
              REPO / "target" / "release" / "stardec"]:
        if c and Path(c).is_file():
            return str(c)
    sys.exit("measure: no stardec CLI (cargo build --release, or set STARDEC_BIN)")


def main() -> None:
    shared = Path(os.environ.get("STARDEC_SHARED", REPO.parent / "shared"))
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default=str(shared / "models" / "spot.obj"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-overhead", action="store_true")
    a = ap.parse_args()
    cli = find_cli()
    tmp = Path(tempfile.mkdtemp(prefix="stardec-measure-"))
    print(f"measure: cpus {os.cpu_count()}, stardec {stardec.__version__}, cli {cli}, tmp {tmp}", flush=True)
    if not a.no_overhead:
        # Wall time, and CPU time (user + system, all threads: robust to other load on
        # the machine): the CLI's from its rusage as a child, Python's from this process's.
        def cpu(who: int) -> float:
            r = resource.getrusage(who)
            return r.ru_utime + r.ru_stime

        tc, tp, cc, cp = [], [], [], []
        for i in range(a.repeat):
            c0, t = cpu(resource.RUSAGE_CHILDREN), time.perf_counter()
            subprocess.run([cli, "--quiet", "run", a.model, "-o", str(tmp / f"cli-{i}")], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            tc.append(time.perf_counter() - t)
            cc.append(cpu(resource.RUSAGE_CHILDREN) - c0)
            c0, t = cpu(resource.RUSAGE_SELF), time.perf_counter()
            stardec.run(a.model, out=tmp / f"py-{i}")
            tp.append(time.perf_counter() - t)
            cp.append(cpu(resource.RUSAGE_SELF) - c0)
            same = (tmp / f"cli-{i}" / "result.json").read_bytes() == (tmp / f"py-{i}" / "result.json").read_bytes()
            print(f"overhead: run {i}: cli {tc[-1]:.2f} s wall / {cc[-1]:.2f} s cpu, "
                  f"python {tp[-1]:.2f} s wall / {cp[-1]:.2f} s cpu, result.json identical: {same}", flush=True)
        for what, c, p in [("wall", tc, tp), ("cpu", cc, cp)]:
            mc, mp = statistics.median(c), statistics.median(p)
            print(f"overhead: {Path(a.model).name}: {what}: median cli {mc:.2f} s, python {mp:.2f} s, "
                  f"python/cli {mp / mc:.3f} ({100 * (mp / mc - 1):+.1f} %)", flush=True)
    if not a.no_dask:
        from distributed import Client, LocalCluster

        models = sorted(str(p) for p in (shared / "models").iterdir()
                        if p.is_file() and p.suffix == ".obj")
        print(f"dask: {len(models)} models: {', '.join(Path(m).name for m in models)}", flush=True)
        for w in [int(x) for x in a.workers.split(",")]:
            with LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                t = time.perf_counter()
                recs = stardec.batch(models, tmp / f"dask-{w}", client=client,
                                     on_record=lambda r: print(f"dask:   {r['name']}: {r['status']} {r['seconds']:.1f} s", flush=True))
                dt = time.perf_counter() - t
            print(f"dask: {w} worker(s): wall {dt:.1f} s, task seconds summed {sum(r['seconds'] for r in recs):.1f}, "
                  f"statuses {[r['status'] for r in recs]}", flush=True)


if __name__ == "__main__":
    main()
