#!/usr/bin/python3
"""Draws the paper's figures from results/ only (CSV written by `mssfem`).

Usage: /usr/bin/python3 paper_figures/make_figures.py --results results --out results/figures
Each figure is skipped, with a note, when its CSV is missing. Files are written to a temporary
name and renamed, so an interrupted run leaves no truncated PNG.
"""
import argparse
import csv
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import finite_strain  # noqa: E402
import modal  # noqa: E402
import ranking  # noqa: E402
import work_precision  # noqa: E402

MODEL_STYLE = {"baudet": ("tab:blue", "o"), "vangelder": ("tab:red", "s"), "fem-q1": ("tab:green", "^")}
# Paper's reported per-node errors (mean, max, SD, %) by resolution, Fig. 9, 11, 12 captions.
PAPER = {
    "shear-beam": {"2x2x6": (13, 33, 1.3), "4x4x12": (6, 14, 0.33), "8x8x24": (3, 6, 0.03)},
    "l-shape": {"2x2x2": (6.99, 18, 0.94), "4x4x4": (3.37, 7, 0.20), "8x8x8": (0.66, 1.6, 0.01)},
    "cantilever": {"4x1x1": (16.31, 38, 2.83), "8x2x2": (7.08, 16.7, 0.58), "16x4x4": (0.68, 4.05, 0.03)},
}


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


save = ranking.save


