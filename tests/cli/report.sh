#!/usr/bin/env bash
# CLI tests: felds report on a small campaign of simulated drops (their first 0.3 s filmed,
# the load cells whole), its page drawn by a headless browser, and on bad input.
. "$(dirname "$0")/common.sh"

for d in drop1 drop4; do
  expect 0 '' -- "$felds" synth drop --drop $d --duration 0.3 --out "$tmp/$d" --json
done
sets=(--set drops.drop1.recordings="$tmp/drop1" --set drops.drop4.recordings="$tmp/drop4")
expect 0 '' -- "$felds" report "${sets[@]}" --out "$tmp/rep" --json
# drop 1 docked (the cells saw it arrive after the cameras' 0.3 s); drop 4 stalled, as recorded
json_true '(.drops | length) == 2 and .agreeing == 2 and .recorded == 2
  and .drops[0].drop == "drop1" and .drops[0].docked and (.drops[1].docked | not)
  and (.drops[0].t_release_s - 2 | fabs) < 0.005 and (.drops[0].t_impact_s - 3.5525 | fabs) < 0.005
  and .drops[1].t_impact_s == null and .drops[0].cameras == 2 and .drops[0].points >= 25
  and (.drops[0].parameters.speed.value - 0.2256 | fabs) < 0.003
  and (.drops[1].parameters.speed.value - 0.1096 | fabs) < 0.003
  and (.report | endswith("rep/index.html"))
  and .drops[0].simulated.docked and .drops[1].simulated.outcome == "stall"
  and (.drops[0].simulated.launch_speed_m_s - 0.2256 | fabs) < 1e-4'
for f in index.html results.csv drop1/path.csv drop1/fit.csv drop1/fit_position.png \
         drop1/cells.csv drop1/cells.png drop4/fit_velocity.png; do
  if [ -s "$tmp/rep/$f" ]; then ok; else ko "no $f"; fi
done
if [ "$(head -1 "$tmp/rep/results.csv" | cut -d, -f1-3)" = 'drop_index,compression_m,distance_m' ] &&
   [ "$(wc -l <"$tmp/rep/results.csv")" -eq 3 ]; then ok; else ko "results.csv"; fi
# the page is whole: no file but itself holds a figure, and a browser draws every one of them
if ! grep -q '<img[^>]*src="[^d]' "$tmp/rep/index.html" && grep -q 'data:image/png;base64' "$tmp/rep/index.html"; then
  ok; else ko "index.html names a figure outside itself"; fi
page_draws "$tmp/rep/index.html" 8
expect 0 'drop1: docked' -- "$felds" report "${sets[@]}" --drops drop1 --out "$tmp/rep1"
expect 0 'report: ' -- "$felds" report "${sets[@]}" --drops drop4 --free speed --out "$tmp/rep4"
# without the load cells a path that the cameras stopped filming off the face is unknown, not
# "not docked"
cp -r "$tmp/drop1" "$tmp/drop1-video" && rm "$tmp/drop1-video/loadcells.txt"
expect 0 '' -- "$felds" report --set drops.drop1.recordings="$tmp/drop1-video" --drops drop1 --out "$tmp/repv" --json
json_true '.drops[0].docked == null'

# bad input
expect 2 'no drop of the built-in experiment has recordings' -- "$felds" report --out "$tmp/no"
expect 2 "'nonsense' is not a value" -- "$felds" report "${sets[@]}" --free nonsense
expect 2 "--drops: no drop 'drop9' in the experiment" -- "$felds" report "${sets[@]}" --drops drop1,drop9
expect 2 '--drops: drop2 has no recordings' -- "$felds" report "${sets[@]}" --drops drop2
expect 2 "--free: drop1's tether does not jam" -- "$felds" report "${sets[@]}" --free scale,jam_start
expect 2 'no loadcells.txt and no camera' -- "$felds" report --set drops.drop2.recordings="$tmp/none" \
  --out "$tmp/no"
mkdir -p "$tmp/broken"
printf 'not a recording\n' >"$tmp/broken/loadcells.txt"
expect 2 'loadcells.txt' -- "$felds" report --set drops.drop3.recordings="$tmp/broken" --out "$tmp/no"

cli_summary
