"""Time Reuvers & Kistemaker's own simulation (their hillmodel.py and helpers.py, scipy
Radau at rtol 1e-6, atol 1e-9, 1 ms maximum step) on one recording, and report its force's
RMS difference from myolab's prediction of the same recording (a CSV of `myolab predict
--out`). Their code is read from ../shared/, not copied.

usage: python authors_radau.py SHARED_DIR RECORDING REPEATS [MYOLAB_TRACE_CSV]
"""
import json
import sys
import time

import numpy as np

shared, recording, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, f"{shared}/authors-model")
from helpers import simulate_file  # noqa: E402

p = json.load(open(f"{shared}/authors-model/parameters_IM.json"))
p["b_act"] = np.array(p["b_act"])
times = []
for _ in range(repeats):
    t0 = time.perf_counter()
    df, _ = simulate_file(recording, p)
    times.append(time.perf_counter() - t0)
print(f"authors_radau_s {np.median(times):.4f} (median of {repeats})")
if len(sys.argv) > 4:
    mine = np.genfromtxt(sys.argv[4], delimiter=",", names=True)
    d = df["Fsee [N]"].to_numpy() - mine["predicted_force_N"]
    print(f"rms_difference_N {np.sqrt(np.mean(d**2)):.3e} ({np.sqrt(np.mean(d**2)) / p['fmax'] * 100:.2e} % of F_max)")
