# Shared by the CLI test scripts (sourced): arguments, a scratch folder, and the two checks.
# Usage in a script: source "$(dirname "$0")/cli_common.sh" "$@"  (args: <panoptes binary> <source dir>)
set -u
bin=$1
src=$2
export E2E_DIR="$src/tests/e2e"  # python helpers of the scripts (horizon.py)
# PANOPTES_KEEP_TMP=1: the scratch folder is kept (and named) for a failure to be read.
tmp=$(mktemp -d)
[ -n "${PANOPTES_KEEP_TMP:-}" ] && echo "tmp: $tmp" || trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check <description> <condition command...>
  local what=$1; shift
  if "$@"; then echo "ok   $what"; else echo "FAIL $what"; fail=1; fi
}
# expect_error <needle> <command...>: exit code 2 (bad input) and exactly one error line, naming
# the input (per-image warnings may precede it).
expect_error() {
  local needle=$1; shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  local lines
  lines=$(grep -c '^panoptes: error: ' "$tmp/err")
  if [ $rc -eq 2 ] && [ "$lines" -eq 1 ] && grep '^panoptes: error: ' "$tmp/err" | grep -q -- "$needle"; then
    echo "ok   error '$needle'"
  else
    echo "FAIL error '$needle': rc=$rc, stderr: $(cat "$tmp/err")"; fail=1
  fi
}
