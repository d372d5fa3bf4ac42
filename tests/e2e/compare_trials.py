#!/usr/bin/env python3
"""Compares two campaigns' trials.jsonl byte for byte (the issue's bit-identity). On a difference
it names the first trial and key that differ and both values, so a failure says where to look.
Usage: compare_trials.py A.jsonl B.jsonl"""
import json, sys

a_lines, b_lines = open(sys.argv[1]).read().splitlines(), open(sys.argv[2]).read().splitlines()

def first_difference(x, y, path):
    if isinstance(x, dict) and isinstance(y, dict):
        if x.keys() != y.keys(): return path + ": keys " + str(sorted(set(x) ^ set(y)))
        for k in x:
            d = first_difference(x[k], y[k], path + "." + k)
            if d: return d
    elif isinstance(x, list) and isinstance(y, list):
        if len(x) != len(y): return "%s: %d vs %d items" % (path, len(x), len(y))
        for i, (u, v) in enumerate(zip(x, y)):
            d = first_difference(u, v, "%s[%d]" % (path, i))
            if d: return d
    elif x != y or type(x) != type(y):
        return "%s: %r vs %r" % (path, x, y)
    return None

if len(a_lines) != len(b_lines):
    sys.exit("%d vs %d trials" % (len(a_lines), len(b_lines)))
for i, (la, lb) in enumerate(zip(a_lines, b_lines)):
    if la != lb:
        sys.exit("not byte-identical: trial line %d: %s" % (i, first_difference(json.loads(la), json.loads(lb), "trial") or "formatting"))
print("%d/%d trials byte-identical" % (len(a_lines), len(a_lines)))
