#!/usr/bin/env bash
# Real-rig mode end to end with no hardware (issue 19's acceptance): `simulate rig --quick`, then
# every sequence served by `emulate` as live devices on their real protocols and recorded by
# `record` through the drivers, then `calibrate rig` on the recording against `calibrate rig` on
# the simulated dataset itself: every estimate within the estimator's own std; every recorded
# frame bit-identical to a source frame, stamped within 1 ms of that frame's time through the
# emulator's time map, and every source frame recorded or its loss counted. Usage: rig_chain_test.sh <panoptes binary> <source dir>
# shellcheck source=cli_common.sh
source "$(dirname "$0")/cli_common.sh" "$@"
ds="$tmp/sim" rec="$tmp/rec"
"$bin" simulate rig --quick --out "$ds" >"$tmp/sim.log" 2>&1 || { cat "$tmp/sim.log"; exit 1; }
# The rig file record needs: the sensors' names, kinds, roles (no calibration: identity poses),
# the auxiliary camera of dataset.yaml too.
python3 - "$ds/truth/rig.yaml" "$tmp/rig.yaml" "$ds" <<'PY'
import glob, re, sys
out, w, h = [], 0, 0
for l in open(sys.argv[1]).read().split("\n"):
    key = l.strip().split(":")[0]
    if key == "image_width": w = int(l.split(":")[1])
    if key == "image_height": h = int(l.split(":")[1])
    if key.startswith("T_rig_"): l = re.sub(r"\[.*\]", "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]", l)
    if key == "intrinsics": l = re.sub(r"\[.*\]", "[1000, 1000, %g, %g]" % (w / 2, h / 2), l)
    if key == "distortion": l = re.sub(r"\[.*\]", "[0, 0, 0, 0, 0]", l)
    if key == "beam_origin_m": l = re.sub(r"\[.*\]", "[0, 0, 0]", l)
    if key == "beam_direction": l = re.sub(r"\[.*\]", "[0, 0, 1]", l)
    out.append(l)
aux = re.search(r"^auxiliary: (\w+)", open(sys.argv[3] + "/dataset.yaml").read(), re.M).group(1)
info = open(glob.glob(sys.argv[3] + "/*/mav0/" + aux + "/sensor.yaml")[0]).read()
res = re.search(r"resolution: \[(\d+), (\d+)\]", info)
w, h = (int(res.group(1)), int(res.group(2))) if res else (1280, 1024)
band = re.search(r"band: (\w+)", info).group(1)
out = [l for l in out if l.strip()] + ["  - name: %s" % aux, "    kind: camera", "    band: %s" % band, "    role: auxiliary",
       "    image_width: %d" % w, "    image_height: %d" % h, "    intrinsics: [1000, 1000, %g, %g]" % (w / 2, h / 2),
       "    distortion: [0, 0, 0, 0, 0]", "    T_rig_%s: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]" % aux, ""]
