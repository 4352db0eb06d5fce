"""The study benchmark (docs/STUDIES.md, "Speed"): in one run,

1. study throughput of the paper loop on 1 and 2 threads (robotarm_fmu.study, which is the code
   of `fmu-build study`), goal >= 1.8x;
2. the Dask path's overhead against the local study (2 threads) for 1000 runs on a LocalCluster
   of 2 worker processes of 1 thread each, goal <= 15 %: with Dask's default environment for
   the workers, and with MALLOC_TRIM_THRESHOLD_ unset (docs/STUDIES.md section 4); and Dask's
   own share, its wall time against its busiest worker's compute time (task stream), and the
   CPU time of each side (this process; with Dask also the workers and the scheduler);
3. robotarm_fmu.simulate (every output recorded, returned as NumPy arrays) against fmpy's
   FMU2Slave loop over the same FMUs (tests/fmpy/test_closed_loop.py's loop, recording the same
   outputs), goal >= 25x. Both sides have their units loaded before the timing (ours in
   robotarm_fmu's per-process cache, fmpy's described, unpacked and dlopen'ed once), and both
   time the same run: instantiate, initialize, 20 000 steps, free, the arrays returned.

Rounds of A and B are interleaved and the bests compared (this machine's speed jumps between
levels). Run it with the test command's venv, after `bash tools/test.sh` (or the build of the
FMUs and the wheel):

    target/venv/bin/python tools/bench_study.py [--rounds 3] [--dask-runs 1000]

It prints a Markdown table and writes it to target/bench/study.md (and study.json).
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "fmpy"))
os.environ.setdefault("FMU_DIR", str(REPO / "target" / "fmu"))

import robotarm_fmu  # noqa: E402
from test_closed_loop import load_loop, run_loop, unload_loop  # noqa: E402  (the tests' fmpy loop)


def best_of(rounds, *runs):
    """Each of `runs` `rounds` times, interleaved; the best wall time of each [s]."""
    best = [float("inf")] * len(runs)
    for _ in range(rounds):
        for i, run in enumerate(runs):
            start = time.perf_counter()
            run()
            best[i] = min(best[i], time.perf_counter() - start)
    return best


def dask_own_overhead(client, remote):
    """One more Dask study, its wall time against the compute time of its busiest worker (from
    Dask's task stream) less one: what Dask itself adds (scheduling, transfers, the idle tail),
    whatever else the machine runs meanwhile."""
    from distributed import get_task_stream
    with get_task_stream(client) as stream:
        start = time.perf_counter()
        remote()
        wall = time.perf_counter() - start
    busy = {}
    for task in stream.data:
        for span in task["startstops"]:
            if span["action"] == "compute":
                busy[task["worker"]] = busy.get(task["worker"], 0.0) + span["stop"] - span["start"]
    return wall / max(busy.values()) - 1


def cpu_seconds(client, run):
    """The CPU time [s] `run` costs: of this process, and with a client, of every worker and the
    scheduler too (what other work on the machine changes far less than wall time). A
    LocalCluster's scheduler runs in this process: it is counted once."""
    def clocks():
        here = time.process_time()
        if client is None:
            return here
        workers = client.run(time.process_time)
        scheduler = client.run_on_scheduler(lambda: (os.getpid(), time.process_time()))
        return here + sum(workers.values()) + (scheduler[1] if scheduler[0] != os.getpid() else 0)
    before = clocks()
    run()
    return clocks() - before


def table(n, seed=1):
    """n parameter sets: plant masses +-30 % and the adaptation gain, a seeded uniform draw."""
    rng = np.random.default_rng(seed)
    return {"RobotArm3.m[1]": rng.uniform(1.4, 2.6, n), "RobotArm3.m[2]": rng.uniform(2.1, 3.9, n),
            "RbfSmc.Gamma": rng.uniform(50, 150, n)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--throughput-runs", type=int, default=100)
    parser.add_argument("--dask-runs", type=int, default=1000)
    parser.add_argument("--dask-rounds", type=int, default=3)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args()
    fmu_dir = Path(os.environ["FMU_DIR"])
    rows, figures = [], {}

    # 1. Threads.
    t = table(args.throughput_runs)
    study = lambda threads, t=t: robotarm_fmu.study(t, duration=args.duration, fmu_dir=fmu_dir,
                                                    threads=threads)
    one, two = study(1), study(2)
    assert all(one[c].tobytes() == two[c].tobytes() for c in one if isinstance(one[c], np.ndarray)
               and one[c].dtype == np.float64), "1 and 2 threads differ"
    t1, t2 = best_of(args.rounds, lambda: study(1), lambda: study(2))
    n = args.throughput_runs
    figures.update(runs_per_s_1=n / t1, runs_per_s_2=n / t2, speedup=t1 / t2)
    rows.append((f"study of {n} x {args.duration:g} s paper loops, 1 thread", f"{n / t1:.1f} runs/s",
                 "reported"))
    rows.append(("the same, 2 threads", f"{n / t2:.1f} runs/s ({t1 / t2:.2f}x)",
                 f">= 1.8x: {'met' if t1 / t2 >= 1.8 else 'missed'}"))

    # 2. Dask: with the workers' allocator as the Nanny sets it (MALLOC_TRIM_THRESHOLD_=65536),
    # then as glibc sets it (docs/STUDIES.md section 4).
    import dask
    import warnings
    from distributed import Client, LocalCluster
    t = table(args.dask_runs, seed=2)
    for trim, label in ((65536, "Dask's default MALLOC_TRIM_THRESHOLD_=65536"),
                        (None, "MALLOC_TRIM_THRESHOLD_ unset")):
        # A Nanny writes its pre-spawn environment into this process's os.environ, where the
        # next cluster's workers would inherit it (and an inherited MALLOC_TRIM_THRESHOLD_ wins
        # over the config's None): each cluster starts from this process's own environment.
        environ = dict(os.environ)
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": trim}), \
                LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                             dashboard_address=None) as cluster, Client(cluster) as client, \
                warnings.catch_warnings():
            warnings.simplefilter("ignore")
            trims = set(client.run(robotarm_fmu._trim_threshold).values())
            assert trims == {None if trim is None else str(trim)}, \
                f"the workers run with MALLOC_TRIM_THRESHOLD_ {trims}, not {trim}"
            # Warm: the workers import robotarm_fmu and load the units before anything is timed.
            robotarm_fmu.study(table(4), duration=0.1, fmu_dir=fmu_dir, client=client)
            local = lambda: robotarm_fmu.study(t, duration=args.duration, fmu_dir=fmu_dir,
                                               threads=2)
            remote = lambda: robotarm_fmu.study(t, duration=args.duration, fmu_dir=fmu_dir,
                                                client=client)
            a, b = local(), remote()
            assert all(a[c].tobytes() == b[c].tobytes() for c in a
                       if isinstance(a[c], np.ndarray) and a[c].dtype == np.float64), \
                "the Dask study differs from the local one"
            tl, td = best_of(args.dask_rounds, local, remote)
            own = dask_own_overhead(client, remote)
            cpu_local = min(cpu_seconds(None, local) for _ in range(2))
            cpu_dask = min(cpu_seconds(client, remote) for _ in range(2))
        os.environ.clear()
        os.environ.update(environ)
        overhead = td / tl - 1
        cpu = cpu_dask / cpu_local - 1
        key = "default" if trim else "trim_unset"
        figures.update({f"local_s_{key}": tl, f"dask_s_{key}": td, f"dask_overhead_{key}": overhead,
                        f"dask_own_overhead_{key}": own, f"cpu_local_s_{key}": cpu_local,
                        f"cpu_dask_s_{key}": cpu_dask, f"cpu_overhead_{key}": cpu})
        rows.append((f"{args.dask_runs} runs: local study (2 threads) / Dask LocalCluster (2 worker "
                     f"processes x 1 thread), {label}",
                     f"wall {tl:.2f} s / {td:.2f} s: {100 * overhead:+.1f} %; CPU {cpu_local:.2f} s / "
                     f"{cpu_dask:.2f} s: {100 * cpu:+.1f} %; Dask's own (wall / busiest worker): "
                     f"{100 * own:+.1f} %",
                     f"<= 15 %: {'met' if overhead <= 0.15 else 'missed'}"))

    # 3. simulate vs fmpy, each with its units loaded once, before the timing.
    fmus, connections = robotarm_fmu.paper_loop(fmu_dir)
    sim = lambda: robotarm_fmu.simulate(fmus, connections=connections, duration=args.duration,
                                        step=1e-3)
    units = load_loop()
    try:
        fmpy = lambda: run_loop(units, duration=args.duration)
        ours, theirs = sim(), fmpy()
        assert all(np.abs(ours[c] - theirs[c]).max() < 1e-9 for c in theirs), \
            "simulate and the fmpy loop differ"
        ts, tf = best_of(args.rounds, sim, fmpy)
    finally:
        unload_loop(units)
    figures.update(simulate_s=ts, fmpy_s=tf, simulate_speedup=tf / ts)
    rows.append((f"{args.duration:g} s paper loop: robotarm_fmu.simulate / fmpy FMU2Slave loop",
                 f"{1e3 * ts:.2f} ms / {1e3 * tf:.0f} ms: {tf / ts:.1f}x faster",
                 f">= 25x: {'met' if tf / ts >= 25 else 'missed'}"))

    load = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    rows.append(("load average at the end (1 / 5 / 15 min; other work on the machine)", load, ""))
    text = "| figure | measured | goal |\n|---|---|---|\n" + "".join(
        f"| {a} | {b} | {c} |\n" for a, b, c in rows)
    print(text)
    out = REPO / "target" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.md").write_text(text)
    (out / "study.json").write_text(json.dumps(figures, indent=2) + "\n")
    print(f"wrote {out / 'study.md'} and study.json")


if __name__ == "__main__":
    main()
