"""Modal study figure: frequency error against resolution per mode family, spurious modes.

Reads RESULTS/modal.csv and RESULTS/modal_reference.csv (written by `mssfem modal`).
"""
import csv
import json
import os
from collections import defaultdict

import matplotlib.pyplot as plt

import ranking

FAMILIES = ["bending-y", "bending-z", "torsion", "axial"]


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _elements_along_x(res):
    return int(res.split("x")[0])


def modal(results, out, save):
    path = os.path.join(results, "modal.csv")
    ref_path = os.path.join(results, "modal_reference.csv")
    if not (os.path.exists(path) and os.path.exists(ref_path)):
        print("skipped modal figure: no modal.csv / modal_reference.csv in", results)
        return
    rows = _read(path)
    ref = _read(ref_path)
    first_of = {}
    for r in ref:
        first_of.setdefault(r["family"], int(r["mode"]))
    variants = []
    for r in rows:
        v = (r["model"], r["mass"])
        if v not in variants:
            variants.append(v)
    cmap = plt.get_cmap("tab20")
    style = {f"{m} ({k})": (cmap(i % 20), ranking.MARKERS[i % len(ranking.MARKERS)])
             for i, (m, k) in enumerate(variants)}
    # The reference's own accuracy (its last refinement's change, %): errors below it are
    # drawn at it with open markers.
    floor = 1e-3
    try:
        with open(os.path.join(results, "modal.json")) as f:
            floor = max(abs(json.load(f)["reference"]["final_change"]) * 100, 1e-6)
    except (OSError, KeyError, ValueError):
        pass
    # (variant, ref_mode, res) -> (mac, |error| %): the model mode of highest MAC per ref mode.
    best = {}
    spurious = defaultdict(int)
    for r in rows:
        v = (r["model"], r["mass"])
        if r["ref_mode"] == "0":
            spurious[(v, r["resolution"])] += 1
            continue
        key = (v, int(r["ref_mode"]), r["resolution"])
        mac = float(r["mac"])
        if key not in best or mac > best[key][0]:
            best[key] = (mac, abs(float(r["frequency_error"])) * 100)
    resolutions = sorted({r["resolution"] for r in rows}, key=_elements_along_x)
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    panels = [f for f in FAMILIES if f in first_of]
    for ax, fam in zip(axes.flat, panels):
        mode = first_of[fam]
        f_ref = float(ref[mode - 1]["frequency_hz"])
        for v in variants:
            name = f"{v[0]} ({v[1]})"
            xs, ys = [], []
            for res in resolutions:
                if (v, mode, res) in best:
                    xs.append(_elements_along_x(res))
                    ys.append(best[(v, mode, res)][1])
            if xs:
                color, marker = style[name]
                ranking.plot_floored(ax, xs, ys, [floor] * len(ys), color, marker, name)
                ax.set_xscale("log")
        ax.set_title(f"first {fam} mode (reference mode {mode}, {f_ref:.3g} Hz)")
        ax.set_xticks([_elements_along_x(r) for r in resolutions])
        ax.set_xticklabels(resolutions)
        ax.minorticks_off()
        ax.set_xlabel("resolution")
        ax.set_ylabel("|frequency error| (%)")
        ax.grid(True, which="both", alpha=0.3)
    ax = axes.flat[4]
    width = 0.8 / max(len(variants), 1)
    for i, v in enumerate(variants):
        name = f"{v[0]} ({v[1]})"
        counts = [spurious.get((v, res), 0) for res in resolutions]
        color, _ = style[name]
        ax.bar([k + i * width for k in range(len(resolutions))], counts, width, color=color, label=name)
    ax.set_xticks([k + 0.4 - width / 2 for k in range(len(resolutions))])
    ax.set_xticklabels(resolutions)
    ax.set_title("spurious modes below the 12th reference frequency")
    ax.set_ylabel("count")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    axes.flat[5].axis("off")
    axes.flat[5].legend(handles, labels, loc="center", fontsize=9)
    fig.suptitle("Natural frequencies of the cantilever against the converged deal.II modal reference")
    fig.tight_layout()
    save(fig, os.path.join(out, "modal_frequency_error.png"))
