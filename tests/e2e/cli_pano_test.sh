#!/usr/bin/env bash
# `simulate flight` writes a flight over the city as a dataset; `pano` replays it with a rig
# file: every frame as PNGs and an MP4, each option's path, and the image-based registration
# estimate checked against a known misregistration: a rig file whose SWIR principal point is
# off by 4 px moves the SWIR layer against the VIS one by 4 px x f_roi / f_swir (the local
# scale of its distortion near the image centre adds < 5 %), and the estimate's change must
# match within 3 of its own reported std (plus that 5 %). Then bad input: one line each.
source "$(dirname "$0")/cli_common.sh" "$@"
ds=$tmp/flight

"$bin" simulate flight --quick --seconds 1 --rate 5 --out "$ds" >"$tmp/sim.log" 2>&1 || { cat "$tmp/sim.log"; exit 1; }
check "simulate flight: the dataset's files" test -f "$ds/dataset.yaml" -a -f "$ds/truth/rig.yaml" -a -f "$ds/truth/flight.csv" \
  -a -f "$ds/flight/mav0/imu0/data.csv" -a -f "$ds/flight/mav0/lidar0/data.csv" -a -f "$ds/flight/mav0/cam2_lwir/sensor.yaml"
check "simulate flight: 5 frames per camera" test "$(ls "$ds/flight/mav0/cam0_vis/data" | wc -l)" -eq 5

"$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --frames all --size 512x384 --look 22,0 --out "$tmp/all" >"$tmp/all.log" 2>&1 || { cat "$tmp/all.log"; exit 1; }
check "pano --frames all: 5 numbered PNGs" test "$(ls "$tmp/all/frames" | grep -c '^00000[0-4].png$')" -eq 5
check "pano --frames all: an MP4" sh -c "head -c 12 '$tmp/all/roi.mp4' | grep -q ftyp"
check "pano --frames all: pano.json lists the frames with the lidar's revolution" python3 - "$tmp/all/pano.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
f = j["frames"]
ok = len(f) == 5 and j["video"] == "roi.mp4" and all(x["range_points"] > 1000 and x["lidar_scan_t_ns"] is not None for x in f)
ok &= all(x["cameras_missing"] == [] and x["fusion"] == "thermal-priority" for x in f)
sys.exit(0 if ok else 1)
PY
# The horizon the ROI is levelled by (the IMU through the attitude filter from the rest, and
# the rig's camera-IMU rotation) against the true attitude at each frame. As recorded: within
# the tilt the device's own errors give the uncalibrated accelerometer (turn-on bias over g,
# axis misalignment, scale error; truth/imu_device.json) plus the filter's 1 deg RMS bound on a
# weaving flight (tests/e2e/imu_stage_test.cc).
# With the accelerometer calibrated (the same device on a 6-position jig, `calibrate accel`,
# its diagonal model) the bias is gone from the bound: 3 of the calibration's bias std over g,
# the misalignment the diagonal model leaves, and the filter's 1 deg.
"$bin" simulate imu --preset mpu9150 --seed 2019 --profile jig6 --out "$tmp/jig" >/dev/null 2>&1 || exit 1
"$bin" calibrate accel --input "$tmp/jig/mav0/imu0/data.csv" --time-unit ns --mode positions --gravity 9.80665 --json "$tmp/acc.json" >/dev/null 2>&1 || exit 1
"$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --frames all --size 256x192 --imu-calibration "$tmp/acc.json" --out "$tmp/cal" >/dev/null 2>&1 || exit 1
check "pano: the horizon against the true attitude, raw and calibrated accelerometer" python3 - "$tmp/all/pano.json" "$tmp/cal/pano.json" "$ds/truth/flight.csv" "$ds/truth/imu_device.json" "$tmp/acc.json" <<'PY'
import json, math, os, sys
sys.path.insert(0, os.environ["E2E_DIR"])
from horizon import load_truth, horizon_err_deg, accel_misalignment
raw, cal = (json.load(open(p))["frames"] for p in sys.argv[1:3])
truth = load_truth(sys.argv[3])
dev, acc = json.load(open(sys.argv[4])), json.load(open(sys.argv[5]))
err = lambda f: horizon_err_deg(truth, f)
a, g = dev["accel"], dev["gravity"]
mis = accel_misalignment(dev)
b = math.sqrt(sum(v * v for v in a["turn_on_bias"]))
raw_bound = math.degrees(math.atan(b / g) + mis + max(abs(s) for s in a["scale_error"])) + 1.0
cal_bound = math.degrees(math.atan(3 * math.sqrt(sum(s * s for s in acc["bias_std"])) / g) + mis) + 1.0
ok = len(raw) == 5 and len(cal) == 5
for r, c in zip(raw, cal):
    print(f"  frame {r['t_ns']}: horizon error {err(r):.3f} deg raw (bound {raw_bound:.2f}), {err(c):.3f} deg calibrated (bound {cal_bound:.2f})")
    ok &= err(r) <= raw_bound and err(c) <= cal_bound and err(c) < err(r)
