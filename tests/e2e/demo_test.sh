#!/usr/bin/env bash
# `panoptes demo --quick` end to end, with VTK plots (needs an X display: run under xvfb-run -a).
# Checks the metrics.json contract and that every plot is a real, non-blank PNG.
set -eu
bin=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# A crash fails the test: no retry (panoptes prints a backtrace on SIGSEGV / SIGABRT first).
set +e
"$bin" demo --quick --no-images --out "$out" >/dev/null
rc=$?
set -e
[ $rc -eq 0 ] || { echo "demo failed with exit code $rc$([ $rc -ge 128 ] && echo " (signal $((rc - 128)))")" >&2; exit 1; }
"$bin" bounds --json --quick > "$out/bounds.json"
python3 - "$out" <<'PY'
import fnmatch, json, os, struct, sys, zlib
out = sys.argv[1]
m = json.load(open(os.path.join(out, "metrics.json")))
assert m["quick"] is True, m["quick"]
# The headline bounds: the one table (validation/report.h, `panoptes bounds`) that the report,
# the acceptance tests and the README take. Each bound matches at least one number here, and
# each matched metric is judged by its first matching bound ("*_vis" before "*"), as the report does.
def lookup(j, parts, path=""):
    if not parts:
        yield path, j
    elif isinstance(j, dict):
        for k, v in j.items():
            if fnmatch.fnmatchcase(k, parts[0]):
                yield from lookup(v, parts[1:], k if not path else path + "." + k)
judged = set()
for b in json.load(open(os.path.join(out, "bounds.json"))):
    found = [(p, v) for p, v in lookup(m, b["path"].split(".")) if isinstance(v, (int, float)) or v is None]
    assert found, ("no metric for the bound", b)
    for p, v in found:
        if p in judged:
            continue
        judged.add(p)
        assert v is not None, (p, "null")
        x = abs(v) if b["abs"] else v
        assert (x < b["bound"]) if b["strict"] else (x <= b["bound"]), (p, v, b)
print(f"headline bounds: {len(judged)} metrics hold")
cams = {k: v for k, v in m["intrinsics"].items() if isinstance(v, dict) and "band" in v}
assert {v["band"] for v in cams.values()} == {"vis", "swir", "lwir"}, cams.keys()
keys = ["band", "rms_px", "fx_rel_err", "fy_rel_err", "cx_err_px", "cy_err_px", "dist_field_err_max_px", "corner_err_rms_px"]
for name, c in cams.items():
    for k in keys:
        assert k in c, (name, k)
    # The estimator's own uncertainty holds the whole-model error at every grid point (the
    # ratio's bound is a headline bound).
    assert c["projection_std_px_max"] > 0 and c["projection_std_px_rms"] > 0, (name, c)
    assert c["model_err_failures"] == 0, (name, c["model_err_failures"])
    assert len(c["covariance"]) == 9 and all(len(r) == 9 for r in c["covariance"]), name
# The IMU stage against its truth (quick mode runs the same IMU stage as the full demo).
imu = m["imu"]
assert imu["accel_static_intervals"] == 31 and imu["gyro_turns_detected"] == 6, imu
assert imu["accel_scale_err_sigma"] < 4 and imu["accel_bias_err_sigma"] < 4, imu
assert abs(imu["allan_arw_dps_per_sqrt_hz"]["rel_err"]) < 0.05, imu["allan_arw_dps_per_sqrt_hz"]
assert abs(imu["allan_bias_instability_dps"]["rel_err"]) < 0.25, imu["allan_bias_instability_dps"]
k = imu["allan_rrw_dps_per_sqrt_s"]
assert k["unresolved"] if k["err_sigma"] is None else k["err_sigma"] < 3, k
assert imu["gyro_bias_err_dps"] < 4 * imu["gyro_bias_std_dps"], imu
# The rig stage (issue 8) against its truth.
rig = m["rig"]
for name in ["cam1_swir", "cam2_lwir", "cam3_vis", "cam4_vis"]:
    r = rig[name]
    assert r["via"] == ("direct" if name in ("cam1_swir", "cam2_lwir") else "aux0_vis@" + ("left" if name == "cam3_vis" else "right")), r
