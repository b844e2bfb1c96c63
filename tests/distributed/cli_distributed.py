#!/usr/bin/python3
"""`mpirun -np 2 mssfem cantilever --distributed` against the serial command.

The per-node displacements of every resolution whose MSS tangent is regular (8x2x2; the 4x1x1
Baudet cantilever has zero-energy modes, so its solution is not unique) agree to 1e-10 of
max |u|, the record says which solver ran on how many ranks, rank 1 leaves no scratch folder,
each model's .pvtu index and its two pieces (one per rank) are in the output folder and listed
in the record with their checksums, and a command that cannot use the ranks is refused with
status 2 on every rank.
Usage: cli_distributed.py MPIRUN MSSFEM WORKDIR
"""
import csv
import glob
import json
import os
import shutil
import subprocess
import sys

mpirun, mssfem, work = sys.argv[1:4]
env = dict(os.environ, OMP_NUM_THREADS="1", TMPDIR=os.path.join(work, "tmp"))
shutil.rmtree(work, ignore_errors=True)
os.makedirs(env["TMPDIR"])
MPI = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", "2", "-x", "OMP_NUM_THREADS",
       "-x", "TMPDIR"]
ARGS = ["cantilever", "--quick", "--model", "baudet,vangelder", "--no-large-load", "--quiet"]


def run(cmd):
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout + p.stderr


def displacements(path):
    with open(path) as f:
        return [(float(r["ux"]), float(r["uy"]), float(r["uz"])) for r in csv.DictReader(f)]


failures = 0


def check(ok, what):
    global failures
    print(("ok   " if ok else "FAIL ") + what)
    failures += 0 if ok else 1


rc, out = run([mssfem] + ARGS + ["--out", os.path.join(work, "serial")])
check(rc == 0, "serial cantilever: status %d %s" % (rc, out.strip()[-300:] if rc else ""))
rc, out = run(MPI + [mssfem] + ARGS + ["--distributed", "--out", os.path.join(work, "dist")])
check(rc == 0, "distributed cantilever on 2 ranks: status %d %s" % (rc, out.strip()[-300:] if rc else ""))
if failures == 0:
    for model in ("baudet", "vangelder"):
        a = displacements(os.path.join(work, "serial", "cantilever_%s_8x2x2.csv" % model))
        b = displacements(os.path.join(work, "dist", "cantilever_%s_8x2x2.csv" % model))
        scale = max(abs(c) for row in a for c in row)
        diff = max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb)) / scale
        check(len(a) == len(b) and diff <= 1e-10,
              "%s 8x2x2: max |u_dist - u_serial| / max |u| = %.2e (limit 1e-10)" % (model, diff))
    record = json.load(open(os.path.join(work, "dist", "cantilever.json")))
    runs = record["runs"]
    solvers = {r.get("linear_solver") for r in runs}
    ranks = {r.get("mpi_ranks") for r in runs}
    check(solvers == {"trilinos-ml-gmres"} and ranks == {2},
          "the record names the distributed solver and 2 ranks: %s, %s" % (solvers, ranks))
    check(record["options"].get("distributed") is True, "the record's options say distributed")
    listed = {f["path"] for f in record["files"]}
    for model in ("baudet", "vangelder"):
        stem = "cantilever_%s_8x2x2" % model
        parts = [stem + ".pvtu", stem + ".0.vtu", stem + ".1.vtu"]
        present = [os.path.exists(os.path.join(work, "dist", f)) for f in parts]
        check(all(present) and set(parts) <= listed,
              "%s: the .pvtu and one piece per rank, written and listed: %s" % (model, present))
        index = open(os.path.join(work, "dist", parts[0])).read() if present[0] else ""
        check(all('Source="%s"' % f in index for f in parts[1:]),
              "%s: the .pvtu names both pieces" % model)
    pvtu = {r.get("pvtu") for r in runs if r.get("resolution") == "8x2x2"}
    check(pvtu == {"cantilever_baudet_8x2x2.pvtu", "cantilever_vangelder_8x2x2.pvtu"},
          "the runs name their .pvtu: %s" % pvtu)
left = glob.glob(os.path.join(env["TMPDIR"], "mssfem-rank*"))
check(not left, "no rank scratch folder left: %s" % left)

rc, out = run(MPI + [mssfem, "tensile", "--quick", "--out", os.path.join(work, "refused")])
check(rc == 2 and "--distributed" in out, "tensile on 2 ranks is refused with status 2 (%d)" % rc)
check(not os.path.exists(os.path.join(work, "refused", "tensile.json")), "and writes nothing")
sys.exit(1 if failures else 0)
