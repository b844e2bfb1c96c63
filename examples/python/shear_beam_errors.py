"""A model's errors on the shear beam (Fig. 9) from Python: every model named on the command
line (your own registered model among them) at the study's resolutions against one converged
deal.II reference, as the CLI's shear-beam study measures them; a convergence plot and the
error along the beam's height at the finest resolution.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/shear_beam_errors.py \\
        [OUT_DIR] [--quick] [--model NAME ...]
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import mssfem  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
parser.add_argument("out", nargs="?", default="results/python")
parser.add_argument("--quick", action="store_true", help="the two coarsest resolutions only")
parser.add_argument("--model", nargs="+", default=["baudet", "mss-mc", "springs-volume", "fem-q1i"],
                    help="registered model names (mssfem.model_names())")
args = parser.parse_args()

study = mssfem.study("shear-beam")
resolutions = study.resolutions[: 2 if args.quick else 3]
problems = [study.problem(r) for r in resolutions]
# One reference on the coarsest mesh, evaluated at every resolution's nodes (as the study does).
points = np.vstack([p.nodes for p in problems])
ref = mssfem.reference(problems[0], tolerance=study.reference_tolerance, points=points)
print(f"reference: {ref['table'][-1]['dofs']} DOFs, change {ref['final_change']:.1e}")
starts = np.cumsum([0] + [p.num_nodes for p in problems])
u_refs = [ref["u"][a:b] for a, b in zip(starts[:-1], starts[1:])]

rows, finest = [], {}
for model in args.model:
    for res, p, u_ref in zip(resolutions, problems, u_refs):
        u, info = mssfem.solve(model, p)
        e = mssfem.node_errors(p, u, u_ref)
        rows.append({"model": model, "resolution": res, "bricks": p.num_bricks,
                     "mean_nrm": e["mean_nrm"], "max_nrm": e["max_nrm"]})
        print(f"{model:16s} {res:8s} mean_nrm {100 * e['mean_nrm']:.3f} %", flush=True)
        finest[model] = (p, e["err_nrm"])

os.makedirs(args.out, exist_ok=True)
with open(os.path.join(args.out, "shear_beam_errors.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)

fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
for model in args.model:
    mine = [r for r in rows if r["model"] == model]
    a.loglog([r["bricks"] for r in mine], [100 * r["mean_nrm"] for r in mine], "o-", label=model)
    p, err = finest[model]
    z = p.nodes[:, 2]
    levels = np.unique(np.round(z, 12))
    b.plot(levels, [100 * err[np.isclose(z, h)].mean() for h in levels], label=model)
a.set_xlabel("bricks")
a.set_ylabel("mean |u − u_ref| / max |u_ref| (%)")
a.set_title("convergence")
b.set_xlabel("height z (m)")
b.set_ylabel("error, mean over the nodes at z (%)")
b.set_title(f"along the beam at {resolutions[-1]}")
a.legend()
fig.suptitle(f"shear beam (commit {mssfem.commit()[:7]})")
fig.tight_layout()
path = os.path.join(args.out, "shear_beam_errors.png")
fig.savefig(path + ".tmp.png", dpi=120)
os.replace(path + ".tmp.png", path)
print("wrote", path)