sys.exit(0 if ok else 1)
PY
expect_error "acc_bad.json: has no gravity" sh -c "python3 -c \"import json; j=json.load(open('$tmp/acc.json')); del j['gravity']; json.dump(j, open('$tmp/acc_bad.json', 'w'))\" && '$bin' pano --dataset '$ds' --rig '$ds/truth/rig.yaml' --imu-calibration '$tmp/acc_bad.json' --out '$tmp/e'"

# Each option reaches the replay: pano.json says what was done.
option() {  # option <python condition on j (pano.json) and f (its first frame)> <pano options...>
  local cond=$1; shift
  rm -rf "$tmp/opt"
  if "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --size 256x192 "$@" --out "$tmp/opt" >"$tmp/opt.log" 2>&1 &&
     python3 -c "import json,sys; j=json.load(open('$tmp/opt/pano.json')); f=j['frames'][0]; sys.exit(0 if ($cond) else 1)" &&
     test -s "$tmp/opt/$(python3 -c "import json; print(json.load(open('$tmp/opt/pano.json'))['frames'][0]['png'])")"; then
    echo "ok   pano $*"
  else
    echo "FAIL pano $*: $(cat "$tmp/opt.log")"; fail=1
  fi
}
option "f['range_points'] == 0 and j['range'] == 'none'" --range none
option "j['depth'] == 'paper' and f['range_points'] > 1000" --depth paper
option "f['fusion'] == 'alpha'" --fusion alpha
option "f['fusion'] == 'colormap'" --fusion colormap
option "j['blend'] == 'multiband' and f['fusion'] == 'thermal-priority'" --blend multiband
option "f['fusion'] == 'vis' and j['roi']['eye_m'] == [0, -2, -2] and j['roi']['fov_deg'] == [60, 45]" --fusion vis --eye 0,-2,-2 --fov 60x45
option "f['t_ns'] == $(sed -n 3p "$ds/flight/mav0/cam0_vis/data.csv" | cut -d, -f1)" --frame "$(sed -n 3p "$ds/flight/mav0/cam0_vis/data.csv" | cut -d, -f1)"

# A known misregistration: the SWIR principal point 4 px to the right in the rig file.
sed '/name: cam1_swir/,/T_rig_cam1_swir/ s/intrinsics: \[850, 850.60000000000002, 322.39999999999998,/intrinsics: [850, 850.60000000000002, 326.39999999999998,/' \
  "$ds/truth/rig.yaml" >"$tmp/off.yaml"
check "the perturbed rig differs" sh -c "! cmp -s '$ds/truth/rig.yaml' '$tmp/off.yaml'"
"$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --look 22,0 --out "$tmp/true" >/dev/null 2>&1 || exit 1
"$bin" pano --dataset "$ds" --rig "$tmp/off.yaml" --look 22,0 --out "$tmp/off" >/dev/null 2>&1 || exit 1
check "the estimate sees the SWIR layer move by 4 px x f_roi / f_swir" python3 - "$tmp/true/pano.json" "$tmp/off/pano.json" <<'PY'
import json, math, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
def pair(j):
    return next(p for p in j["frames"][0]["image_registration"] if p["a"] == "cam0_vis" and p["b"] == "cam1_swir")
pa, pb = pair(a), pair(b)
w, fov = a["roi"]["width"], a["roi"]["fov_deg"][0]
f_roi = w / (2 * math.tan(math.radians(fov) / 2))
expected = -4 * f_roi / 850  # the layer samples 4 px right of the truth: its content moves left
dx = pb["consistent_shift_px"][0] - pa["consistent_shift_px"][0]
dy = pb["consistent_shift_px"][1] - pa["consistent_shift_px"][1]
sx = math.hypot(pa["consistent_shift_std_px"][0], pb["consistent_shift_std_px"][0])
sy = math.hypot(pa["consistent_shift_std_px"][1], pb["consistent_shift_std_px"][1])
print(f"  shift change ({dx:.3f}, {dy:.3f}) px, expected ({expected:.3f}, 0), std ({sx:.3f}, {sy:.3f}), tiles {pa['tiles']}/{pb['tiles']}")
ok = pa["tiles"] >= 5 and pb["tiles"] >= 5
ok &= abs(dx - expected) <= 3 * sx + 0.05 * abs(expected) and abs(dy) <= 3 * sy + 0.05 * abs(expected)
sys.exit(0 if ok else 1)
PY

