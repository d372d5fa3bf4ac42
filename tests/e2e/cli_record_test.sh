#!/usr/bin/env bash
# `panoptes record` end to end on the in-process MPU-9150 register emulator (devices.yaml
# `bus: emulated`, fed from an IMU record): what it records is the record's motion, on the
# host's clock at the recorded rate; two sequences into one dataset; SIGTERM ends it cleanly;
# SIGKILL leaves a dataset that reads back; a file-size limit is one error with what was
# written before it readable; bad devices.yaml, a sequence twice, a device of the wrong kind
# are one error each. Runs in both builds. Usage: cli_record_test.sh <panoptes binary> <source dir>
# shellcheck source=cli_common.sh
source "$(dirname "$0")/cli_common.sh" "$@"

cat >"$tmp/rig.yaml" <<'YAML'
format_version: 1
sensors:
  - name: cam0
    kind: camera
    band: vis
    role: reference
    image_width: 64
    image_height: 48
    intrinsics: [60, 60, 32, 24]
    distortion: [0, 0, 0, 0, 0]
    T_rig_cam0: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
  - name: imu0
    kind: imu
    T_rig_imu0: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    time_offset_ns: 2000000
YAML
# 300 s of a slow yaw (0.2 rad/s about z) with gravity on +z, 200 Hz, from t = 1 s: every
# recording below falls within it, under a sanitizer too (this script takes 20 s, 36 s with
# ASan: with 20 s of record the last recording found the chip taking no samples).
python3 - "$tmp/imu.csv" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    f.write("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n")
    for k in range(60000):
        f.write("%d,0.01,-0.02,0.2,0.3,-0.1,9.81\n" % (1_000_000_000 + k * 5_000_000))
PY
now_ns=$(date +%s%N)
offset=$((now_ns - 1000000000))  # realtime = record time + offset: the record starts now
cat >"$tmp/devices.yaml" <<YAML
format_version: 1
devices:
  imu0: {driver: mpu9150, bus: emulated, emulated_imu_csv: $tmp/imu.csv, emulated_offset_ns: $offset, sample_rate_hz: 200}
YAML
out="$tmp/rec"
"$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$out" --sequence still --kind accel --duration 2 \
  >"$tmp/rec.out" 2>"$tmp/rec.err"
check "record exits 0" test $? -eq 0
check "a progress line per second" grep -q '^imu0: .* Hz, [0-9]* recorded' "$tmp/rec.err"
check "dataset check reads it" "$bin" dataset check "$out"
python3 - "$out/still/mav0/imu0/data.csv" "$out/still/mav0/imu0/sensor.yaml" "$now_ns" >"$tmp/imu_check" <<'PY'
import sys
rows = [l.split(",") for l in open(sys.argv[1]) if not l.startswith("#")]
t = [int(r[0]) for r in rows]
now = int(sys.argv[3])
gz = sorted(float(r[3]) for r in rows); az = sorted(float(r[6]) for r in rows)
# The record's motion within 2 LSB (500 dps: 2.7e-4 rad/s; 4 g: 1.2e-3 m/s^2), 200 Hz on the
# host clock plus the rig file's 2 ms, starting within a second of now.
ok = len(t) >= 300 and all(b > a for a, b in zip(t, t[1:]))
ok = ok and abs(gz[len(gz) // 2] - 0.2) < 5.4e-4 and abs(az[len(az) // 2] - 9.81) < 2.4e-3
rate = (len(t) - 1) * 1e9 / (t[-1] - t[0])
ok = ok and abs(rate - 200) < 2 and 0 < t[0] - now < 2_000_000_000
rate_yaml = [float(l.split(":")[1]) for l in open(sys.argv[2]) if l.startswith("rate_hz")]
ok = ok and rate_yaml and abs(rate_yaml[0] - rate) < 0.5
print("ok" if ok else "bad: n=%d rate=%.2f gz=%.5f az=%.4f t0-now=%d" % (len(t), rate, gz[len(gz) // 2], az[len(az) // 2], t[0] - now))
PY
check "samples: the record's motion, 200 Hz, host clock ($(cat "$tmp/imu_check"))" grep -qx ok "$tmp/imu_check"

"$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$out" --sequence turn --kind accel --duration 1 >/dev/null 2>&1
check "a second sequence into the same dataset" sh -c "'$bin' dataset check '$out' | grep -q 'turn/imu0'"
expect_error "added twice" "$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$out" --sequence turn --duration 1

# SIGTERM: a clean end with the summary; SIGKILL: whatever was flushed reads back. Each signal
# once the recording has begun (its first rows written; at most 10 s on a loaded host).
started() { for _ in $(seq 100); do [ -s "$1" ] && [ "$(grep -vc '^#' "$1")" -gt 0 ] && return 0; sleep 0.1; done; return 1; }
"$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$tmp/term" --sequence s --kind accel >"$tmp/term.out" 2>&1 &
pid=$!
started "$tmp/term/s/mav0/imu0/data.csv"
sleep 0.5
kill -TERM $pid
wait $pid
check "SIGTERM ends it cleanly" test $? -eq 0
check "SIGTERM: the summary printed" grep -q 'sequence s recorded' "$tmp/term.out"
"$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$tmp/killed" --sequence s --kind accel >/dev/null 2>&1 &
pid=$!
started "$tmp/killed/s/mav0/imu0/data.csv"
sleep 2
kill -KILL $pid
wait $pid 2>/dev/null
check "SIGKILL: the dataset reads back" "$bin" dataset check "$tmp/killed"
# 2 s at 200 Hz after the first batch less the unflushed rows (a batch is written within
# 0.25 s + 0.5 s): at least 1 s of samples, with margin.
check "SIGKILL: samples up to the last batch" sh -c "[ \$(grep -vc '^#' '$tmp/killed/s/mav0/imu0/data.csv') -ge 200 ]"

# A full disk (a file-size limit): one error naming the file; everything before it reads back.
(ulimit -f 64; "$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$tmp/full" --sequence s --kind accel --duration 6 \
  >"$tmp/full.out" 2>"$tmp/full.err")
check "full disk: exit 2" test $? -eq 2
check "full disk: one error naming the file" sh -c "grep -c '^panoptes: error: .*data.csv.*File too large' '$tmp/full.err' | grep -qx 1"
check "full disk: what was written reads back" "$bin" dataset check "$tmp/full"

# Bad input.
printf 'format_version: 1\ndevices:\n  imu0: {driver: mpu9150, bus: emulated}\n' >"$tmp/bad.yaml"
expect_error "emulated_imu_csv" "$bin" record --devices "$tmp/bad.yaml" --rig "$tmp/rig.yaml" --out "$tmp/bad" --sequence s --duration 1
printf 'format_version: 1\ndevices:\n  cam0: {driver: mpu9150, bus: /dev/i2c-9}\n' >"$tmp/kind.yaml"
expect_error "cam0" "$bin" record --devices "$tmp/kind.yaml" --rig "$tmp/rig.yaml" --out "$tmp/bad" --sequence s --duration 1
printf 'format_version: 1\ndevices:\n  imu0: {driver: mpu9150, bus: /dev/i2c-9}\n' >"$tmp/nobus.yaml"
expect_error "/dev/i2c-9" "$bin" record --devices "$tmp/nobus.yaml" --rig "$tmp/rig.yaml" --out "$tmp/bad" --sequence s --duration 1
expect_error "--kind" "$bin" record --devices "$tmp/devices.yaml" --rig "$tmp/rig.yaml" --out "$tmp/bad2" --sequence s --kind walk --duration 1
exit $fail