open(sys.argv[2], "w").write("\n".join(out))
PY
board=$(python3 -c "
import re,sys; t=open('$ds/dataset.yaml').read(); m=re.search(r'cols: (\d+), rows: (\d+), square_m: ([0-9.e-]+)', t); print(m.group(1)+'x'+m.group(2), m.group(3))")
python3 -c "
import re; t=open('$ds/dataset.yaml').read()
for m in re.finditer(r'\{name: (\w+), kind: (\w+)(?:, placement: (\w+))?\}', t): print(m.group(1), m.group(2), m.group(3) or '')" >"$tmp/sequences"
check "the simulated dataset lists its sequences" test -s "$tmp/sequences"
while read -r seq kind placement; do
  args=(--devices "$tmp/dev_$seq.yaml" --rig "$tmp/rig.yaml" --out "$rec" --sequence "$seq" --kind "$kind" --board "${board% *}" --square "${board#* }")
  [ -n "$placement" ] && args+=(--placement "$placement")
  "$bin" emulate --dataset "$ds" --sequence "$seq" --devices-out "$tmp/dev_$seq.yaml" -- sh -c \
    "echo \$PANOPTES_EMULATE_OFFSET_NS > '$tmp/offset_$seq' && exec '$bin' record --duration \$PANOPTES_EMULATE_SECONDS_LEFT $(printf "'%s' " "${args[@]}")" \
    >"$tmp/rec_$seq.log" 2>&1
  rc=$?
  check "emulate -> record: $seq" test $rc -eq 0
  [ $rc -eq 0 ] || tail -5 "$tmp/rec_$seq.log"
  # The board attitudes of a camera_imu sequence are the operator's, not a device's: copied,
  # on the recording's clock.
  if [ -d "$ds/$seq/mav0/target0" ]; then
    mkdir -p "$rec/$seq/mav0/target0"
    cp "$ds/$seq/mav0/target0/sensor.yaml" "$rec/$seq/mav0/target0/"
    awk -F, -v off="$(cat "$tmp/offset_$seq")" 'BEGIN{OFS=","} /^#/{print; next} {$1 = sprintf("%.0f", $1 + off); $2 = sprintf("%.0f", $2 + off); print}' \
      "$ds/$seq/mav0/target0/data.csv" >"$rec/$seq/mav0/target0/data.csv"
  fi
done <"$tmp/sequences"
check "dataset check reads the recording" "$bin" dataset check "$rec"

# Frames: each recorded one is a source frame of its camera bit for bit (or blank, before and
# after the sequence), stamped within 1 ms of that frame's time plus the time map's offset; and
# every source frame is recorded, or its loss counted: by the driver (an incomplete or lost
# GigE Vision frame: packets a busy host did not read in time), by the recorder (its writer
# behind) or by the emulator (a tick its timer missed). No loss goes uncounted.
python3 - "$ds" "$rec" "$tmp" <<'PY' >"$tmp/frames_check"
import glob, hashlib, os, re, sys
ds, rec, tmp = sys.argv[1:4]
def rows(p): return [l.strip().split(",") for l in open(p) if not l.startswith("#")]
bad, compared, blank, unaccounted, counted = [], 0, 0, [], 0
sources = 0
for src in sorted(glob.glob(ds + "/*/mav0/*/data.csv")):
    seq, sensor = src.split("/")[-4], src.split("/")[-2]
    if not os.path.isdir(os.path.dirname(src) + "/data") or sensor.startswith("lidar"): continue
    csv = rec + "/%s/mav0/%s/data.csv" % (seq, sensor)
    off = int(open(tmp + "/offset_" + seq).read())
    want = {}
    for r in rows(src): want.setdefault(hashlib.md5(open(os.path.dirname(src) + "/data/" + r[1], "rb").read()).hexdigest(), []).append(int(r[0]))
    n_src = sum(len(v) for v in want.values())
    sources += n_src
    seen = 0
    for r in (rows(csv) if os.path.exists(csv) else []):
        h = hashlib.md5(open(os.path.dirname(csv) + "/data/" + r[1], "rb").read()).hexdigest()
        if h not in want: blank += 1; continue
        compared += 1
        seen += 1
        t = int(r[0]) - off
        if min(abs(t - s) for s in want[h]) > 1_000_000: bad.append("%s/%s %s: %d ns from its source frame" % (seq, sensor, r[1], min(abs(t - s) for s in want[h])))
    log = open(tmp + "/rec_%s.log" % seq).read()
    m = re.search(r"^%s: \d+ recorded, .*writer behind (\d+)\).*?; \d+ frames, (\d+) incomplete, (\d+) lost" % re.escape(sensor), log, re.M)
    k = re.search(r"^%s: (\d+) source frames never shown" % re.escape(sensor), log, re.M)
    losses = (sum(int(g) for g in m.groups()) if m else 0) + (int(k.group(1)) if k else 0)
    missing = n_src - seen
    counted += min(missing, losses)
    if missing > losses: unaccounted.append("%s/%s: %d source frames missing, %d losses counted" % (seq, sensor, missing, losses))
print("compared %d of %d source frames (%d missing, each a counted loss), %d others (blank), %d bad, %d unaccounted"
      % (compared, sources, counted, blank, len(bad), len(unaccounted)))
for b in (bad + unaccounted)[:5]: print(b)
PY
cat "$tmp/frames_check"
check "every source frame recorded bit for bit, on time (or its loss counted)" grep -q " 0 bad, 0 unaccounted$" "$tmp/frames_check"
rows() { grep -vc '^#' "$1"; }
check "every lidar revolution and range reading recorded" test "$(rows "$rec/lidar/mav0/lidar0/data.csv")" -eq "$(rows "$ds/lidar/mav0/lidar0/data.csv")" \
  -a "$(rows "$rec/lrf/mav0/range0/data.csv")" -eq "$(rows "$ds/lrf/mav0/range0/data.csv")"

"$bin" calibrate rig --dataset "$ds" --out "$tmp/rig_sim.yaml" --json "$tmp/sim.json" >"$tmp/cal_sim.log" 2>&1 || { tail "$tmp/cal_sim.log"; exit 1; }
"$bin" calibrate rig --dataset "$rec" --out "$tmp/rig_rec.yaml" --json "$tmp/rec.json" >"$tmp/cal_rec.log" 2>&1
check "calibrate rig reads the recording" test $? -eq 0
tail -3 "$tmp/cal_rec.log"
"$bin" rig compare --rig "$tmp/rig_rec.yaml" --reference "$tmp/rig_sim.yaml" --json "$tmp/cmp.json" >"$tmp/cmp.log" 2>&1
check "rig compare" test $? -eq 0
check "the recording's calibration is the simulated dataset's, within the estimator's std" python3 "$E2E_DIR/rig_within.py" "$tmp/sim.json" "$tmp/cmp.json" 1
# SIGKILL of the recorder mid-sequence: the dataset still reads, and calibrate rig reads it.
killed="$tmp/killed"
cp -r "$rec" "$killed"
rm -rf "$killed/lidar"
python3 - "$killed/dataset.yaml" <<'PY'
import sys
lines = [l for l in open(sys.argv[1]) if "{name: lidar," not in l]
open(sys.argv[1], "w").write("".join(lines))
PY
"$bin" emulate --dataset "$ds" --sequence lidar --devices-out "$tmp/dev_killed.yaml" -- sh -c \
  "'$bin' record --devices '$tmp/dev_killed.yaml' --rig '$tmp/rig.yaml' --out '$killed' --sequence lidar --kind lidar --board '${board% *}' --square '${board#* }' --duration 60 & echo \$! > '$tmp/record.pid'; wait" \
  >"$tmp/killed.log" 2>&1 &
emulate_pid=$!
for _ in $(seq 100); do [ -s "$tmp/record.pid" ] && break; sleep 0.1; done
sleep 9  # the lead, then most of the 11 s sequence
kill -KILL "$(cat "$tmp/record.pid")"
wait $emulate_pid
check "SIGKILL: the killed recording reads back" "$bin" dataset check "$killed"
"$bin" calibrate rig --dataset "$killed" --out "$tmp/rig_killed.yaml" --json "$tmp/killed.json" >"$tmp/cal_killed.log" 2>&1
check "SIGKILL: calibrate rig reads the dataset" test $? -eq 0
exit $fail
