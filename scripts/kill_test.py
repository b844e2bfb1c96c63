#!/usr/bin/env python3
"""Kill test: `mssfem reproduce --quick` killed (SIGKILL and SIGINT alternately) at
seeded random times never leaves a partial result that looks valid, and the rerun completes with
outputs identical to an uninterrupted run.

    kill_test.py MSSFEM_EXE WORKDIR [--kills N] [--seed S]

After each kill: every CSV present parses with its full column count and ends with a newline,
every JSON parses, anything else is a temporary (a dot-file with .tmp in its name), and every
study's result set is whole: each file its JSON lists is present with the listed size and CRC-32
(the complete old set or the complete new one), unless the kill came after the set's commit
point (a staging folder with a manifest), which the next run completes. A second run on a folder
whose lock is held is refused and changes nothing. The final uninterrupted rerun must complete
or discard the staging folders and remove the temporaries, and its CSVs must equal the reference
run's (bitwise, wall-clock columns such as solve_s excepted; the JSON files must be the same set).
Then one listed file is deleted and another corrupted: reproduce must rerun those studies and
restore both. Exit 0 on success.
"""
import argparse
import fcntl
import glob
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_results  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("exe")
ap.add_argument("work")
ap.add_argument("--kills", type=int, default=6)
ap.add_argument("--seed", type=int, default=8)
args = ap.parse_args()
rng = random.Random(args.seed)
shutil.rmtree(args.work, ignore_errors=True)
os.makedirs(args.work)
ref, out = os.path.join(args.work, "reference"), os.path.join(args.work, "killed")
env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))


def reproduce(d, **kw):
    return subprocess.Popen([args.exe, "reproduce", "--quick", "--quiet", "--out", d], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)


t0 = time.monotonic()
p = reproduce(ref)
_, err = p.communicate()
if p.returncode != 0:
    sys.exit(f"kill_test: reference run failed ({p.returncode}): {err.decode()[-2000:]}")
T = time.monotonic() - t0
print(f"kill_test: reference run {T:.1f} s, {len(compare_results.result_files(ref))} files")

failures = []
temporaries_seen = 0
interrupted_publishes = 0
for k in range(args.kills):
    sig = signal.SIGKILL if k % 2 == 0 else signal.SIGINT
    at = rng.uniform(0.02, 0.98) * T
    p = reproduce(out)
    try:
        p.wait(timeout=at)
        print(f"kill_test: kill {k + 1}: finished before {at:.2f} s")
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, sig)  # our own child's process group (mssfem and any MPI helper)
        p.wait()
        print(f"kill_test: kill {k + 1}: {signal.Signals(sig).name} at {at:.2f} s, "
              f"exit {p.returncode}")
    p.stderr.close()
    problems = compare_results.check_dir(out)
    for record in glob.glob(os.path.join(out, "*.json")):
        study = os.path.basename(record)[:-5]
        if os.path.exists(os.path.join(out, f".staging-{study}", ".manifest.json")):
            interrupted_publishes += 1  # after its commit point: the next run completes it
            continue
        problems += compare_results.set_problems(record)
    for rel in compare_results.result_files(out):
        name = os.path.basename(rel)
        temporaries_seen += name.startswith(".") and ".tmp" in name
        if not name.startswith(".") and ".tmp" in name:
            problems.append(f"{rel}: a temporary that is not a dot-file")
    for x in problems:
        failures.append(f"after kill {k + 1}: {x}")

# A second run on a folder whose lock another run holds is refused at once and changes nothing.
os.makedirs(out, exist_ok=True)
before = {f: os.path.getmtime(os.path.join(out, f)) for f in compare_results.result_files(out)}
with open(os.path.join(out, ".mssfem.lock"), "a+") as lock:
    fcntl.flock(lock, fcntl.LOCK_EX)
    p = reproduce(out)
    _, err = p.communicate()
if p.returncode != 2 or b"in use by another mssfem run" not in err:
    failures.append(f"a locked folder was not refused: exit {p.returncode}, {err.decode()[-500:]}")
after = {f: os.path.getmtime(os.path.join(out, f)) for f in compare_results.result_files(out)}
if after != before:
    failures.append("the refused run changed the folder")

# A temporary as a kill during a write leaves it (truncated, pid of a dead process): the rerun
# must remove it, and it must never be mistaken for a result.
os.makedirs(out, exist_ok=True)
with open(os.path.join(out, ".shear-beam.tmp999999.csv"), "w") as f:
    f.write("model,resolution,nodes\nbaudet,2x2")
p = reproduce(out)
_, err = p.communicate()
if p.returncode != 0:
    failures.append(f"rerun failed ({p.returncode}): {err.decode()[-2000:]}")
left = [f for f in compare_results.result_files(out) if ".tmp" in f]
if left:
    failures.append(f"rerun left temporaries: {left}")
diff, worst = compare_results.compare(ref, out, 0.0, bitwise=True)
failures += [f"rerun vs reference: {x}" for x in diff]
ja = sorted(f for f in compare_results.result_files(ref) if f.endswith(".json"))
jb = sorted(f for f in compare_results.result_files(out) if f.endswith(".json"))
if ja != jb:
    failures.append(f"JSON sets differ: {ja} vs {jb}")
failures += compare_results.check_dir(out)
if glob.glob(os.path.join(out, ".staging-*")):
    failures.append("rerun left staging folders")
records = sorted(glob.glob(os.path.join(out, "*.json")))
for record in records:
    failures += [f"after the rerun: {x}" for x in compare_results.set_problems(record)]

# Repair: a deleted and a corrupted result file are found by reproduce, which reruns their studies.
def listed(record, ext):
    with open(record) as f:
        return [e["path"] for e in json.load(f)["files"] if e["path"].endswith(ext)]


deleted = os.path.join(out, listed(os.path.join(out, "cantilever.json"), ".vtu")[0])
corrupted = os.path.join(out, "shear-beam.csv")
os.remove(deleted)
with open(corrupted, "r+b") as f:
    f.seek(-2, os.SEEK_END)
    f.write(b"9\n")
p = reproduce(out)
_, err = p.communicate()
if p.returncode != 0:
    failures.append(f"repair run failed ({p.returncode}): {err.decode()[-2000:]}")
for record in records:
    failures += [f"after the repair: {x}" for x in compare_results.set_problems(record)]
diff2, _ = compare_results.compare(ref, out, 0.0, bitwise=True)
failures += [f"repaired vs reference: {x}" for x in diff2]
print(f"kill_test: {args.kills} kills (seed {args.seed}), {temporaries_seen} temporaries and "
      f"{interrupted_publishes} interrupted publishes seen after kills, rerun: {len(diff)} CSV "
      f"difference(s), repair of {os.path.basename(deleted)} and {os.path.basename(corrupted)}; "
      f"total {time.monotonic() - t0:.1f} s")
for x in failures:
    print("kill_test: FAIL:", x)
sys.exit(1 if failures else 0)
