#!/usr/bin/env bash
# CLI tests: the whole felds demo, from the magnet to the report of drop 1 recorded, analysed
# and fitted (tests/cli/demo.sh: its design stages, and how it fails).
. "$(dirname "$0")/common.sh"

# an earlier demo's folder of the drop is replaced whole, not merged into; the videos H.264,
# as cameras write them, the fit true to them within its error
mkdir -p "$tmp/demo/drop1" && touch "$tmp/demo/drop1/stale.csv"
expect 0 '' -- "$felds" demo --quiet --json --out "$tmp/demo"
json_true '.flight.outcome == "docked" and (.capture_gap_15mN - 0.0547 | fabs) < 0.001
  and .recording.drop == "drop1" and .recording.docked and .recording.points > 1000
  and (.recording.t_release - 2 | fabs) < 0.002 and (.recording.t_impact - 3.5525 | fabs) < 0.002
  and .recording.force_scale_stderr > 0
  and (.recording.force_scale - 1 | fabs) < 3 * .recording.force_scale_stderr
  and (.recording.impact_speed_fit - 0.974 | fabs) < 0.01
  and (.files | map(select(endswith("index.html"))) | length) == 1'
for f in index.html results.csv drop1/fit.csv drop1/fit_position.png drop1/cells.png \
         recording/loadcells.txt recording/cameras/photron_1/video.mp4; do
  if [ -s "$tmp/demo/$f" ]; then ok; else ko "the demo did not write $f"; fi
done
grep -q 'felds report: 1 drop<' "$tmp/demo/index.html" && ok || ko "the page's title counts its one drop"
page_draws "$tmp/demo/index.html" 10
# the page tells the design's story before the recording's: all six design figures, each
# under "The design" and ahead of the results
for f in coil_axial_field probe_axial_force flight sec_drop fem_map fem_axis; do
  awk -v f="$f.csv" '/<h2>The design/ {d = 1} /<h2>Results/ {d = 0} d && index($0, f) {n++}
    END {exit n ? 0 : 1}' "$tmp/demo/index.html" && ok || ko "the design section lacks $f"
done
if [ ! -e "$tmp/demo/drop1/stale.csv" ] && [ -z "$(find "$tmp" -maxdepth 1 -name 'demo.tmp.*')" ]; then
  ok; else ko "the demo merged into an old folder, or left its temporary one"; fi

cli_summary
