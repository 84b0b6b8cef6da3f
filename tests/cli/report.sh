#!/usr/bin/env bash
# CLI tests: felds report on a small campaign of simulated drops (their first 0.3 s filmed,
# the load cells whole), its page drawn by a headless browser, and on bad input.
. "$(dirname "$0")/common.sh"

for d in drop1 drop4; do
  expect 0 '' -- "$felds" synth drop --drop $d --duration 0.3 --out "$tmp/$d" --json
done
sets=(--set drops.drop1.recordings="$tmp/drop1" --set drops.drop4.recordings="$tmp/drop4")
expect 0 '' -- "$felds" report "${sets[@]}" --out "$tmp/rep" --json
cp "$tmp/out" "$tmp/rep.json"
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
# a rolling shutter's readout (0.2 ms from the first row to the last) on the Photrons, whose
# synthetic frames expose every row at once: the flash's first lit frame is lit by the same
# share in every row, so its rows place the onset readout / 2 later than the frame does,
# and the camera's clock offset moves by -0.1 ms
expect 0 '' -- "$felds" report "${sets[@]}" --drops drop1 --set cameras.photron_1.readout=0.2ms \
  --set cameras.photron_2.readout=0.2ms --out "$tmp/rolling" --json
if jq -e -n --slurpfile a "$tmp/rep.json" --slurpfile b "$tmp/out" '[0, 1] | all(. as $k |
     ($b[0].drops[0].camera_details[$k].clock_offset_s - $a[0].drops[0].camera_details[$k].clock_offset_s
      + 1e-4 | fabs) < 1e-5)' >/dev/null; then ok; else ko "the readout did not move the Photrons' clocks by 0.1 ms"; fi
expect 0 'report: ' -- "$felds" report "${sets[@]}" --drops drop4 --free speed --out "$tmp/rep4"
# without the load cells a path that the cameras stopped filming off the face is unknown, not
# "not docked"
cp -r "$tmp/drop1" "$tmp/drop1-video" && rm "$tmp/drop1-video/loadcells.txt"
expect 0 '' -- "$felds" report --set drops.drop1.recordings="$tmp/drop1-video" --drops drop1 --out "$tmp/repv" --json
json_true '.drops[0].docked == null'

# a recordings file that names the files where a campaign keeps them: the same drop read from
# there gives the same fit, with GoPro 2's clock given (its flash not used) and the Photrons,
# whose clips it does not name, left out with the reason
mkdir -p "$tmp/kept/clips" "$tmp/kept/targets" "$tmp/kept/lc"
cp "$tmp/drop1/loadcells.txt" "$tmp/kept/lc/drop1.lvm"
for c in gopro_1 gopro_2; do
  cp "$tmp/drop1/cameras/$c/video.mkv" "$tmp/kept/clips/$c.mkv"
  cp "$tmp/drop1/cameras/$c/calibration.csv" "$tmp/kept/targets/$c.csv"
done
offset=$(jq '.drops[0].camera_details[] | select(.camera == "gopro_2") | .clock_offset_s' "$tmp/rep.json")
speed=$(jq '.drops[0].parameters.speed.value' "$tmp/rep.json")
cat >"$tmp/kept/drop1.yaml" <<EOF
loadcells: lc/drop1.lvm
cameras:
  gopro_1: {clip: clips/gopro_1.mkv, calibration: targets/gopro_1.csv}
  gopro_2:
    clip: clips/gopro_2.mkv
    calibration: targets/gopro_2.csv
    clock_offset: $offset s
    clock_sigma: 1.7 ms
EOF
expect 0 '' -- "$felds" report --set drops.drop1.recordings="$tmp/kept/drop1.yaml" --drops drop1 \
  --out "$tmp/repk" --json
json_true ".drops[0].docked and .drops[0].cameras == 2
  and (.drops[0].parameters.speed.value - $speed | fabs) < 1e-9
  and ([.drops[0].camera_details[] | select(.camera == \"gopro_2\")][0] | .clock_given
       and .clock_sigma_s == 0.0017)
  and ([.drops[0].camera_details[] | select(.camera == \"photron_1\")][0].left_out == \"no clip\")"
expect 0 'photron_1 left out: no clip' -- "$felds" report \
  --set drops.drop1.recordings="$tmp/kept/drop1.yaml" --drops drop1 --out "$tmp/repk2"
# a camera without its calibration is left out, and says so
printf 'cameras:\n  gopro_1: {clip: clips/gopro_1.mkv}\n' >"$tmp/kept/nocal.yaml"
cp "$tmp/kept/lc/drop1.lvm" "$tmp/kept/loadcells.txt"
expect 0 '' -- "$felds" report --set drops.drop1.recordings="$tmp/kept/nocal.yaml" --drops drop1 \
  --out "$tmp/repn" --json
json_true '[.drops[0].camera_details[] | select(.camera == "gopro_1")][0].left_out
  | startswith("no calibration")'
printf 'cameras:\n  gopro_1:\n    clip: clips/gopro_1.mkv\n    clock_offset: 3 m\n' >"$tmp/kept/unit.yaml"
expect 2 'unit.yaml:4: cameras.gopro_1.clock_offset' -- "$felds" report \
  --set drops.drop1.recordings="$tmp/kept/unit.yaml" --drops drop1 --out "$tmp/no"
printf 'cameras:\n  photron_9: {clip: clips/gopro_1.mkv}\n' >"$tmp/kept/who.yaml"
expect 2 'who.yaml:2: cameras.photron_9: not a camera of the experiment' -- "$felds" report \
  --set drops.drop1.recordings="$tmp/kept/who.yaml" --drops drop1 --out "$tmp/no"
printf 'loadcell: lc/drop1.lvm\n' >"$tmp/kept/key.yaml"
expect 2 'key.yaml:1: loadcell: unknown key in a recordings file' -- "$felds" report \
  --set drops.drop1.recordings="$tmp/kept/key.yaml" --drops drop1 --out "$tmp/no"
printf 'loadcells: lc/none.lvm\n' >"$tmp/kept/gone.yaml"
expect 2 'gone.yaml:1: loadcells: .*none.lvm: No such file' -- "$felds" report \
  --set drops.drop1.recordings="$tmp/kept/gone.yaml" --drops drop1 --out "$tmp/no"

# bad input
expect 2 'no drop of the built-in experiment has recordings' -- "$felds" report --out "$tmp/no"
expect 2 "'nonsense' is not a value" -- "$felds" report "${sets[@]}" --free nonsense
expect 2 "--drops: no drop 'drop9' in the experiment" -- "$felds" report "${sets[@]}" --drops drop1,drop9
expect 2 '--drops: drop2 has no recordings' -- "$felds" report "${sets[@]}" --drops drop2
expect 2 "--free: drop1's tether does not jam" -- "$felds" report "${sets[@]}" --free scale,jam_start
expect 2 'none: No such file or directory' -- "$felds" report \
  --set drops.drop2.recordings="$tmp/none" --out "$tmp/no"
mkdir -p "$tmp/empty"
expect 2 'no load cells and no camera' -- "$felds" report --set drops.drop2.recordings="$tmp/empty" \
  --out "$tmp/no"
mkdir -p "$tmp/broken"
printf 'not a recording\n' >"$tmp/broken/loadcells.txt"
expect 2 'loadcells.txt' -- "$felds" report --set drops.drop3.recordings="$tmp/broken" --out "$tmp/no"

cli_summary
