"""Make the reference values of tests/against_scipy.rs with scipy and pingouin.

Run: python3 -m venv v && v/bin/pip install scipy pingouin pandas && v/bin/python make_fixtures.py
Writes ../tests/fixtures/reference.json. The inputs are drawn here with fixed seeds; the
outputs are scipy's and pingouin's, not myolab's.
"""
import json, os
import numpy as np
import pandas as pd
import pingouin as pg
import scipy
from scipy import stats

rng = np.random.default_rng(20121107)
out = {"versions": {"scipy": scipy.__version__, "pingouin": pg.__version__, "numpy": np.__version__}, "t_tests": [], "rm_anova": []}

for n, shift, spread in [(9, 0.5, 1.0), (10, 0.1, 2.0), (25, -0.3, 0.7), (5, 2.0, 0.5)]:
    a = rng.normal(10, spread, n)
    b = a + rng.normal(shift, spread, n)
    c = rng.normal(9, 2 * spread, n + 3)
    pr = stats.ttest_rel(a, b)
    wl = stats.ttest_ind(a, c, equal_var=False)
    os_ = stats.ttest_1samp(a, 10.0)
    out["t_tests"].append({
        "a": a.tolist(), "b": b.tolist(), "c": c.tolist(),
        "paired": {"t": pr.statistic, "df": float(pr.df), "p": pr.pvalue},
        "welch": {"t": wl.statistic, "df": float(wl.df), "p": wl.pvalue},
        "one_sample_mu10": {"t": os_.statistic, "df": float(os_.df), "p": os_.pvalue},
    })

def design(n, k, seed, violate):
    r = np.random.default_rng(seed)
    subj = r.normal(0, 1.0, (n, 1))
    effect = np.linspace(0, 0.8, k)[None, :]
    noise = r.normal(0, 0.6, (n, k))
    if violate:  # unequal variances of the differences: sphericity does not hold
        noise = noise * np.linspace(0.3, 2.5, k)[None, :]
    return 10 + subj + effect + noise

for n, k, seed, violate in [(9, 4, 1, False), (9, 4, 2, True), (12, 3, 3, False), (6, 5, 4, True), (20, 4, 5, True), (8, 2, 6, False)]:
    y = design(n, k, seed, violate)
    df = pd.DataFrame([(i, j, y[i, j]) for i in range(n) for j in range(k)], columns=["subject", "condition", "y"])
    aov = pg.rm_anova(data=df, dv="y", within="condition", subject="subject", correction=True, detailed=True)
    row = aov.iloc[0]
    wide = df.pivot(index="subject", columns="condition", values="y")
    gg = pg.epsilon(wide, correction="gg")
    hf = pg.epsilon(wide, correction="hf")
    f = float(row["F"])
    df1, df2 = float(aov.iloc[0]["DF"]), float(aov.iloc[1]["DF"])
    entry = {"data": y.tolist(), "F": f, "df1": df1, "df2": df2, "p": float(row["p_unc"]),
             "ss_conditions": float(row["SS"]), "ss_error": float(aov.iloc[1]["SS"]),
             "eps_gg": float(gg), "eps_hf": float(hf),
             "p_gg": float(stats.f.sf(f, df1 * gg, df2 * gg)),
             "p_hf": float(stats.f.sf(f, df1 * hf, df2 * hf))}
    if k > 2:
        sph = pg.sphericity(wide)
        entry.update({"mauchly_w": float(sph.W), "mauchly_chi2": float(sph.chi2), "mauchly_df": float(sph.dof), "mauchly_p": float(sph.pval)})
        entry["p_gg_pingouin"] = float(row["p_GG_corr"])
    out["rm_anova"].append(entry)

path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures", "reference.json")
with open(path, "w") as fh:
    json.dump(out, fh, indent=1)
print("wrote", path)
