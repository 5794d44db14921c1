"""Write the side-by-side table into BENCHMARKS.md between the peers markers (atomically).
Usage: table.py PEERS.json MYOLAB.json BENCHMARKS.md"""
import json, os, sys

peers = json.load(open(sys.argv[1]))
mine = json.load(open(sys.argv[2]))
path = sys.argv[3]
rows = ["| muscle | scenario | OpenSim 4.6 (RK-Merson, accuracy 1e-6) | its force error | myolab (RK4, 1 ms) | its force error | OpenSim ÷ myolab | OpenSim with 1 ms output ÷ myolab |",
        "|---|---|---|---|---|---|---|---|"]
for muscle in ["thelen", "degroote"]:
    for sc in ["isostep", "sine"]:
        o = peers["opensim"][f"{muscle}/{sc}/acc1e-06"]
        m = next(r for r in mine if r["muscle"] == muscle and r["scenario"] == sc and r["integrator"] == "rk4 1 ms")
        rows.append(f"| {muscle} | {sc} | {o['seconds_per_sim_s']*1e3:.1f} ms ({o['steps']} steps) | {o['max_force_error_n']:.2g} N "
                    f"| {m['seconds_per_sim_s']*1e3:.2f} ms | {m['max_force_error_n']:.2g} N "
                    f"| {o['seconds_per_sim_s']/m['seconds_per_sim_s']:.0f}× | {o['seconds_per_sim_s_sampled_1ms']/m['seconds_per_sim_s']:.0f}× |")
rows.append("")
rows.append("| per 1 ms step | MuJoCo 4.0.1 `mj_step` (C loop, rigid tendon) | myolab MuJoCo muscle (Euler) | myolab Thelen2003 (RK4, elastic tendon) | myolab DeGroote (RK4, elastic tendon) |")
rows.append("|---|---|---|---|---|")
for sc in ["isostep", "sine"]:
    c = peers["mujoco"][sc]["c_loop_seconds_per_1000_steps"] * 1e3  # µs per step
    g = lambda mu, integ: next(r for r in mine if r["muscle"] == mu and r["scenario"] == sc and r["integrator"] == integ)["seconds_per_sim_s"] * 1e3
    rows.append(f"| {sc} | {c:.2f} µs | {g('mujoco', 'euler 1 ms'):.3f} µs | {g('thelen', 'rk4 1 ms'):.2f} µs | {g('degroote', 'rk4 1 ms'):.2f} µs |")
table = "\n".join(rows)
versions = peers["versions"]
block = (f"<!-- peers:begin (written by bench/peers/run.sh) -->\n"
         f"OpenSim {versions['opensim']}, MuJoCo {versions['mujoco']}; one run of `bash bench/peers/run.sh`, all timings in that run "
         f"(median of 5 after a warm-up).\n\n{table}\n<!-- peers:end -->")
text = open(path).read()
if "<!-- peers:begin" in text:
    a = text.index("<!-- peers:begin")
    b = text.index("<!-- peers:end -->") + len("<!-- peers:end -->")
    text = text[:a] + block + text[b:]
else:
    text = text.rstrip("\n") + "\n\n## Side by side with OpenSim and MuJoCo (issue 7)\n\n" + block + "\n"
with open(path + ".tmp", "w") as f:
    f.write(text)
os.replace(path + ".tmp", path)
print(table)
