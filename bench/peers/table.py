"""Write the side-by-side tables into BENCHMARKS.md between the peers markers (atomically).
Usage: table.py PEERS.json MYOLAB.json BENCHMARKS.md [DIR with mj_c_*.json]

Accuracy is matched against the same tightly integrated OpenSim references (fixed-step
RK-Merson at 1e-5 s): for each muscle and scenario, OpenSim at integrator accuracy 1e-6 has a
max tendon-force error E over the run; myolab's entry is the fastest of its configurations
whose max error over the 1 ms samples is <= E."""
import json, os, sys

peers = json.load(open(sys.argv[1]))
mine = json.load(open(sys.argv[2]))
path = sys.argv[3]
cdir = sys.argv[4] if len(sys.argv) > 4 else None


def runs(muscle, sc):
    return [r for r in mine if r["muscle"] == muscle and r["scenario"] == sc]


def ms(s):
    return f"{s * 1e3:.3g} ms"


rows = ["| muscle | scenario | OpenSim 4.6, accuracy 1e-6: one `integrate` | with 1 ms output | its force error | myolab at ≤ that error (1 ms output) | its force error | OpenSim ÷ myolab | OpenSim 1 ms output ÷ myolab |",
        "|---|---|---|---|---|---|---|---|---|"]
for muscle in ["thelen", "millard", "degroote"]:
    for sc in ["isostep", "sine"]:
        o = peers["opensim"].get(f"{muscle}/{sc}/acc1e-06")
        if o is None:
            continue
        ok = [r for r in runs(muscle, sc) if r["max_force_error_n"] is not None and r["max_force_error_n"] <= o["max_force_error_n"]]
        m = min(ok, key=lambda r: r["seconds_per_sim_s"])
        rows.append(f"| {muscle} | {sc} | {ms(o['seconds_per_sim_s'])} ({o['steps']} steps) | {ms(o['seconds_per_sim_s_sampled_1ms'])} "
                    f"| {o['max_force_error_n']:.2g} N | {ms(m['seconds_per_sim_s'])} ({m['integrator']}, {m['steps']} steps) "
                    f"| {m['max_force_error_n']:.2g} N | {o['seconds_per_sim_s']/m['seconds_per_sim_s']:.0f}× "
                    f"| {o['seconds_per_sim_s_sampled_1ms']/m['seconds_per_sim_s']:.0f}× |")
rows.append("")
rows.append("Per step of 1 ms (fixed-step runs; µs per step):")
rows.append("")
head = "| scenario | MuJoCo 4.0.1 `mj_step`, C loop (rigid tendon) | `mj_step` via `mujoco.rollout` | myolab MuJoCo muscle (Euler) | myolab Thelen2003 (RK4, elastic tendon) | myolab Millard2012 (RK4) | myolab DeGroote (RK4) |"
rows.append(head)
rows.append("|---|---|---|---|---|---|---|")
for sc in ["isostep", "sine"]:
    c = "n/a"
    if cdir and os.path.exists(f"{cdir}/mj_c_{sc}.json"):
        c = f"{json.load(open(f'{cdir}/mj_c_{sc}.json'))['ns_per_step'] / 1e3:.2f} µs"
    roll = peers["mujoco"][sc]["c_loop_seconds_per_1000_steps"] * 1e3
    g = lambda mu, integ: next(r for r in runs(mu, sc) if r["integrator"] == integ)["seconds_per_sim_s"] * 1e3
    rows.append(f"| {sc} | {c} | {roll:.2f} µs | {g('mujoco', 'euler 1 ms'):.3f} µs | {g('thelen', 'rk4 1 ms'):.2f} µs "
                f"| {g('millard', 'rk4 1 ms'):.2f} µs | {g('degroote', 'rk4 1 ms'):.2f} µs |")
table = "\n".join(rows)
versions = peers["versions"]
block = (f"<!-- peers:begin (written by bench/peers/run.sh) -->\n"
         f"OpenSim {versions['opensim']}, MuJoCo {versions['mujoco']}; one run of `bash bench/peers/run.sh`, all timings in that run "
         f"(median of 5 after a warm-up; wall time per simulated second).\n\n{table}\n<!-- peers:end -->")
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