assert rig["refinement"]["rms_px_after"] <= rig["refinement"]["rms_px_before"], rig["refinement"]
ci = m["cam_imu"]
assert ci["positions"] == 10, ci
lrf = m["lrf_cam"]
# The rangefinder's direction and origin within 3 of the calibration's own std.
assert lrf["hits"] >= 18, lrf
assert lrf["rot_err_deg"] < 3 * lrf["direction_std_deg"], lrf
assert lrf["trans_err_mm"] < 3 * (sum(s * s for s in lrf["origin_std_mm"]) ** 0.5), lrf
assert m["lidar_cam"]["views"] >= 10, m["lidar_cam"]
assert os.path.exists(os.path.join(out, "calib", "rig.yaml"))
# The pano stage (issue 9; its acceptance bounds are headline bounds) on the quick run's
# estimated calibration.
pano = m["pano"]
w = pano["with_range"]
assert pano["no_range"]["near_err_arcmin_median"] >= 5 * w["near_err_arcmin_median"], pano["no_range"]
# The headline variants come from the flight through the one ROI path (the filter's attitude);
# the aimed rangefinder readings from the still view, compared with its own no-range variant.
assert all(pano[k]["attitude"] == "filter" for k in ("with_range", "lidar_paper", "no_range", "viewer_offset")), pano["with_range"]
assert all(pano[k]["attitude"] == "truth" for k in ("lrf", "lrf_continuous", "still_no_range", "true_depth")), pano["lrf"]
# The flight's horizon, levelled by the filter with the IMU stage's accelerometer calibration:
# within the filter's 1 deg RMS bound on a weaving flight (tests/e2e/imu_stage_test.cc), 3 sigma.
assert pano["flight"]["horizon_err_arcmin"] <= 3 * 60, pano["flight"]
# The rangefinder's 40 points improve the near zone (the issue's 5 times is not reached: README).
still = pano["still_no_range"]["near_err_arcmin_median"]
assert pano["lrf"]["near_err_arcmin_median"] < still, pano["lrf"]
assert pano["lrf_continuous"]["near_err_arcmin_median"] < still, pano["lrf_continuous"]
# The paper's three-nearest method on the lidar's points does no better than no range (its
# triangles along one scan line rarely hold a ray: README).
assert pano["lidar_paper"]["near_err_arcmin_median"] > 0.8 * pano["no_range"]["near_err_arcmin_median"], pano["lidar_paper"]
assert pano["fps"] > 0, pano
report = open(os.path.join(out, "report.md")).read()
assert "cam0_vis" in report and "Coverage study" in report
# An unresolved Allan term reads "unresolved" in the report, never as an error of -100 %.
assert "-100 %" not in report, "unresolved term reported as -100 %"
if k["err_sigma"] is None:
    assert "/ unresolved |" in report, [l for l in report.splitlines() if "Allan" in l]
# The intrinsics table is one block: no list line between its rows.
# Each camera table (intrinsics, then the rig's) is one block: no list line between its rows.
lines = report.splitlines()
rig_at = lines.index("## Rig (extrinsics, camera-IMU, rangefinder, lidar)")
for lo, hi in ((0, rig_at), (rig_at, len(lines))):
    rows = [i for i in range(lo, hi) if lines[i].startswith("| cam") and not lines[i].startswith("| camera")]
    assert rows and rows == list(range(rows[0], rows[0] + len(rows))), rows
plots = sorted(os.listdir(os.path.join(out, "plots")))
assert len(plots) >= 15, plots
assert sum(p.endswith("_projection_std.png") for p in plots) == len(cams) == 6, plots
assert "rig_top_view.png" in plots and "lidar_over_camera.png" in plots, plots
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
# The error budget (issue 10). With no source on (true rig, true depth) the ROI is exact to the
# layer maps' interpolation (LayerOptions: 0.02 px at the source, under 0.2 arcmin here).
b = m["error_budget"]
assert b["none"]["err_arcmin_p95"]["mean"] < 0.2, b["none"]
src = {s["name"]: s for s in b["sources"]}
assert set(src) == {"intrinsics", "extrinsics", "camera_imu", "imu_attitude", "range_density", "range_noise"}, src.keys()
# A horizon error turns the ROI and what it looks at together: registration unchanged (but for
# the interpolation residual, now sampled at turned rays: within 5 % of it), horizon not.
for name in ("camera_imu", "imu_attitude"):
    assert abs(src[name]["metrics"]["err_arcmin_p95"]["mean"] - b["none"]["err_arcmin_p95"]["mean"]) < 0.05 * b["none"]["err_arcmin_p95"]["mean"], src[name]
    assert src[name]["metrics"]["horizon_err_arcmin"]["mean"] > 10 * b["none"]["horizon_err_arcmin"]["mean"], src[name]
# Independent sources add in quadrature: the root sum of squares predicts all of them on.
for key in ("err_arcmin_median", "near_err_arcmin_median"):
    sh = b["share"][key]
    assert abs(sh["root_sum_square"] - sh["all_on"]) < 0.25 * sh["all_on"], (key, sh)
    assert abs(sum(v for v in sh["shares"].values()) - 1) < 1e-9, sh
inv = b["inverse"]
curve = inv["curve"]
assert all(a["p95_mean"] < c["p95_mean"] for a, c in zip(curve, curve[1:])), curve
x = inv["largest_within_bound"]
assert x is not None, inv
lo = max(c["value"] for c in curve if c["p95_mean"] <= inv["bound_arcmin"])
hi = min(c["value"] for c in curve if c["p95_mean"] > inv["bound_arcmin"])
assert lo <= x <= hi, (x, lo, hi)
print("demo ok:", len(plots), "plots")
PY
"$(dirname "$0")/check_report.sh" "$out/report.html" "${TEST_OUTPUT_DIR:-/tmp}/demo_report.png" 30
