#!/usr/bin/env bash
# `panoptes live` end to end (issue 20): a simulated flight (VIS in grey: `emulate` serves Mono8
# and Mono16 cameras) served by `emulate` as live devices on their real protocols (GigE Vision
# fake cameras, the VLP-16's UDP, the rangefinder's pty, the MPU's register-level bus), `live`
# on it in a window under Xvfb and into a video, the line of sight from an OpenTrack head tracker
# on loopback. Its ROI frame matches what `pano` renders from the recording at the same
# frame (the same path: the horizon where the recorded attitude puts it, the same content), and
# it reports its latency and the frames it passed over. Then bad input, one line each.
# Usage: cli_live_test.sh <panoptes binary> <source dir>
# shellcheck source=cli_common.sh
source "$(dirname "$0")/cli_common.sh" "$@"
ds=$tmp/flight
"$bin" simulate flight --quick --vis-mono --seconds 2 --rate 5 --out "$ds" >"$tmp/sim.log" 2>&1 || { cat "$tmp/sim.log"; exit 1; }
cd "$tmp" || exit 1

# The head tracker: OpenTrack's 48-byte datagrams (yaw 22, pitch 0) to 127.0.0.1:4242 inside
# emulate's network namespace, every 50 ms while live runs.
cat >"$tmp/run_live.sh" <<'SH'
python3 - <<'PY' &
import socket, struct, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for _ in range(400):
    s.sendto(struct.pack("<6d", 0, 0, 0, 22.0, 0.0, 0.0), ("127.0.0.1", 4242))
    time.sleep(0.05)
PY
tracker=$!
# The window's screenshots, every 1.25 s from 2.5 s to 7.5 s in (the IMU's rest and the first frames behind
# them; a loaded machine may be late to show the window), each with its time.
(sleep 2.5; for i in 1 2 3 4 5; do date +%s%N >shot$i.t; xwd -root -silent -out shot$i.xwd; sleep 1.25; done) &
shot=$!
"$BIN" live --devices devices.yaml --rig "$DS/truth/rig.yaml" --look opentrack:4242 --size 320x240 --fusion vis --window \
  --out-video live.mp4 --out-frames frames --duration "$PANOPTES_EMULATE_SECONDS_LEFT" --monitor-every 1 --record rec
rc=$?
kill $tracker 2>/dev/null
wait $shot
echo "offset_ns $PANOPTES_EMULATE_OFFSET_NS"
exit $rc
SH
BIN=$bin DS=$ds timeout 300 "$bin" emulate --dataset "$ds" --devices-out devices.yaml -- sh "$tmp/run_live.sh" >"$tmp/live.out" 2>"$tmp/live.err"
rc=$?
if [ $rc -eq 2 ] && grep -q "cannot make a network namespace" "$tmp/live.err"; then
  echo "SKIPPED: $(cat "$tmp/live.err")"
  exit 77
fi
check "emulate -- live: exits 0 (rc=$rc: $(tail -c 600 "$tmp/live.err"))" test $rc -eq 0
cat "$tmp/live.out"
check "live: a video and the frames" sh -c "head -c 12 live.mp4 | grep -q ftyp && ls frames | grep -q png"
# --record: every measurement live took in, as `record` writes it: the dataset reads back, and
# every sensor's rows are what the summary says it recorded, the writer never behind; the only
# drops are the recorder's rule for a stamp not after the previous one (the fake cameras now and
# then send one frame's stamp twice); the reference camera recorded at least every frame shown.
check "live --record: the dataset reads back" "$bin" dataset check rec
check "live --record: every sensor recorded, as many rows as the summary says, the writer never behind" python3 - "$tmp/live.out" rec frames <<'PY'
import os, re, sys
out, rec, frames = open(sys.argv[1]).read(), sys.argv[2], sys.argv[3]
said = {m.group(1): (int(m.group(2)), int(m.group(3)) - int(m.group(4))) for m in
        re.finditer(r"^(\w+): (\d+) recorded, (\d+) dropped \(time back (\d+),", out, re.M)}
