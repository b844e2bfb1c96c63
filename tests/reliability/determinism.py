#!/usr/bin/env python3
"""Determinism: the same study with the same thread count gives bitwise-identical CSVs
(wall-clock columns excepted); 1 and 2 OpenMP threads agree to 1e-12 relative.

    determinism.py MSSFEM_EXE WORKDIR
"""
import os
import shutil
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "scripts"))
import compare_results  # noqa: E402

exe, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
STUDIES = [
    ["shear-beam", "--quick", "--no-large-load", "--resolutions", "2x2x6,4x4x12"],
    ["tensile", "--quick"],
]


def run(tag, threads):
    out = os.path.join(work, tag)
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1")
    for s in STUDIES:
        subprocess.run([exe] + s + ["--quiet", "--out", out], env=env, check=True)
    return out


a1, b1, a2 = run("t1_a", 1), run("t1_b", 1), run("t2", 2)
status = 0
p, _ = compare_results.compare(a1, b1, 0.0, bitwise=True)
p += compare_results.check_dir(a1)
print(f"determinism: 1 thread twice: {len(p)} difference(s) (bitwise)")
for x in p[:20]:
    print("  ", x)
status |= bool(p)
p, worst = compare_results.compare(a1, a2, 1e-12, bitwise=False)
print(f"determinism: 1 vs 2 threads: {len(p)} difference(s) above 1e-12, largest {worst:.3g}")
for x in p[:20]:
    print("  ", x)
status |= bool(p)
n = sum(1 for f in compare_results.result_files(a1) if f.endswith(".csv"))
print(f"determinism: {n} CSV files compared")
sys.exit(1 if status or n == 0 else 0)
