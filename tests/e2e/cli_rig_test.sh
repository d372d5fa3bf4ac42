#!/usr/bin/env bash
# The rig-side commands (calibrate, allan) on real-like input; runs in both build configurations
# (with and without the simulator). Usage: cli_rig_test.sh <panoptes binary> <source dir>
# shellcheck source=cli_common.sh
source "$(dirname "$0")/cli_common.sh" "$@"

# An accelerometer in raw ADC counts: zero-g offset ~33000 counts, ~4000 counts/g, 36 static
# positions over the sphere joined by 1 s turns, 100 Hz, 3 counts of noise; 3 s static first.
python3 - "$tmp/counts.txt" "$tmp/truth.json" <<'PY'
import json, math, random, sys
random.seed(7)
bias = [33012.0, 32871.0, 33240.0]
scale = [4012.0, 3987.0, 4021.0]
def unit(v):
    n = math.sqrt(sum(x * x for x in v)); return [x / n for x in v]
dirs = [unit([random.gauss(0, 1) for _ in range(3)]) for _ in range(36)]
rows, t, dt = [], 0.0, 0.01
def emit(g):
    global t
    rows.append("%.4f %.2f %.2f %.2f" % (t, *[bias[i] + scale[i] * g[i] + random.gauss(0, 3.0) for i in range(3)])); t += dt
for k, d in enumerate(dirs):
    for _ in range(300 if k else 500): emit(d)
    if k + 1 < len(dirs):
        e = dirs[k + 1]
        for s in range(100):
            a = (s + 1) / 101.0
            emit(unit([(1 - a) * d[i] + a * e[i] + 0.3 * math.sin(math.pi * a) * (i - 1) for i in range(3)]))
open(sys.argv[1], "w").write("\n".join(rows) + "\n")
json.dump({"bias": bias, "scale": scale, "positions": len(dirs)}, open(sys.argv[2], "w"))
PY
"$bin" calibrate accel --input "$tmp/counts.txt" --json "$tmp/counts.json" >"$tmp/out" 2>&1
check "calibrate accel on raw ADC counts (offset 33000): exits 0" test $? -eq 0
check "calibrate accel on raw counts: 36 positions, bias and scale within 5 sd of the truth" python3 - "$tmp/counts.json" "$tmp/truth.json" <<'PY'
import json, sys
j, t = (json.load(open(p)) for p in sys.argv[1:3])
assert len(j["static_intervals"]) == t["positions"], len(j["static_intervals"])
for i in range(3):
    assert abs(j["bias"][i] - t["bias"][i]) < 5 * j["bias_std"][i], (i, j["bias"][i], t["bias"][i], j["bias_std"][i])
    assert abs(j["scale"][i] - t["scale"][i]) < 5 * j["scale_std"][i], (i, j["scale"][i], t["scale"][i], j["scale_std"][i])
PY

# Allan deviation: NBS14 published ADEV (NIST SP 1065), 1e-4 relative.
"$bin" allan --input "$src/tests/data/allan-nbs14/nbs14_1000point_freq.txt" --rate 1 --stat adev --taus decade \
    --json "$tmp/allan.json" >/dev/null 2>&1
check "allan NBS14 ADEV" python3 - "$tmp/allan.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for tau, want in [(1, 2.922319e-01), (10, 9.965736e-02), (100, 3.897804e-02)]:
    got = j["dev"][j["tau"].index(tau)]
    assert abs(got - want) < 1e-4 * want, (tau, got, want)
PY
# Kalibr camchain -> rig file -> camchain: every number back to 1e-9.
cp "$src/tests/data/kalibr/camchain-imucam.yaml" "$tmp/camchain.yaml"
"$bin" rig from-kalibr --camchain "$tmp/camchain.yaml" --out "$tmp/rig.yaml" >/dev/null 2>&1
"$bin" rig to-kalibr --rig "$tmp/rig.yaml" --out "$tmp/camchain2.yaml" >/dev/null 2>&1
check "rig from-kalibr / to-kalibr round trip (cam0 intrinsics, T_cn_cnm1, timeshift)" python3 - "$tmp/camchain.yaml" "$tmp/camchain2.yaml" <<'PY'
import re, sys
def nums(path, key, cam):
    text = open(path).read()
    block = text.split(cam + ":")[1].split("cam1:")[0] if cam == "cam0" else text.split(cam + ":")[1]
    m = re.search(key + r":\s*((?:\s*-\s*\[[^\]]*\])+|\[[^\]]*\]|[-0-9.e]+)", block)
    return [float(x) for x in re.findall(r"-?[0-9][0-9.e+-]*", m.group(1))]
a, b = sys.argv[1:3]
for cam, key in [("cam0", "intrinsics"), ("cam0", "distortion_coeffs"), ("cam0", "T_cam_imu"), ("cam1", "T_cn_cnm1"), ("cam1", "T_cam_imu"), ("cam0", "timeshift_cam_imu")]:
    x, y = nums(a, key, cam), nums(b, key, cam)
    assert len(x) == len(y) and all(abs(p - q) < 1e-9 for p, q in zip(x, y)), (cam, key, x, y)
PY
python3 - "$tmp/rig.yaml" "$tmp/rig_k3.yaml" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
open(sys.argv[2], "w").write(re.sub(r"(distortion: \[[^\]]*), [^,\]]+\]", r"\1, -0.02]", text, count=1))
PY
expect_error "k3" "$bin" rig to-kalibr --rig "$tmp/rig_k3.yaml" --out "$tmp/x.yaml"
expect_error "not a Kalibr camchain" "$bin" rig from-kalibr --camchain "$tmp/rig.yaml" --out "$tmp/x.yaml"
"$bin" --help >"$tmp/help" 2>&1
check "help lists the rig-side commands" grep -q "calibrate" "$tmp/help"
expect_error "subcommand" "$bin" no-such-command
exit $fail
