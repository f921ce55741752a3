"""Benchmarks of the Python package against the CLI, in one run on this machine:

1. the overhead of `vtrack.run` against `vtrack run` for a short case (the same case, the same
   model; the CLI also writes its files and plots, so its time includes writing);
2. the throughput of `vtrack.dask.sweep` on a 2-worker LocalCluster against
   `vtrack sweep --jobs 2` on the same sweep.

    python python/vtrack-py/bench.py [path/to/vtrack] [sweep preset]
"""
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import distributed

import vtrack
import vtrack.dask

def main():
    cli = sys.argv[1] if len(sys.argv) > 1 else "target/release/vtrack"
    preset = sys.argv[2] if len(sys.argv) > 2 else "fig-s43"
    tmp = Path(tempfile.mkdtemp())

    short = {"simulation.time_step": 1e-5, "simulation.duration": 0.02, "contact.points": 401}
    sets = [f"--set={k}={v}" for k, v in short.items()]


    def best(f, n=5):
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            f()
            times.append(time.perf_counter() - t0)
        return min(times)


    py = best(lambda: vtrack.run("zygiene2015", set=short))
    py_summary = best(lambda: vtrack.run("zygiene2015", set=short, outputs="summary"))
    cl = best(lambda: subprocess.run([cli, "run", "-q", "--out", str(tmp / "o"), *sets], check=True))
    print(f"short case (2000 steps): vtrack.run {py * 1e3:.0f} ms (summary only {py_summary * 1e3:.0f} ms), "
          f"vtrack run (CLI, with its files and plots) {cl * 1e3:.0f} ms: ratio {py / cl:.2f}")

    t0 = time.perf_counter()
    subprocess.run([cli, "sweep", "--preset", preset, "--out", str(tmp / "cli"), "--jobs", "2"], check=True,
                   stdout=subprocess.DEVNULL)
    t_cli = time.perf_counter() - t0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as c, \
            distributed.Client(c) as client:
        t0 = time.perf_counter()
        table = vtrack.dask.sweep(preset, client, out=tmp / "dask")
        t_dask = time.perf_counter() - t0
    n = len(table)
    print(f"{preset}: {n} cases; vtrack sweep --jobs 2 {t_cli:.1f} s ({n / t_cli * 60:.0f} cases/min), "
          f"vtrack.dask.sweep on 2 workers {t_dask:.1f} s ({n / t_dask * 60:.0f} cases/min): "
          f"Dask / CLI throughput {t_cli / t_dask:.2f}")
    shutil.rmtree(tmp)


if __name__ == "__main__":
    # LocalCluster starts its workers as processes that import this file again.
    main()