# The calibration monitor (core/pano/registration_monitor.h): with the true rig no pair warns
# over the flight; with the SWIR camera turned by 5 arcmin (beyond the 3 arcmin bound) the
# VIS-SWIR pair warns within 3 frames, naming the pair and the direction (its layer to the right).
python3 "$src/tests/e2e/rotate_cam.py" "$ds/truth/rig.yaml" "$tmp/rot.yaml" cam1_swir 5 || exit 1
"$bin" pano --dataset "$ds" --rig "$tmp/rot.yaml" --frames all --size 512x384 --look 22,0 --out "$tmp/rot" >"$tmp/rot.log" 2>&1 || { cat "$tmp/rot.log"; exit 1; }
check "the monitor: the true rig warns about no pair, the turned SWIR camera's pair within 3 frames" python3 - "$tmp/all/pano.json" "$tmp/rot/pano.json" "$tmp/rot.log" <<'PY'
import json, sys
true, rot = (json.load(open(p)) for p in sys.argv[1:3])
log = open(sys.argv[3]).read()
ok = true["registration_monitor"]["warnings"] == [] and all(w == [] or not any("calibration" in x for x in w) for w in (f["warnings"] for f in true["frames"]))
ws = rot["registration_monitor"]["warnings"]
print(f"  true rig: {len(true['registration_monitor']['warnings'])} warnings; turned: {[w['message'] for w in ws]}")
third = rot["frames"][2]["t_ns"]
ok &= len(ws) >= 1 and all("cam1_swir" in (w["a"], w["b"]) for w in ws)
ok &= any(w["a"] == "cam0_vis" and w["b"] == "cam1_swir" and w["t_ns"] <= third and w["right_arcmin"] > 3 for w in ws)
ok &= "panoptes: warning: pano: cam0_vis-cam1_swir" in log
sys.exit(0 if ok else 1)
PY

# The rangefinder in flight (fixed along its beam, 10 Hz): each frame's range points are its
# valid readings within --sync-ms (5) of the frame, as range0/data.csv lists them.
"$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --frames all --size 128x96 --range lrf --out "$tmp/lrf" >/dev/null 2>&1 || exit 1
check "pano --range lrf: each frame's points are the readings within 5 ms" python3 - "$tmp/lrf/pano.json" "$ds/flight/mav0/range0/data.csv" <<'PY'
import json, sys
frames = json.load(open(sys.argv[1]))["frames"]
rows = [l.split(",") for l in open(sys.argv[2]) if not l.startswith("#")]
valid = [int(r[0]) for r in rows if r[2].strip() == "ok"]
print(f"  {len(rows)} readings, {len(valid)} valid (the beam's street ahead is beyond the Disto's 60 m)")
want = [sum(abs(t - f["t_ns"]) <= 5_000_000 for t in valid) for f in frames]
sys.exit(0 if len(frames) == 5 and len(rows) >= 9 and [f["range_points"] for f in frames] == want else 1)
PY

# Bad input: one line naming what was wrong.
expect_error "--frame: 123 is not a frame of the reference camera" "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --frame 123 --out "$tmp/e"
expect_error "--frame: 'abc' is not a t_ns" "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --frame abc --out "$tmp/e"
expect_error "size 8x8 must be within 16..16384" "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --size 8x8 --out "$tmp/e"
expect_error "--look: 'left' is not AZ,EL" "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --look left --out "$tmp/e"
expect_error "has no sequence 'front'" "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --sequence front --out "$tmp/e"
expect_error "the IMU is not at rest in the first 3 s" "$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --rest-s 3 --out "$tmp/e"
awk '/^  - name: /{skip = ($3 == "lidar0")} !skip' "$ds/truth/rig.yaml" >"$tmp/nolidar.yaml"
expect_error "rig: has no lidar (--range lidar)" "$bin" pano --dataset "$ds" --rig "$tmp/nolidar.yaml" --out "$tmp/e"
cp -r "$ds" "$tmp/bad"
rm "$tmp/bad/flight/mav0/cam1_swir/data/$(sed -n 2p "$ds/flight/mav0/cam1_swir/data.csv" | cut -d, -f2)"
expect_error "cam1_swir/data.csv:2: file .* is missing" "$bin" pano --dataset "$tmp/bad" --rig "$ds/truth/rig.yaml" --out "$tmp/e"
# Frames that do not fit their camera: a one-line error naming the file, never an abort.
frame_of() { echo "$1/flight/mav0/$2/data/$(sed -n 2p "$1/flight/mav0/$2/data.csv" | cut -d, -f2 | tr -d '\r')"; }
png="$src/tests/e2e/write_png.py"
for case in "cam3_vis 1280 1024 1 8:must share channels and bit depth" "cam3_vis 1280 1024 3 16:must share channels and bit depth" \
            "cam2_lwir 640 512 3 8:must be single-channel" "cam1_swir 320 256 1 16:is 320x256 but camera cam1_swir is 640x512" \
            "cam0_vis 1280 1024 3 8 3000:cannot read or decode image" "cam2_lwir 640 512 4 8:must be single-channel"; do
  set -- ${case%%:*}
  rm -rf "$tmp/badf" && cp -r "$ds" "$tmp/badf"
  f=$(frame_of "$tmp/badf" "$1")
  python3 "$png" "$f" "$2" "$3" "$4" "$5" ${6:-}
  expect_error "$(basename "$f"): .*${case#*:}" "$bin" pano --dataset "$tmp/badf" --rig "$ds/truth/rig.yaml" --frames all --size 128x96 --out "$tmp/e"
done
exit $fail
