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


def transient(results, out, save):
    """Tip histories u_y(t) at the finest resolution against the reference: every model with
    Newmark (left), one model with each integrator (right)."""
    path = os.path.join(results, "transient.csv")
    ref_path = os.path.join(results, "transient_reference.csv")
    if not (os.path.exists(path) and os.path.exists(ref_path)):
        print("skipped transient figure: no transient.csv / transient_reference.csv in", results)
        return
    rows = _read(path)
    ref = _read(ref_path)
    finest = max({r["resolution"] for r in rows}, key=_elements_along_x)
    fig, axes = plt.subplots(1, 2, figsize=(15, 5.5))
    t_ref = [float(r["t"]) for r in ref]
    uy_ref = [float(r["uy"]) * 1e3 for r in ref]
    cmap = plt.get_cmap("tab20")
    missing = 0
    for ax, pick in ((axes[0], lambda r: r["integrator"] == "newmark"),
                     (axes[1], lambda r: r["model"] == "baudet")):
        ax.plot(t_ref, uy_ref, color="black", lw=2.5, label="reference (deal.II, consistent mass)")
        chosen = [r for r in rows if r["resolution"] == finest and pick(r)]
        for i, r in enumerate(chosen):
            # The file name carries the mass only for models with several mass matrices.
            hist = os.path.join(results, f"transient_{r['model']}-{r['mass']}_{finest}_{r['integrator']}.csv")
            if not os.path.exists(hist):
                hist = os.path.join(results, f"transient_{r['model']}_{finest}_{r['integrator']}.csv")
            if not os.path.exists(hist):
                missing += 1
                continue
            h = _read(hist)
            ax.plot([float(x["t"]) for x in h], [float(x["uy"]) * 1e3 for x in h], color=cmap(i % 20),
                    lw=1.2, label=f"{r['model']} ({r['mass']}, {r['integrator']})")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tip u_y (mm)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_title(f"every model, Newmark, {finest}")
    axes[1].set_title(f"baudet, three integrators, {finest}")
    if missing:
        print(f"transient figure: {missing} history files missing (run without --no-node-files)")
    fig.suptitle("The cantilever released under sudden gravity: tip history")
    fig.tight_layout()
    save(fig, os.path.join(out, "transient_tip_history.png"))
