#!/usr/bin/env bash
# `panoptes campaign` end to end (issue 10): a 16-trial campaign of the intrinsics (LWIR camera)
# and IMU stages gives the same trials.jsonl alone and on 2 and 4 MPI ranks; a campaign whose
# rank is SIGKILLed mid-run and restarted with --resume redoes no finished trial, loses none and
# ends the same; the pano stage's trials are the same on 1 and 2 ranks. "The same": byte for
# byte (compare_trials.py names the first differing key when not); summary.json agrees with the
# trials; bad input is refused; report.html loads in headless Chromium with every
# plot shown. On a node without a display (DISPLAY unset) the trials run and the plots are
# skipped; `campaign report DIR` later rebuilds the report a run with a display writes. Usage: campaign_test.sh <panoptes> <source dir> <mpiexec>  (under xvfb-run -a)
source "$(dirname "$0")/cli_common.sh" "$1" "$2"
mpiexec=$3
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # CI runs as root
export OMPI_MCA_rmaps_base_oversubscribe=1                         # 4 ranks on 2 cores
cat >"$tmp/c.yaml" <<'YAML'
stages: [intrinsics, imu]
trials: 16
seed: 2019
quick: true
cameras: [cam2_lwir]
parameters:
  allan_hours: 0.25
YAML
"$bin" campaign --config "$tmp/c.yaml" --out "$tmp/one" >"$tmp/one.log" 2>&1
check "campaign alone (no MPI) exits 0" test $? -eq 0
check "16 trials in trial order, every stage's metrics" python3 - "$tmp/one/trials.jsonl" <<'PY'
import json, sys
t = [json.loads(l) for l in open(sys.argv[1])]
assert [x["trial"] for x in t] == list(range(16)), [x["trial"] for x in t]
assert all("intrinsics" in x and "imu" in x and "cam2_lwir" in x["intrinsics"] for x in t)
assert len({x["seed"] for x in t}) == 16  # every replicate its own streams
PY
# 2 ranks on a node without a display (DISPLAY unset, as on a cluster node): every trial
# computed, the plots skipped and said so; 4 ranks with --no-plots.
env -u DISPLAY "$mpiexec" -n 2 "$bin" campaign --config "$tmp/c.yaml" --out "$tmp/r2" >"$tmp/r2.log" 2>&1
check "mpirun -n 2 with DISPLAY unset exits 0" test $? -eq 0
check "mpirun -n 2 with DISPLAY unset: plots skipped, said in the log and the report" bash -c \
  "grep -q 'plots skipped: no X display' '$tmp/r2.log' && grep -q 'Plots skipped: no X display' '$tmp/r2/report.html' && ! grep -q '<img' '$tmp/r2/report.html' && test ! -e '$tmp/r2/plots'"
"$mpiexec" -n 4 "$bin" campaign --config "$tmp/c.yaml" --out "$tmp/r4" --no-plots >"$tmp/r4.log" 2>&1
check "mpirun -n 4 exits 0" test $? -eq 0
for n in 2 4; do
  check "mpirun -n $n: trials.jsonl the same as the 1-process run's" "$src/tests/e2e/compare_trials.py" "$tmp/one/trials.jsonl" "$tmp/r$n/trials.jsonl"
  check "mpirun -n $n: every rank computed trials" bash -c "[ \$(grep -o 'on rank [0-9]*' '$tmp/r$n.log' | sort -u | wc -l) -eq $n ]"
done

