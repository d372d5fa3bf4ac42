#!/usr/bin/env bash
# `panoptes demo --quick` end to end, with VTK plots (needs an X display: run under xvfb-run -a).
# Checks the metrics.json contract and that every plot is a real, non-blank PNG.
set -eu
bin=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$bin" demo --quick --no-images --out "$out" >/dev/null
python3 - "$out" <<'PY'
import json, os, struct, sys, zlib
out = sys.argv[1]
m = json.load(open(os.path.join(out, "metrics.json")))
cams = {k: v for k, v in m["intrinsics"].items() if isinstance(v, dict) and "band" in v}
assert {v["band"] for v in cams.values()} == {"vis", "swir", "lwir"}, cams.keys()
keys = ["band", "rms_px", "fx_rel_err", "fy_rel_err", "cx_err_px", "cy_err_px", "dist_field_err_max_px", "corner_err_rms_px"]
for name, c in cams.items():
    for k in keys:
        assert k in c, (name, k)
    # Quick mode (9 views): the calibration still lands near the truth.
    assert abs(c["fx_rel_err"]) < 3e-3 and c["corner_err_rms_px"] < 0.15, (name, c)
report = open(os.path.join(out, "report.md")).read()
assert "cam0_vis" in report and "Coverage study" in report
plots = sorted(os.listdir(os.path.join(out, "plots")))
assert len(plots) >= 12, plots
for p in plots:
    data = open(os.path.join(out, "plots", p), "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", p
    w, h = struct.unpack(">II", data[16:24])
    assert w >= 600 and h >= 500, (p, w, h)
    # Non-blank: the decompressed pixels are not all one value.
    idat = b"".join(data[i + 8:i + 8 + struct.unpack(">I", data[i:i + 4])[0]]
                    for i in range(8, len(data)) if data[i + 4:i + 8] == b"IDAT")
    raw = zlib.decompress(idat)
    assert len(set(raw[1:4000])) > 3 or len(set(raw)) > 3, p
print("demo ok:", len(plots), "plots")
PY