def fig_tensile(results, out, column, fname, ylabel):
    path = os.path.join(results, "tensile.csv")
    if not os.path.exists(path):
        return print("skip", fname, "(no tensile.csv)")
    rows = [r for r in read(path) if r["model"] == "baudet"]
    Es = sorted({float(r["E"]) for r in rows})
    E = 1000.0 if 1000.0 in Es else Es[0]
    rules = [r for r in ("applied", "deformation", "trace", "none") if any(x["corrective"] == r for x in rows)]
    fig, axes = plt.subplots(1, len(rules), figsize=(4.2 * len(rules), 3.6), sharey=True, squeeze=False)
    for ax, rule in zip(axes[0], rules):
        curves = defaultdict(list)
        for r in rows:
            if r["corrective"] == rule and float(r["E"]) == E:
                curves[float(r["nu"])].append((100 * float(r["strain"]), 100 * abs(float(r[column]))))
        for nu, pts in sorted(curves.items()):
            pts.sort()
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=".", label=f"ν={nu:g}")
        ax.set_title(f"rule '{rule}'" + (" (paper's convention)" if rule == "applied" else ""))
        ax.set_xlabel("stretch η/L (%)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(ylabel)
    axes[0][-1].legend(fontsize=8)
    fig.suptitle(f"One cubic element in tensile stress, E = {E:g} Pa")
    save(fig, os.path.join(out, fname))


def fig_shear_element(results, out):
    path = os.path.join(results, "shear-element.csv")
    if not os.path.exists(path):
        return print("skip fig10 (no shear-element.csv)")
    rows = read(path)
    rules = [r for r in ("deformation", "trace", "none") if any(x["corrective"] == r for x in rows)]
    fig, axes = plt.subplots(1, len(rules), figsize=(4.2 * len(rules), 3.6), sharey=True, squeeze=False)
    for ax, rule in zip(axes[0], rules):
        curves = defaultdict(list)
        for r in rows:
            if r["corrective"] == rule:
                curves[float(r["nu"])].append((float(r["angle_deg"]), 100 * float(r["G_error"])))
        for nu, pts in sorted(curves.items()):
            pts.sort()
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=".", label=f"ν={nu:g}")
        ax.set_title(f"rule '{rule}'")
        ax.set_xlabel("shearing angle α (deg)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("error on G (%)")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("One cubic element under imposed affine shear")
    save(fig, os.path.join(out, "fig10_G_error.png"))


def res_key(res):
    return math.prod(int(x) for x in res.split("x"))


def error_vs_resolution(ax, rows, study, measure="rel"):
    by_model = defaultdict(list)
    for r in rows:
        by_model[r["model"]].append(r)
    for model, rs in by_model.items():
        rs.sort(key=lambda r: res_key(r["resolution"]))
        color, marker = MODEL_STYLE.get(model, ("k", "x"))
        x = range(len(rs))
        ax.semilogy(x, [100 * float(r[f"mean_{measure}"]) for r in rs], color=color, marker=marker, label=f"{model} mean")
        ax.semilogy(x, [100 * float(r[f"max_{measure}"]) for r in rs], color=color, marker=marker, ls="--", label=f"{model} max")
        ax.set_xticks(list(x), [r["resolution"] for r in rs])
    paper = PAPER.get(study, {})
    if paper and by_model:
        ref = sorted(next(iter(by_model.values())), key=lambda r: res_key(r["resolution"]))
        labels = [r["resolution"] for r in ref]
        pts = [(labels.index(k), v) for k, v in paper.items() if k in labels]
        if pts:
            ax.semilogy([p[0] for p in pts], [p[1][0] for p in pts], "k*", ms=10, label="paper mean")
            ax.semilogy([p[0] for p in pts], [p[1][1] for p in pts], "kx", ms=8, label="paper max")
    ax.set_xlabel("resolution (bricks)")
    ax.set_ylabel("per-node error |u-u_ref|/|u_ref| (%)" if measure == "rel" else "per-node error / max|u_ref| (%)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)


def error_map(ax, results, study, model, res, proj):
    path = os.path.join(results, f"{study}_{model}_{res}.csv")
    if not os.path.exists(path):
        ax.set_visible(False)
        return
    rows = read(path)
    a, b = proj
    sc = ax.scatter([float(r[a]) for r in rows], [float(r[b]) for r in rows],
                    c=[100 * float(r["err_rel"]) for r in rows], cmap="viridis", s=8)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{a} (m)")
    ax.set_ylabel(f"{b} (m)")
    ax.set_title(f"{model} {res}: per-node error (%)")
    plt.colorbar(sc, ax=ax, shrink=0.8)


def fig_structural(results, out, study, fname, proj):
    path = os.path.join(results, f"{study}.csv")
    if not os.path.exists(path):
        return print("skip", fname, f"(no {study}.csv)")
    rows = [r for r in read(path) if r["model"] in MODEL_STYLE]  # the paper's models; ranking.png has all
    resolutions = sorted({r["resolution"] for r in rows}, key=res_key)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    error_map(axes[0], results, study, "baudet", resolutions[min(1, len(resolutions) - 1)], proj)
    error_vs_resolution(axes[1], rows, study)
    fig.suptitle(f"{study}: per-node displacement error against the converged deal.II reference")
    save(fig, os.path.join(out, fname))


def fig_cantilever(results, out):
    path = os.path.join(results, "cantilever_neutral_axis.csv")
    summary = os.path.join(results, "cantilever.csv")
    if not os.path.exists(path) or not os.path.exists(summary):
        return print("skip fig12 (no cantilever CSVs)")
    rows = read(path)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    curves = defaultdict(list)
    for r in rows:
        curves[(r["model"], r["resolution"])].append(r)
    finest = None
    for (model, res), rs in sorted(curves.items(), key=lambda kv: (kv[0][0], res_key(kv[0][1]))):
        rs.sort(key=lambda r: float(r["x"]))
        if model == "baudet":
            ax.plot([float(r["x"]) for r in rs], [1e3 * float(r["uy_mean"]) for r in rs], marker=".", label=f"baudet {res}")
        if finest is None or res_key(res) > res_key(finest[1]):
            finest = (model, res)
    rs = sorted(curves[finest], key=lambda r: float(r["x"]))
    ax.plot([float(r["x"]) for r in rs], [1e3 * float(r["uy_ref_mean"]) for r in rs], "k-", lw=2, label="deal.II reference")
    ax.plot([float(r["x"]) for r in rs], [1e3 * float(r["uy_eq12"]) for r in rs], "k--", label="eq. (12), Euler-Bernoulli")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("neutral-axis deflection u_y (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    error_vs_resolution(axes[1], read(summary), "cantilever")
    fig.suptitle("Cantilever under gravity (400x100x100 mm, E = 1 kPa, ν = 0.3)")
    save(fig, os.path.join(out, "fig12_cantilever.png"))


def table1(results, out):
    path = os.path.join(results, "table1.csv")
    if not os.path.exists(path):
        return print("skip table1.md (no table1.csv)")
    paper = {0.0: (0.5, 0.75), 0.25: (0.5714, 0.6286), 0.5: (0.6667, 0.5556)}
    lines = ["| model | ν input | E input (Pa) | ν measured | E measured / E | paper ν | paper E/E_VG |",
             "|---|---|---|---|---|---|---|"]
    for r in read(path):
        nu, E = float(r["nu_input"]), float(r["E_input"])
        p = paper.get(nu) if r["model"] == "vangelder" else None
        lines.append(f"| {r['model']} | {nu:g} | {E:g} | {float(r['nu_measured']):.4f} | "
                     f"{float(r['E_measured']) / E:.4f} | {p[0] if p else '—'} | {p[1] if p else '—'} |")
    tmp = os.path.join(out, ".table1.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(out, "table1.md"))
    print("wrote", os.path.join(out, "table1.md"))


def comparison(results, out):
    """Our measured tables beside the paper's (Fig. 7 at 10 %, Fig. 9, 11, 12 means and maxima)."""
    lines = ["# Measured vs paper", ""]
    path = os.path.join(results, "tensile.csv")
    if os.path.exists(path):
        paper7 = {0.3: 2.8, 0.4: 2.0, 0.49: 1.5}
        rows = [r for r in read(path) if r["model"] == "baudet" and abs(float(r["strain"]) - 0.10) < 1e-9
                and float(r["E"]) == 1000.0]
        lines += ["## Fig. 7: E error of one cube at 10 % stretch (E = 1000 Pa)", "",
                  "| ν | paper | ours, rule applied | ours, rule deformation | ours, rule trace | ours, rule none |",
                  "|---|---|---|---|---|---|"]
        for nu in sorted({float(r["nu"]) for r in rows}):
            cell = {r["corrective"]: f"{100 * float(r['E_error']):+.2f} %" for r in rows if float(r["nu"]) == nu}
            lines.append(f"| {nu:g} | {('+%.1f %%' % paper7[nu]) if nu in paper7 else '—'} | "
                         + " | ".join(cell.get(k, "—") for k in ("applied", "deformation", "trace", "none")) + " |")
        lines.append("")
    for study, fig in (("shear-beam", "Fig. 9"), ("l-shape", "Fig. 11"), ("cantilever", "Fig. 12")):
        path = os.path.join(results, f"{study}.csv")
        if not os.path.exists(path):
            continue
        rows = read(path)
        lines += [f"## {fig}: {study}, per-node error |u-u_ref|/|u_ref| (mean / SD / max, %)", "",
                  "| resolution | paper M / SD / MAX | baudet | vangelder | fem-q1 |", "|---|---|---|---|---|"]
        for res in sorted({r["resolution"] for r in rows}, key=res_key):
            def cell(model):
                for r in rows:
                    if r["model"] == model and r["resolution"] == res:
                        return f"{100 * float(r['mean_rel']):.2f} / {100 * float(r['sd_rel']):.2f} / {100 * float(r['max_rel']):.1f}"
                return "—"
            p = PAPER.get(study, {}).get(res)
            lines.append(f"| {res} | {f'{p[0]:g} / {p[2]:g} / {p[1]:g}' if p else '—'} | {cell('baudet')} | {cell('vangelder')} | {cell('fem-q1')} |")
        lines.append("")
    tmp = os.path.join(out, ".comparison.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(out, "comparison.md"))
    print("wrote", os.path.join(out, "comparison.md"))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--results", default="results")
    ap.add_argument("--out", default=None, help="default: RESULTS/figures")
    a = ap.parse_args()
    out = a.out or os.path.join(a.results, "figures")
    if not os.path.isdir(a.results):
        sys.exit(f"make_figures: results directory '{a.results}' does not exist")
    os.makedirs(out, exist_ok=True)
    fig_tensile(a.results, out, "E_error", "fig07_E_error.png", "|error on E| (%)")
    fig_tensile(a.results, out, "nu_error", "fig08_nu_error.png", "|error on ν| (%)")
    fig_structural(a.results, out, "shear-beam", "fig09_shear_beam.png", ("x", "z"))
    fig_shear_element(a.results, out)
    fig_structural(a.results, out, "l-shape", "fig11_l_shape.png", ("x", "y"))
    fig_cantilever(a.results, out)
    table1(a.results, out)
    comparison(a.results, out)
    ranking.ranking(a.results, out, save)
    ranking.poisson(a.results, out, save)
    finite_strain.large(a.results, out, save)
    finite_strain.tensile(a.results, out, save)
    modal.modal(a.results, out, save)
    modal.transient(a.results, out, save)
    try:
        work_precision.work_precision(a.results, out, save, skip_missing=True)
    except work_precision.InputError as e:
        sys.exit(f"make_figures: {e}")


if __name__ == "__main__":
    main()
