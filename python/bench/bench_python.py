"""Python-side benchmarks of issue 16 (the Rust benchmarks are criterion's):

1. `simulate` overhead: `myolab.simulate(path)` against the same parse-and-run in Rust alone
   (`_myolab.rust_simulate_seconds`), for a one-second simulation, interleaved rounds, the
   median of each; goal: overhead under 5 %.
2. Sweep throughput: N one-second simulations on the local runner (threads) and on a local
   Ray cluster with the same CPUs; goal: Ray at least 80 % of the local runner.
3. The two studies from an empty store, on the local runner and on the same local Ray
   cluster (results checked equal); no goal in the issue, reported as the ratio.

Run from the repository root after `pip install ./python` and `pip install 'ray[default]'`:

    python python/bench/bench_python.py [--runs 10000] [--cpus 2]

Prints JSON; BENCHMARKS.md quotes it.
"""

import argparse
import json
import os
import statistics
import time

import myolab
from myolab import _myolab

# one simulated second of the cat two-element model, isometric under a 20 Hz first-order
# activation: RK4 at 0.1 ms (the default), 1 kHz output
EXPERIMENT = {
    "name": "bench: cat isometric 20 Hz, 1 s",
    "duration_s": 1.0,
    "model": {"kind": "two_element"},
    "stimulus": {"kind": "constant_rate", "rate_hz": 20.0, "start_s": 0.1, "stop_s": 0.9},
    "activation": {"kind": "first_order", "tau_act_s": 0.01, "tau_deact_s": 0.04},
    "boundary": {"kind": "isometric", "length_mm": 65.0},
}


def overhead(experiment, rounds: int, repeats: int):
    src, label, base, is_json = myolab._experiment_source(experiment)
    py, rust = [], []
    myolab.simulate(experiment)  # warm
    for _ in range(rounds):
        rust.append(_myolab.rust_simulate_seconds(src, label, base, is_json, repeats))
        t = time.perf_counter()
        for _ in range(repeats):
            myolab.simulate(experiment)
        py.append((time.perf_counter() - t) / repeats)
    p, r = statistics.median(py), statistics.median(rust)
    return {"python_s": p, "rust_s": r, "overhead_percent": 100.0 * (p - r) / r}


def throughput(runs: int, cpus: int):
    import ray

    sets = [{"model.parameters.f_max_n": 20.0 + 10.0 * i / runs} for i in range(runs)]
    t = time.perf_counter()
    local = myolab.sweep(EXPERIMENT, sets, threads=cpus, progress=False)
    t_local = time.perf_counter() - t
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    try:
        myolab.sweep(EXPERIMENT, sets[: 4 * cpus], executor="ray", progress=False)  # workers up
        t = time.perf_counter()
        remote = myolab.sweep(EXPERIMENT, sets, executor="ray", progress=False)
        t_ray = time.perf_counter() - t
    finally:
        ray.shutdown()
    assert [a["summary"] for a in local] == [b["summary"] for b in remote]
    return {
        "runs": runs,
        "cpus": cpus,
        "local_s": t_local,
        "ray_s": t_ray,
        "local_runs_per_s": runs / t_local,
        "ray_runs_per_s": runs / t_ray,
        "ray_over_local": t_local / t_ray,
    }


def studies(cpus: int):
    import tempfile

    import ray

    out = {}
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    try:
        warm = [{"model.parameters.f_max_n": 20.0}] * (4 * cpus)
        myolab.sweep(EXPERIMENT, warm, executor="ray", progress=False)  # workers up
        for name, study in (("bluemel", myolab.study.bluemel), ("perreault", myolab.study.perreault)):
            with tempfile.TemporaryDirectory() as d:
                t = time.perf_counter()
                local = study(os.path.join(d, "local"), threads=cpus)
                t_local = time.perf_counter() - t
                t = time.perf_counter()
                remote = study(os.path.join(d, "ray"), executor="ray")
                t_ray = time.perf_counter() - t
            assert local["results"] == remote["results"]
            out[name] = {
                "tasks": local["summary"]["tasks_run"],
                "local_s": t_local,
                "ray_s": t_ray,
                "ray_over_local": t_local / t_ray,
            }
    finally:
        ray.shutdown()
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--cpus", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--repeats", type=int, default=20)
    a = ap.parse_args()
    out = {
        "simulate_overhead": {
            "cat isometric 1 s (dict)": overhead(EXPERIMENT, a.rounds, a.repeats),
            "stick-insect isotonic example (file)": overhead(
                "examples/stick-insect-isotonic.toml", a.rounds, a.repeats
            ),
        },
        "sweep_throughput": throughput(a.runs, a.cpus),
        "studies": studies(a.cpus),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
