#!/usr/bin/env python3
"""Compares two campaigns' trials.jsonl: the same trials, the same keys and strings, every number
equal, within REL relative (default 1e-6) or within 1e-7 absolute (an estimate's error, a small
difference of large numbers, keeps the estimate's absolute difference). Prints how many lines are byte-identical and the
largest relative difference found, so a loss of bit-identity stays visible in the test log.
Usage: compare_trials.py A.jsonl B.jsonl [REL]"""
import json, sys

a_lines, b_lines = open(sys.argv[1]).read().splitlines(), open(sys.argv[2]).read().splitlines()
rel = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-6
abs_tol = 1e-7
worst = [0.0, ""]

def walk(x, y, path):
    if isinstance(x, dict):
        assert isinstance(y, dict) and x.keys() == y.keys(), path
        for k in x: walk(x[k], y[k], path + "." + k)
    elif isinstance(x, list):
        assert isinstance(y, list) and len(x) == len(y), path
        for i, (u, v) in enumerate(zip(x, y)): walk(u, v, "%s[%d]" % (path, i))
    elif isinstance(x, float) or isinstance(y, float):
        d = abs(x - y) / max(abs(x), abs(y), 1e-300)
        if d > worst[0]: worst[:] = [d, path]
        assert abs(x - y) <= rel * max(abs(x), abs(y)) or abs(x - y) <= abs_tol, (path, x, y)
    else:
        assert x == y, (path, x, y)

assert len(a_lines) == len(b_lines), (len(a_lines), len(b_lines))
for i, (la, lb) in enumerate(zip(a_lines, b_lines)):
    walk(json.loads(la), json.loads(lb), "trial %d" % i)
same = sum(la == lb for la, lb in zip(a_lines, b_lines))
print("%d/%d trials byte-identical; largest relative difference %.3g (%s)" % (same, len(a_lines), worst[0], worst[1] or "none"))
