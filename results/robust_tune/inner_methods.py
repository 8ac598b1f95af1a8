#!/usr/bin/env python3
"""The inner step's NLopt methods on the paper's case (results/robust_tune/inner_methods.md).

Runs `bipedmc synthesize` on studies/paper_robust.toml with each [synthesis] method (margins
off: the comparison is of the synthesis), reads each file, and writes the table.
Usage: BIPEDMC=<build>/bipedmc /usr/bin/python3 results/robust_tune/inner_methods.py
"""
import os
import pathlib
import re
import subprocess
import tempfile
import time

import h5py

here = pathlib.Path(__file__).resolve().parent
root = here.parents[1]
binary = os.environ.get("BIPEDMC", str(root / "build" / "bipedmc"))
base = (root / "studies" / "paper_robust.toml").read_text()
rows = []
with tempfile.TemporaryDirectory() as tmp:
    variants = [(m, 1) for m in ["cobyla", "auglag_bobyqa", "auglag_cobyla", "isres"]]
    variants += [("cobyla", 4), ("auglag_bobyqa", 4)]  # several starts per inner step (inner_starts)
    for method, starts in variants:
        text = re.sub(r'^method = ".*"$', f'method = "{method}"\ninner_starts = {starts}', base, flags=re.M)
        text = text.replace("constraint_margin = 0.02", "constraint_margin = 0.02\nverify_margins = false")
        study = pathlib.Path(tmp) / f"paper_robust_{method}_{starts}.toml"
        study.write_text(text)
        out = pathlib.Path(tmp) / f"{method}_{starts}.h5"
        t0 = time.time()
        p = subprocess.run([binary, "synthesize", str(study), "--out", str(out), "--quiet", "--threads", "2"],
                           capture_output=True, text=True)
        wall = time.time() - t0
        with h5py.File(out, "r") as f:
            it = f["iterations"]
            rows.append(dict(method=method, starts=starts, exit=p.returncode, certified=int(f.attrs["certified"]),
                             iterations=len(it["objective"]), objective=float(it["objective"][-1]),
                             scenarios=int(len(f["scenarios/stream"])), candidates=int(len(f["candidates/objective"])),
                             simulations=int(f.attrs["simulations"]), wall=wall,
                             verified=f"{int(f['verification'].attrs['all_met'])}/{int(f['verification'].attrs['samples'])}"))
lines = ["| method | starts | certified | iterations | objective (change) | scenarios | inner evaluations | simulations | wall [s] | verification |",
         "|---|---|---|---|---|---|---|---|---|---|"]
for r in rows:
    lines.append(f"| `{r['method']}` | {r['starts']} | {'yes' if r['certified'] else 'no'} | {r['iterations']} | {r['objective']:.4f} | "
                 f"{r['scenarios']} | {r['candidates']} | {r['simulations']} | {r['wall']:.0f} | {r['verified']} |")
(here / "inner_methods_table.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