# `campaign report` on a display rebuilds what a campaign run with one writes: the IMU stage's
# trials (exactly reproducible across ranks) alone under xvfb, and headless on 2 ranks, then
# rebuilt; report.html and every plot byte for byte.
printf 'stages: [imu]\ntrials: 4\nquick: true\nparameters:\n  allan_hours: 0.25\n' >"$tmp/imu.yaml"
"$bin" campaign --config "$tmp/imu.yaml" --out "$tmp/imu_x" >"$tmp/imu_x.log" 2>&1 || fail=1
env -u DISPLAY "$mpiexec" -n 2 "$bin" campaign --config "$tmp/imu.yaml" --out "$tmp/imu_headless" >"$tmp/imu_h.log" 2>&1 || fail=1
"$bin" campaign report "$tmp/imu_headless" >"$tmp/imu_report.log" 2>&1
check "campaign report exits 0" test $? -eq 0
check "campaign report: the same report.html and plots as the run with a display" bash -c \
  "cmp '$tmp/imu_x/report.html' '$tmp/imu_headless/report.html' && diff -r '$tmp/imu_x/plots' '$tmp/imu_headless/plots' && ls '$tmp/imu_x/plots'/*.png >/dev/null"
expect_error "holds no campaign.json" "$bin" campaign report "$tmp"
rm "$tmp/imu_headless/trials.jsonl"
expect_error "trials.jsonl: missing" "$bin" campaign report "$tmp/imu_headless"

# SIGKILL one rank mid-run, then --resume.
"$mpiexec" -n 2 "$bin" campaign --config "$tmp/c.yaml" --out "$tmp/k" --no-plots >"$tmp/k1.log" 2>&1 &
mp=$!
for _ in $(seq 1200); do
  [ "$(ls "$tmp/k/trials"/trial_*.json 2>/dev/null | wc -l)" -ge 5 ] && break
  sleep 0.25
done
victim=$(pgrep -a -x panoptes | grep -- "$tmp/k" | head -1 | cut -d' ' -f1)
kill -KILL "$victim"
wait $mp
check "the killed campaign exits non-zero" test $? -ne 0
stat -c '%i %n' "$tmp/k/trials"/trial_*.json >"$tmp/before"
check "the killed campaign wrote no trials.jsonl" test ! -e "$tmp/k/trials.jsonl"
kept=$(wc -l <"$tmp/before")
check "the killed campaign had finished some trials, not all ($kept)" test "$kept" -ge 5 -a "$kept" -lt 16
"$mpiexec" -n 2 "$bin" campaign --config "$tmp/c.yaml" --out "$tmp/k" --no-plots --resume >"$tmp/k2.log" 2>&1
check "--resume exits 0" test $? -eq 0
check "--resume redid no finished trial (same files, same inodes)" bash -c "stat -c '%i %n' \$(cut -d' ' -f2 '$tmp/before') | cmp - '$tmp/before'"
redone=$(grep -o 'trial [0-9]* done' "$tmp/k2.log" | wc -l)
check "--resume ran exactly the missing trials ($redone + $kept = 16)" test $((redone + kept)) -eq 16
check "--resume ends the same as the uninterrupted run" "$src/tests/e2e/compare_trials.py" "$tmp/one/trials.jsonl" "$tmp/k/trials.jsonl"

# The pano stage (true rig with drawn calibration errors) on 1 and 2 ranks.
for n in 1 2; do
  "$mpiexec" -n $n "$bin" campaign --stages pano --trials 3 --quick --out "$tmp/p$n" --no-plots >"$tmp/p$n.log" 2>&1
  check "pano campaign on $n rank(s) exits 0" test $? -eq 0
done
check "pano campaign: 1 and 2 ranks the same" "$src/tests/e2e/compare_trials.py" "$tmp/p1/trials.jsonl" "$tmp/p2/trials.jsonl"

