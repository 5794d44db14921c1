#!/usr/bin/env python3
"""The pennated reference trajectories that `shared/reference/` defines but does not ship.

`shared/reference/generator/opensim_bench.py` declares a `sine_pennated` scenario (the `sine`
harness with pennation_angle_at_optimal = 0.2 rad) and records its parameters in
`opensim_params.json`, but its CSVs were not copied into `shared/reference/`. This script
imports that generator's own harness functions (build, init_state, run_grid, write_csv; no
copy of them) and writes, for each OpenSim muscle, the same fixed-step RK-Merson
(h = 1e-5 s) reference on the 1 ms grid, the `.osim` file, and the agreement with an
adaptive run at accuracy 1e-10, into the directory given as the first argument.

Run by `bench/peers/pennated_reference.sh`, by hand (needs OpenSim 4.6 from PyPI).
"""
import json, os, sys, time

out = os.path.abspath(sys.argv[1])
gen = os.path.abspath(sys.argv[2])
os.environ["OUT_DIR"] = os.path.join(out, ".scratch")  # the generator makes OUT_DIR on import
sys.path.insert(0, gen)
import numpy as np  # noqa: E402
import opensim_bench as g  # noqa: E402

summary = {}
for cls in g.MUSCLES:
    model = g.build(cls, "sine_pennated")
    s0 = g.init_state(model)
    tag = f"{g.SHORT[cls]}_sine_pennated"
    model.printToXML(os.path.join(out, f"opensim_{tag}.osim"))
    t0 = time.perf_counter()
    ref = g.run_grid(model, cls, s0, "RungeKuttaMerson", h=g.REF_H)
    g.write_csv(os.path.join(out, f"opensim_{tag}.csv"), ref)
    chk = g.run_grid(model, cls, s0, "RungeKuttaMerson", acc=1e-10)
    diff = float(np.abs(np.array([r["tendon_force"] for r in ref])
                        - np.array([r["tendon_force"] for r in chk])).max())
    summary[tag] = dict(csv=f"opensim_{tag}.csv", integrator="RungeKuttaMerson",
                        fixed_step=g.REF_H, output_dt=1e-3,
                        max_abs_tendon_force_diff_vs_adaptive_acc1e10_N=diff,
                        opensim_version=g.osim.GetVersionAndDate())
    print(f"{tag}: {time.perf_counter() - t0:.1f} s, |ref - adaptive| <= {diff:.3e} N", flush=True)
with open(os.path.join(out, "pennated_reference.json"), "w") as f:
    json.dump(summary, f, indent=1)
