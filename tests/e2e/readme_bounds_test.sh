#!/usr/bin/env bash
# The README's table of headline bounds is the one table (`panoptes bounds`,
# validation/report.h): the text between its markers must be exactly the command's output.
set -eu
bin=$1 src=$2
expected=$("$bin" bounds)
actual=$(sed -n '/<!-- headline-bounds: begin/,/<!-- headline-bounds: end/p' "$src/README.md" | sed '1d;$d')
if [ "$expected" != "$actual" ]; then
  echo "README.md's headline-bounds table differs from \`panoptes bounds\` (regenerate it):" >&2
  diff <(echo "$expected") <(echo "$actual") >&2 || true
  exit 1
fi
echo "README headline bounds: $(echo "$expected" | tail -n +3 | wc -l) rows match"