check "summary.json agrees with the trials (mean, std, p50, p95, consistency)" python3 - "$tmp/one" <<'PY'
import json, math, statistics, sys
d = sys.argv[1]
t = [json.loads(l) for l in open(d + "/trials.jsonl")]
s = json.load(open(d + "/summary.json"))
g = s["groups"][0]["metrics"]
for path in ["intrinsics.cam2_lwir.fx_rel_err", "imu.roll_rms_err_deg", "intrinsics.cam2_lwir.corner_err_rms_px"]:
    v = []
    for x in t:
        o = x
        for k in path.split("."): o = o[k]
        v.append(o)
    v.sort()
    def q(p):
        h = p * (len(v) - 1); lo = math.floor(h)
        return v[lo] + (h - lo) * (v[min(lo + 1, len(v) - 1)] - v[lo])
    for key, want in [("mean", statistics.fmean(v)), ("std", statistics.stdev(v)), ("p50", q(0.5)), ("p95", q(0.95))]:
        assert abs(g[path][key] - want) <= 1e-12 * max(1, abs(want)), (path, key, g[path][key], want)
z = [(x["intrinsics"]["cam2_lwir"]["fx"] - x["intrinsics"]["cam2_lwir"]["truth"]["fx"]) / x["intrinsics"]["cam2_lwir"]["std"]["fx"] for x in t]
c = s["groups"][0]["consistency"]["intrinsics.cam2_lwir.fx"]
assert abs(c["rms_err_over_std"] - math.sqrt(sum(e * e for e in z) / len(z))) < 1e-12, c
PY
check "issue 2's bound |fx_rel_err| < 1e-3 holds in every trial" python3 -c "
import json,sys
t=[json.loads(l) for l in open('$tmp/one/trials.jsonl')]
v=[abs(x['intrinsics']['cam2_lwir']['fx_rel_err']) for x in t]
assert max(v) < 1e-3, max(v)"

# Bad input: one line, exit 2, nothing overwritten.
cp "$tmp/one/trials.jsonl" "$tmp/one_before.jsonl"
printf 'stages: [intrinsics]\ntrails: 4\n' >"$tmp/bad.yaml"
expect_error "unknown key 'trails'" "$bin" campaign --config "$tmp/bad.yaml" --out "$tmp/bad" --no-plots
printf 'parameters:\n  view: 3\n' >"$tmp/bad2.yaml"
expect_error "campaign parameter view" "$bin" campaign --config "$tmp/bad2.yaml" --out "$tmp/bad" --no-plots
printf 'parameters:\n  views: many\n' >"$tmp/bad3.yaml"
expect_error "'many' is not a number" "$bin" campaign --config "$tmp/bad3.yaml" --out "$tmp/bad" --no-plots
expect_error "unknown stage 'panorama'" "$bin" campaign --stages panorama --out "$tmp/bad" --no-plots
expect_error "holds a campaign already" "$bin" campaign --config "$tmp/c.yaml" --out "$tmp/one" --no-plots
expect_error "another configuration" "$bin" campaign --config "$tmp/c.yaml" --trials 8 --out "$tmp/one" --no-plots --resume
check "the refused runs left trials.jsonl as it was" cmp "$tmp/one/trials.jsonl" "$tmp/one_before.jsonl"
# --seed 0 is a seed like any other: it is the campaign's seed, and its replicate's streams differ
# from the default seed's.
"$bin" campaign --stages imu --trials 1 --quick --seed 0 --no-plots --out "$tmp/seed0" >/dev/null 2>&1 || fail=1
"$bin" campaign --stages imu --trials 1 --quick --no-plots --out "$tmp/seed2019" >/dev/null 2>&1 || fail=1
check "--seed 0 is honoured" python3 - "$tmp/seed0" "$tmp/seed2019" <<'PY'
import json, os, sys
a, b = (json.load(open(os.path.join(d, "campaign.json"))) for d in sys.argv[1:3])
ta, tb = (json.loads(open(os.path.join(d, "trials.jsonl")).readline()) for d in sys.argv[1:3])
sys.exit(0 if a["seed"] == 0 and b["seed"] == 2019 and ta["seed"] != tb["seed"] else 1)
PY

"$src/tests/e2e/check_report.sh" "$tmp/one/report.html" "${TEST_OUTPUT_DIR:-/tmp}/campaign_report.png" 10 || fail=1
exit $fail
