"""myolab from Python: simulate, read a recording, validate a plan, sweep a parameter.

Run from the repository root after `pip install ./python`:

    python examples/python/quickstart.py
"""

import numpy as np

import myolab

# 1. An experiment file (or a dict of the same schema) -> a Trace of numpy arrays
trace = myolab.simulate("examples/cat-soleus-perturbation.toml")
print(f"{trace.metadata['name']}: peak {trace['force_N'].max():.3f} N "
      f"at {trace.metadata['peak_force_time_s']:.3f} s ({len(trace['time_s'])} samples)")

# 2. A recording, in physical units, named as `myolab import` names its columns
rec = myolab.read_recording("examples/data/lever-100hz.ddf")
print(f"{rec.format}: {rec.sample_rate_hz} Hz, {len(rec.stimulus_times_s)} stimuli, columns {rec.columns}")

# 3. The cat-soleus method on Herzog & Leonard's recordings: fit, invert, predict, score
v = myolab.validate("examples/herzog-leonard-2002.toml")
for t in v["trials"]:
    print(f"  {t['name']}: percent RMS {t['percent_rms']:5.2f} %  ({t['activation']})")

# 4. A sweep over the maximum isometric force (local threads; executor="ray" for a cluster)
rows = myolab.sweep("examples/cat-soleus-perturbation.toml",
                    {"model.parameters.f_max_n": np.linspace(15.0, 35.0, 5)}, progress=False)
for r in rows:
    print(f"  F_max {r['model.parameters.f_max_n']:5.1f} N -> peak {r['peak_force']:.3f} N")
