#!/usr/bin/env bash
# `panoptes emulate` on a simulated dataset: a sequence with a camera and the lidar served as
# live devices, devices.yaml written before COMMAND runs and naming every sensor, COMMAND's exit
# code returned, SIGTERM obeyed, bad input one line and exit 2. The cameras' addresses need a
# user + network namespace (unshare); where none can be made the test is skipped (exit 77).
# Usage: cli_emulate_test.sh <panoptes binary> <source dir>
# shellcheck source=cli_common.sh
source "$(dirname "$0")/cli_common.sh" "$@"

"$bin" simulate rig --quick --out "$tmp/d" >"$tmp/sim.out" 2>&1
check "simulate rig --quick: exits 0" test $? -eq 0
seq=lidar  # cam0_vis and lidar0 (with its capture.pcap)
cd "$tmp" || exit 1

timeout 120 "$bin" emulate --dataset "$tmp/d" --sequence $seq --devices-out dev.yaml -- sh -c 'test -s dev.yaml && cat dev.yaml' \
  >"$tmp/emu.out" 2>"$tmp/emu.err"
rc=$?
if [ $rc -eq 2 ] && grep -q "cannot make a network namespace" "$tmp/emu.err"; then
  echo "SKIPPED: $(cat "$tmp/emu.err")"
  exit 77
fi
check "emulate --sequence $seq -- sh -c 'test -s dev.yaml && cat dev.yaml': exits 0 (rc=$rc: $(head -c 300 "$tmp/emu.err"))" test $rc -eq 0
n=0
for d in "$tmp/d/$seq/mav0"/*/; do
  s=$(basename "$d")
  n=$((n + 1))
  check "devices.yaml (as COMMAND saw it) names $s" grep -q "^  $s:\$" "$tmp/emu.out"
  check "emulate printed a line for $s" grep -q "^$s: " "$tmp/emu.out"
done
check "the sequence has 2 sensors" test $n -eq 2
check "devices.yaml left behind for record" grep -q "driver: aravis" dev.yaml

timeout 120 "$bin" emulate --dataset "$tmp/d" --sequence $seq --devices-out dev2.yaml -- sh -c 'exit 7' >"$tmp/out" 2>&1
check "COMMAND's exit code 7 returned" test $? -eq 7

# Without COMMAND it serves until the end of the sequence or a signal: SIGTERM ends it, exit 0.
timeout 60 "$bin" emulate --dataset "$tmp/d" --sequence $seq --devices-out dev3.yaml >"$tmp/out3" 2>&1 &
pid=$!
for _ in $(seq 100); do [ -s dev3.yaml ] && break; sleep 0.1; done
check "devices.yaml written while serving" test -s dev3.yaml
kill -TERM $pid
wait $pid
check "SIGTERM: exits 0 ($(tail -c 300 "$tmp/out3"))" test $? -eq 0

expect_error "$tmp/nope" timeout 60 "$bin" emulate --dataset "$tmp/nope" --devices-out x.yaml
expect_error "no sequence 'zz'" timeout 60 "$bin" emulate --dataset "$tmp/d" --sequence zz --devices-out x.yaml
expect_error "pick one with --sequence" timeout 60 "$bin" emulate --dataset "$tmp/d" --devices-out x.yaml
exit $fail
