#!/usr/bin/env bash
# CLI tests: docs/tutorial.md, every command of its ```sh blocks run in order in an empty
# folder (felds being the binary under test), then what the tutorial says they make.
. "$(dirname "$0")/common.sh"

felds_bin=$(cd "$(dirname "$felds")" && pwd)/$(basename "$felds")
src=$(cd "$src" && pwd)
felds() { "$felds_bin" "$@"; }
cd "$tmp" || exit 1
commands=$(awk '/^```sh$/ { on = 1; next } /^```$/ { on = 0 } on' "$src/docs/tutorial.md")
if [ "$(printf '%s\n' "$commands" | grep -c .)" -ge 14 ]; then ok; else ko "the tutorial lost its commands"; fi
while IFS= read -r line; do
  [ -n "$line" ] || continue
  if eval "$line" >"$tmp/step.out" 2>&1; then ok; else
    ko "tutorial: $line"; sed 's/^/    /' "$tmp/step.out" | head -5
  fi
done <<<"$commands"

# what it says they make
for f in experiment.yaml reach drop1 campaign/campaign.csv recordings/drop1/loadcells.txt \
         recordings/drop4/cameras/gopro_1/calibration.csv cells1 gopro_1.yaml gopro_1.csv \
         report/index.html report/results.csv fit4/fit.csv; do
  if [ -e "$tmp/felds-tutorial/$f" ]; then ok; else ko "the tutorial did not make $f"; fi
done
if grep -q 'agrees with the recorded one in 2 of 2 drops' "$tmp/felds-tutorial/report/index.html"; then
  ok; else ko "the tutorial's report does not agree with the record"; fi

cli_summary