ok = len(said) == 8 and "rec: sequence live recorded" in out
for sensor, (n, dropped) in said.items():
    csv = os.path.join(rec, "live", "mav0", sensor, "data.csv")
    rows = sum(1 for l in open(csv) if not l.startswith("#")) if os.path.exists(csv) else -1
    ok &= rows == n and n > 0 and dropped == 0
    print(f"  {sensor}: {n} recorded, {rows} rows, {dropped} dropped other than for its stamp")
shown = len([f for f in os.listdir(frames) if f.endswith(".png")])
ok &= said.get("cam0_vis", (0, 0))[0] >= shown
sys.exit(0 if ok else 1)
PY
# Latency: from the reference camera's exposure to the display. Frames are never queued behind
# a slow render, so it stays under 5 frame periods (1 s); the head tracker was heard. The
# calibration monitor's estimates ran beside the view (on its worker) and, with the true rig,
# warned about no pair.
check "live: frames shown, latency and passed-over frames reported, the tracker heard, the monitor quiet" python3 - "$tmp/live.out" <<'PY'
import re, sys
out = open(sys.argv[1]).read()
m = re.search(r"live: (\d+) ROI frames shown in [\d.]+ s \(([\d.]+) fps\), (\d+) passed over .*latency \(exposure to display\) p50 (\d+) ms, p95 (\d+) ms.*; (\d+) monitor warnings", out)
t = re.search(r"live: head tracker (\d+) poses, (\d+) foreign", out)
e = re.search(r"live: (\d+) registration estimates in the background", out)
ok = bool(m and t and e) and int(m.group(1)) >= 5 and 0 < int(m.group(4)) <= int(m.group(5)) < 1000 and int(t.group(1)) > 0 and int(t.group(2)) == 0
ok = ok and int(e.group(1)) >= 3 and int(m.group(6)) == 0
sys.exit(0 if ok else 1)
PY
# A frame of the flight through `pano` from the recording (the source time: live's rig time less
# the emulator's offset; the emulated devices show nothing outside the sequence): the live view's
# content is pano's (correlation over 0.95 below the overlay's bar and off its horizon line)
# within 1 px (the same data through the same path; the MPU's quantisation moves the horizon by
# about 0.001 deg, a hundredth of a pixel here). Before the emulated MPU-9150 stopped holding
# the record's first sample ahead of the record, live's horizon sat 0.3 deg (3 px) off pano's.
offset=$(sed -n 's/^offset_ns //p' "$tmp/live.out")
read -r live_png frame < <(python3 - "$ds/flight/mav0/cam0_vis/data.csv" "$offset" frames <<'PY'
import os, sys
rows = [int(l.split(",")[0]) for l in open(sys.argv[1]) if not l.startswith("#")]
offset = int(sys.argv[2])
shown = sorted(int(f[:-4]) for f in os.listdir(sys.argv[3]) if f.endswith(".png"))
pairs = [(t, min(rows, key=lambda r: abs(r - (t - offset)))) for t in shown]
pairs = [(t, r) for t, r in pairs if abs(r - (t - offset)) <= 5_000_000]
t, r = pairs[len(pairs) // 2]  # the middle of the flight's frames
print(f"frames/{t}.png {r}")
PY
)
"$bin" pano --dataset "$ds" --rig "$ds/truth/rig.yaml" --frame "$frame" --look 22,0 --size 320x240 --fusion vis --out "$tmp/pano" >/dev/null 2>&1
check "live's frame is pano's at the same frame (correlation > 0.95 within 1 px)" python3 - "$live_png" "$tmp/pano/roi_$frame.png" "$src/tests/e2e" <<'PY'
import sys
sys.path.insert(0, sys.argv[3])
from images import correlation, png
a, b = png(sys.argv[1]), png(sys.argv[2])
h, w, m = len(a), len(a[0]), 6
def corr(dx, dy):  # live shifted by (dx, dy) against pano, below the overlay's bar and off its horizon line
    return correlation(a, b, range(20 + m, h - m), range(m, w - m, 2), h / 2 - 0.5, dx, dy)
r, dx, dy = max((corr(dx, dy)[0], dx, dy) for dx in range(-4, 5) for dy in range(-4, 5))
r0, var = corr(0, 0)
print(f"  correlation {r0:.3f} as rendered, {r:.3f} with live shifted by ({dx}, {dy}) px (grey variance {var:.0f})")
sys.exit(0 if r > 0.95 and abs(dx) <= 1 and abs(dy) <= 1 and var > 25 else 1)
PY

# The window itself (xwd's screenshot of the X root): not blank, one of
# the frames live showed up to the moment of the shot (correlation > 0.95 below the overlay's bar
# and off its horizon line, the frames already matched to pano's above), and the overlay's
# horizon line across it where the line of sight's elevation (0) puts the horizon: the middle
# row of 240.
check "live's window: a frame it showed, the horizon line where the attitude puts it" python3 - "$tmp" frames "$src/tests/e2e" <<'PY'
import os, sys
sys.path.insert(0, sys.argv[3])
from images import correlation, png, xwd
tmp, frames = sys.argv[1], sys.argv[2]
W, H = 320, 240
# The ROI inside the window (highgui's GTK window: a toolbar above, the image centred): its top
# row is the overlay's black bar, the first run of W black pixels (the screen's black beyond the
# window runs wider).
def runs(row):
    x, out = 0, []
    while x < len(row):
        if max(row[x]) < 10:
            e = x
            while e < len(row) and max(row[e]) < 10: e += 1
            out.append((x, e - x)); x = e
        else: x += 1
    return out
def corr(a, b):  # below the overlay's bar and off its horizon line
    return correlation(a, b, range(26, H - 4), range(4, W - 4, 2), H / 2 - 0.5)
# The first screenshot whose window shows an image (a window mapped before highgui paints its
# first frame is uniform: reported, and the next shot taken).
found = None
for i in (1, 2, 3, 4, 5):
    if not os.path.exists(f"{tmp}/shot{i}.xwd"): continue
    shot, t_shot = xwd(f"{tmp}/shot{i}.xwd"), int(open(f"{tmp}/shot{i}.t").read())
    top = next(((x, y) for y, row in enumerate(shot) for x, n in runs(row) if n == W), None)
    if not top: continue
    x0, y0 = top
    win = [[sum(p) / 3 for p in shot[y][x0:x0 + W]] for y in range(y0, min(y0 + H, len(shot)))]
    if len(win) < H: print(f"  screenshot {i}: the window at ({x0}, {y0}) is cut by the screen"); sys.exit(1)
    if corr(win, win)[1] <= 25: print(f"  screenshot {i}: window at ({x0}, {y0}), not painted yet (uniform)"); continue
    found = i
    break
if found is None: print(f"  no screenshot shows the window with an image ({W} px overlay bar and grey variance > 25)"); sys.exit(1)
shown = sorted(int(f[:-4]) for f in os.listdir(frames) if f.endswith(".png") and int(f[:-4]) <= t_shot)[-8:]  # the last shown before the shot
best = max((corr(win, png(f"{frames}/{t}.png")) + (t,) for t in shown), default=(0, 0, 0))
row = int(H / 2 - 0.5)
yellow = sum(1 for x in range(W) if any(shot[y0 + r][x0 + x][0] > 150 and shot[y0 + r][x0 + x][1] > 150 and shot[y0 + r][x0 + x][2] < 100 for r in (row - 1, row, row + 1)))
print(f"  screenshot {i}: window at ({x0}, {y0}); best of the {len(shown)} frames shown before the shot: correlation {best[0]:.3f} (frame {best[2]}, grey variance {best[1]:.0f}); horizon line on {yellow} of {W} columns at row {row}")
sys.exit(0 if best[0] > 0.95 and best[1] > 25 and yellow > 0.9 * W else 1)
PY

expect_error "--window: needs an X display" env -u DISPLAY "$bin" live --devices "$tmp/devices.yaml" --rig "$ds/truth/rig.yaml" --window
expect_error "live: nothing to show into" "$bin" live --devices "$tmp/devices.yaml" --rig "$ds/truth/rig.yaml"
expect_error "--look: 'opentrack:x' is not opentrack:PORT" "$bin" live --devices "$tmp/devices.yaml" --rig "$ds/truth/rig.yaml" --look opentrack:x --out-frames x
exit $fail
