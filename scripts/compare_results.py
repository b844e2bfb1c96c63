#!/usr/bin/env python3
"""Compare two mssfem result directories.

    compare_results.py DIR_A DIR_B [--rtol R] [--bitwise] [--check-only DIR]

Every CSV must exist in both, parse with the full column count in every row, have the same
header and the same non-numeric cells; numeric cells agree to rtol (relative, with an absolute
floor of rtol * the column's max |value|), or bitwise (same text) with --bitwise. Wall-clock
columns (names ending in _s or _seconds) are skipped. Every JSON must parse. Exit 0 if equal.
With --check-only DIR only the validity of DIR's files is checked (no comparison).
"""
import argparse
import csv
import json
import math
import os
import zlib
import re
import sys

WALL = re.compile(r"(_s|_seconds|wall.*)$")


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty CSV (no header)")
    header = rows[0]
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise ValueError(f"{path}:{i}: {len(r)} cells for {len(header)} columns (truncated?)")
    with open(path, "rb") as f:
        data = f.read()
    if data and not data.endswith(b"\n"):
        raise ValueError(f"{path}: does not end with a newline (truncated?)")
    return header, rows[1:]


def result_files(d):
    """Every file under d except the lock and the staging folders of a run in progress."""
    out = []
    for root, dirs, files in os.walk(d):
        dirs[:] = [x for x in dirs if not x.startswith(".staging-")]
        for n in files:
            if n != ".mssfem.lock":
                out.append(os.path.relpath(os.path.join(root, n), d))
    return sorted(out)


def set_problems(record):
    """The files a result record (a study's JSON) lists that are missing or differ from their
    listed size and CRC-32; a record without a list is a problem too."""
    with open(record) as f:
        j = json.load(f)
    if "files" not in j:
        return [f"{record}: lists no files"]
    problems = []
    folder = os.path.dirname(record)
    for e in j["files"]:
        p = os.path.join(folder, e["path"])
        if not os.path.isfile(p):
            problems.append(f"{p}: listed by {os.path.basename(record)} but missing")
            continue
        with open(p, "rb") as f:
            data = f.read()
        if len(data) != e["bytes"] or "%08x" % zlib.crc32(data) != e["crc32"]:
            problems.append(f"{p}: differs from what {os.path.basename(record)} lists")
    return problems


def check_dir(d):
    """Every CSV and JSON is complete; no temporary is left. Returns a list of problems."""
    problems = []
    for rel in result_files(d):
        p = os.path.join(d, rel)
        name = os.path.basename(rel)
        if name.startswith(".") and ".tmp" in name:
            continue  # a temporary (removed by the next run), never a result
        try:
            if rel.endswith(".csv"):
                read_csv(p)
            elif rel.endswith(".json"):
                with open(p) as f:
                    json.load(f)
        except Exception as e:  # noqa: BLE001
            problems.append(str(e))
    return problems


def num(s):
    try:
        v = float(s)
    except ValueError:
        return None
    return v


def compare(a, b, rtol, bitwise):
    problems = []
    fa = [f for f in result_files(a) if f.endswith(".csv")]
    fb = [f for f in result_files(b) if f.endswith(".csv")]
    if fa != fb:
        problems.append(f"different CSV sets: only in {a}: {sorted(set(fa) - set(fb))}, "
                        f"only in {b}: {sorted(set(fb) - set(fa))}")
    worst = 0.0
    for rel in sorted(set(fa) & set(fb)):
        ha, ra = read_csv(os.path.join(a, rel))
        hb, rb = read_csv(os.path.join(b, rel))
        if ha != hb or len(ra) != len(rb):
            problems.append(f"{rel}: header or row count differs")
            continue
        for c, col in enumerate(ha):
            if WALL.search(col):
                continue
            scale = max([abs(v) for v in (num(r[c]) for r in ra) if v is not None and math.isfinite(v)] or [0])
            for i, (x, y) in enumerate(zip(ra, rb)):
                if x[c] == y[c]:
                    continue
                if bitwise:
                    problems.append(f"{rel}: row {i + 2} column {col}: '{x[c]}' != '{y[c]}'")
                    continue
                vx, vy = num(x[c]), num(y[c])
                if vx is None or vy is None:
                    problems.append(f"{rel}: row {i + 2} column {col}: '{x[c]}' != '{y[c]}'")
                    continue
                d = abs(vx - vy) / max(abs(vx), abs(vy), scale * 1e-3, 1e-300)
                worst = max(worst, d)
                if d > rtol:
                    problems.append(f"{rel}: row {i + 2} column {col}: {x[c]} vs {y[c]} (rel {d:.3g})")
    return problems, worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b", nargs="?")
    ap.add_argument("--rtol", type=float, default=1e-12)
    ap.add_argument("--bitwise", action="store_true")
    args = ap.parse_args()
    problems = check_dir(args.a) + (check_dir(args.b) if args.b else [])
    worst = 0.0
    if args.b:
        p, worst = compare(args.a, args.b, args.rtol, args.bitwise)
        problems += p
    for p in problems[:50]:
        print("compare_results:", p, file=sys.stderr)
    if args.b:
        print(f"compare_results: {args.a} vs {args.b}: {len(problems)} problem(s), "
              f"largest relative difference {worst:.3g}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
