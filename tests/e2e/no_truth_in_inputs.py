#!/usr/bin/env python3
"""Checks that no number of a simulated dataset's truth reaches what `calibrate rig` and `pano`
read: every non-integer number of TRUTH (truth/rig.yaml: the true poses and intrinsics) is
looked for, bit for bit, among the numbers of the INPUTS (every text file of the datasets
outside truth/ — dataset.yaml, sensor.yaml, data.csv — and the files the commands were given,
such as the estimated rig). Prints each collision and exits 1 if there is one.
Usage: no_truth_in_inputs.py TRUTH_RIG_YAML -- INPUT_DIR_OR_FILE..."""
import os, re, sys

NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")

def numbers(text):
    out = set()
    for m in NUMBER.finditer(text):
        s = m.group(0)
        if not any(c in s for c in ".eE"):
            continue  # integers: sizes, counts, timestamps
        v = float(s)
        if v != 0 and v != int(v):
            out.add(v)
    return out

def files(path):
    if os.path.isfile(path):
        yield path
        return
    for root, dirs, names in os.walk(path):
        dirs[:] = [d for d in dirs if d != "truth"]
        for n in names:
            if n.endswith((".yaml", ".csv", ".json", ".yml")):
                yield os.path.join(root, n)

truth = numbers(open(sys.argv[1]).read())
sep = sys.argv.index("--")
hits, read = [], 0
for p in sys.argv[sep + 1:]:
    for f in files(p):
        read += 1
        common = numbers(open(f, errors="replace").read()) & truth
        hits += [(f, v) for v in sorted(common)]
print(f"  {len(truth)} truth numbers looked for in {read} input files: {len(hits)} found")
for f, v in hits[:20]:
    print(f"  truth value {v!r} in {f}")
sys.exit(1 if hits else 0)
