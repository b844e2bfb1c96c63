"""Finite-strain figures: the large-load studies against the finite-strain (SVK) reference, and
the tensile cube beside the closed-form uniaxial SVK and neo-Hookean laws."""
import csv
import json
import os
from collections import defaultdict

import matplotlib.pyplot as plt

STUDIES = (("cantilever", ("x", "y")), ("shear-beam", ("x", "z")), ("l-shape", ("x", "z")))


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _res_key(res):
    return tuple(int(v) for v in res.split("x")) if "x" in res else (0,)


def large(results, out, save):
    """fig_large_<study>.png: deformed shape (reference and the finest MSS run) and the mean
    per-node error against the finite-strain reference vs node count, every model."""
    for study, (a, b) in STUDIES:
        path = os.path.join(results, f"{study}_large.csv")
        if not os.path.exists(path):
            print("skip", f"fig_large_{study}.png", f"(no {study}_large.csv)")
            continue
        rows = _read(path)
        info = {}
        jpath = os.path.join(results, f"{study}.json")
        if os.path.exists(jpath):
            with open(jpath) as f:
                info = json.load(f).get("large_load_reference", {})
        fig, (ax_shape, ax_err) = plt.subplots(1, 2, figsize=(11, 4.2))
        by_model = defaultdict(list)
        for r in rows:
            by_model[r["model"]].append((int(r["nodes"]), 100 * float(r["mean_rel"])))
        for m, pts in by_model.items():
            pts.sort()
            style = dict(color="black", linestyle="--", marker="x") if m == "linear-reference" else dict(marker="o")
            ax_err.loglog([p[0] for p in pts], [p[1] for p in pts], label=m, **style)
        ax_err.set_xlabel("nodes")
        ax_err.set_ylabel("mean |u - u_svk| / |u_svk| (%)")
        ax_err.grid(alpha=0.3, which="both")
        ax_err.legend(fontsize=7)
        # Deformed shape: the finest resolution the baudet model ran at.
        res = sorted({r["resolution"] for r in rows if r["model"] == "baudet"}, key=_res_key)
        node_file = os.path.join(results, f"{study}_large_baudet_{res[-1]}.csv") if res else ""
        ia, ib = "xyz".index(a), "xyz".index(b)
        if node_file and os.path.exists(node_file):
            nodes = _read(node_file)
            X = [[float(n[c]) for c in "xyz"] for n in nodes]
            U = [[float(n[f"u{c}"]) for c in "xyz"] for n in nodes]
            R = [[float(n[f"u{c}_ref"]) for c in "xyz"] for n in nodes]
            ax_shape.scatter([x[ia] for x in X], [x[ib] for x in X], s=2, color="0.75", label="rest")
            ax_shape.scatter([x[ia] + r[ia] for x, r in zip(X, R)], [x[ib] + r[ib] for x, r in zip(X, R)],
                             s=3, color="black", label="finite-strain reference (svk)")
            ax_shape.scatter([x[ia] + u[ia] for x, u in zip(X, U)], [x[ib] + u[ib] for x, u in zip(X, U)],
                             s=3, color="tab:blue", label=f"baudet {res[-1]}")
            ax_shape.set_aspect("equal")
            ax_shape.set_xlabel(f"{a} (m)")
            ax_shape.set_ylabel(f"{b} (m)")
            ax_shape.legend(fontsize=7, loc="best")
        else:
            ax_shape.set_axis_off()
        conv = ""
        if info:
            conv = (f"; reference {info.get('law')} Q{info.get('degree')} r{info.get('refinements')}, "
                    f"{info.get('dofs')} DOFs, change {100 * float(info.get('final_change', -1)):.2g} %"
                    + ("" if info.get("converged") else " (not converged)"))
        fig.suptitle(f"{study}, large load (x{float(info.get('load_factor', 0)):g}){conv}", fontsize=9)
        save(fig, os.path.join(out, f"fig_large_{study}.png"))


def tensile(results, out, save):
    """fig_tensile_finite_strain.png: nominal stress vs stretch of the cube (baudet, each rule)
    beside the closed-form SVK and neo-Hookean laws, and the E error against the SVK law."""
    path = os.path.join(results, "tensile.csv")
    if not os.path.exists(path):
        return print("skip fig_tensile_finite_strain.png (no tensile.csv)")
    rows = [r for r in _read(path) if r["model"] == "baudet" and "P_svk" in r]
    if not rows:
        return print("skip fig_tensile_finite_strain.png (tensile.csv has no finite-strain columns)")
    nus = sorted({float(r["nu"]) for r in rows})
    nu = 0.3 if 0.3 in nus else nus[0]
    Es = sorted({float(r["E"]) for r in rows})
    E = 1000.0 if 1000.0 in Es else Es[0]
    sel = [r for r in rows if float(r["nu"]) == nu and float(r["E"]) == E]
    fig, (ax_p, ax_e) = plt.subplots(1, 2, figsize=(10, 4))
    rules = sorted({r["corrective"] for r in sel})
    for rule in rules:
        pts = sorted((float(r["stretch"]), float(r["strain"]) * E, float(r["E_error_svk"]),
                      float(r["strain"])) for r in sel if r["corrective"] == rule)
        ax_p.plot([p[0] for p in pts], [p[1] for p in pts], marker=".", label=f"MSS, rule '{rule}'")
        ax_e.plot([100 * p[3] for p in pts], [100 * p[2] for p in pts], marker=".", label=f"rule '{rule}'")
    ref = sorted((float(r["stretch"]), float(r["P_svk"]), float(r["P_neo_hookean"]))
                 for r in sel if r["corrective"] == rules[0])
    ax_p.plot([p[0] for p in ref], [p[1] for p in ref], "k-", lw=2, label="SVK (closed form)")
    ax_p.plot([p[0] for p in ref], [p[2] for p in ref], "k--", lw=2, label="neo-Hookean (closed form)")
    ax_p.plot([p[0] for p in ref], [E * (p[0] - 1) for p in ref], "k:", label="linear, E (s - 1)")
    ax_p.set_xlabel("stretch s = 1 + η/L")
    ax_p.set_ylabel("nominal stress (Pa)")
    ax_p.legend(fontsize=7)
    ax_p.grid(alpha=0.3)
    ax_e.axhline(0, color="black", lw=0.5)
    ax_e.set_xlabel("force-controlled strain F/(EA) (%)")
    ax_e.set_ylabel("E error against SVK, F / P_svk(s) - 1 (%)")
    ax_e.legend(fontsize=7)
    ax_e.grid(alpha=0.3)
    fig.suptitle(f"One cubic element to 20 % at finite strain, E = {E:g} Pa, ν = {nu:g}", fontsize=9)
    save(fig, os.path.join(out, "fig_tensile_finite_strain.png"))
