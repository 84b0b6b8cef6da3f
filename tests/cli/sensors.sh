#!/usr/bin/env bash
# CLI tests: felds synth drop, the recordings of a simulated drop.
. "$(dirname "$0")/common.sh"

d="$tmp/drop1"
expect 0 '' -- "$felds" synth drop --drop drop1 --frames 0:3 --video png --out "$d" --json
json_true '(.cameras | length) == 4 and all(.cameras[]; .frames == 3) and .t_release_s == 2
           and .t_impact_s > 2 and .outcome == "docked" and .loadcell_samples > 1000
           and (.cameras[2].probe_frames == 3) and (.flash_s - 2.05 | fabs) < 1e-12'
for c in photron_1 photron_2 gopro_1 gopro_2; do
  n=$(ls "$d/cameras/$c/frames" | wc -l)
  if [ "$n" -eq 3 ]; then ok; else ko "$c: $n frames, expected 3"; fi
  if grep -q '^P:' "$d/cameras/$c/camera.yaml"; then ok; else ko "$c: camera.yaml without P"; fi
  if [ "$(head -1 "$d/cameras/$c/truth.csv")" = 'frame,t_s,u_px,v_px,radius_px,x_m,y_m,z_m' ]; then
    ok; else ko "$c: truth.csv header"; fi
done
if [ "$(head -1 "$d/loadcells.txt" | tr -d '\t')" = 'LabVIEW Measurement' ]; then ok; else ko "LabVIEW header"; fi
# a second recording into the folder replaces the first's media whole: fewer frames leave no
# stale ones, a video leaves no frames/ beside it
cp -r "$d" "$tmp/again" && touch "$tmp/again/cameras/photron_1/frames/notes.txt"
expect 0 '' -- "$felds" synth drop --drop drop1 --frames 0:2 --video png --out "$tmp/again" --quiet
if [ "$(ls "$tmp/again/cameras/gopro_1/frames" | wc -l)" -eq 2 ]; then ok; else ko "stale frames kept"; fi
expect 0 '' -- "$felds" synth drop --drop drop1 --frames 0:2 --out "$tmp/again" --quiet
if [ ! -e "$tmp/again/cameras/gopro_1/frames" ] && [ -s "$tmp/again/cameras/gopro_1/video.mkv" ] &&
   [ -e "$tmp/again/cameras/photron_1/frames/notes.txt" ]; then ok; else ko "the old frames/ beside the video"; fi
if [ "$(head -1 "$d/trajectory.csv")" = 't_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s' ]; then ok; else ko "trajectory header"; fi
if jq -e '.cells == 3 and (.frequencies_hz | length) == 2 and .t_impact_s > 2' \
     "$d/loadcells_truth.json" >/dev/null; then ok; else ko "loadcells_truth.json"; fi

# the load cells analysed: the events where the simulation put them (within two samples)
expect 0 '' -- "$felds" loadcell analyse "$d/loadcells.txt" --out "$tmp/lc" --json
cp "$tmp/out" "$tmp/analysis.json"
t_rel=$(jq .t_release_s "$d/loadcells_truth.json"); t_imp=$(jq .t_impact_s "$d/loadcells_truth.json")
# against the SEC's modes as two bodies (the magnet off the axis): the first heaves, and the
# rocking near 30 Hz, which the sum cancels, shows in the cells that it moves
expect 0 '' -- "$felds" sec modes --out "$tmp/modes" --json
f0=$(jq '.body_frequencies_hz[0]' "$tmp/out"); xi0=$(jq '.body_damping_ratios[0]' "$tmp/out")
f_rock=$(jq '.rocking_frequencies_hz | max_by(if . < 40 then . else 0 end)' "$tmp/out")
cp "$tmp/analysis.json" "$tmp/out"
json_true "(.events.release.t - $t_rel | fabs) < 2 / .sample_rate and (.events.impact.t - $t_imp | fabs) < 2 / .sample_rate
           and (.events.deceleration.t - 6.74 | fabs) < 2 / .sample_rate and .sample_rate == 4950
           and (.spectrum.peaks_hz[0] - $f0 | fabs) < 0.1 and (.cells | length) == 3
           and (.damping.ratio / $xi0 - 1 | fabs) < 0.05 and .energy.impact_speed_m_s > 0.1
           and (.cells[1].peaks_hz | any(. - $f_rock | fabs < 0.7)) and .beats.in_phase == false"
for f in loadcell_sum.csv loadcell_spectrum.csv loadcell_series.png loadcell_spectrum.png loadcell_envelope.png; do
  if [ -s "$tmp/lc/$f" ]; then ok; else ko "loadcell analyse did not write $f"; fi
done
expect 0 'release +1\.9999' -- "$felds" loadcell analyse "$d/loadcells.txt" --taper hann --zero-pad 8
printf 't_s;F [N]\n0,0;1,5\n0,001;1,5\n0,001;2\n' >"$tmp/back.csv"
expect 2 'back.csv:4: column 1: the time does not increase' -- "$felds" loadcell analyse "$tmp/back.csv"
awk 'BEGIN { print "t_s,F_N"; for (i = 0; i < 20; i++) printf "%.3f,1\n", i / 1000 }' >"$tmp/short.csv"
# a constant record is analysed and drawn (PLplot ended the process on its flat range)
awk 'BEGIN {print "t_s,F_N"; for (i = 0; i < 5000; i++) printf "%.6f,1\n", i / 4950}' >"$tmp/const.csv"
expect 0 '' -- "$felds" loadcell analyse "$tmp/const.csv" --out "$tmp/const" --json
expect 2 'lies outside the recording' -- "$felds" loadcell analyse "$tmp/const.csv" --window 10:11
expect 2 'is a folder, not a file' -- "$felds" loadcell analyse "$tmp"
if [ -s "$tmp/const/loadcell_spectrum.png" ] && [ -z "$(find "$tmp/const" -name '*.tmp.*')" ]; then ok; else ko "a constant record's figures"; fi
expect 2 'short.csv: a recording to analyse needs 0.5 s' -- "$felds" loadcell analyse "$tmp/short.csv"
awk 'BEGIN { print "t_s,F [lbf]"; for (i = 0; i < 1000; i++) printf "%.3f,1\n", i / 1000 }' >"$tmp/lbf.csv"
expect 2 "unit 'lbf'" -- "$felds" loadcell analyse "$tmp/lbf.csv"
expect 2 'taper: rectangular, hann or flattop' -- "$felds" loadcell analyse "$d/loadcells.txt" --taper kaiser
expect 2 'window: T1 must be after T0' -- "$felds" loadcell analyse "$d/loadcells.txt" --window 3:2
expect 2 'needs one RECORDING' -- "$felds" loadcell analyse
expect 2 'cannot open' -- "$felds" loadcell analyse "$tmp/none.txt"

# the same frames for one thread and for two
OMP_NUM_THREADS=1 "$felds" synth drop --drop drop1 --frames 1:3 --video png --out "$tmp/one" --quiet >/dev/null
OMP_NUM_THREADS=2 "$felds" synth drop --drop drop1 --frames 1:3 --video png --out "$tmp/two" --quiet >/dev/null
if diff -r "$tmp/one/cameras" "$tmp/two/cameras" >/dev/null; then ok; else ko "frames differ with the thread count"; fi
if cmp -s "$tmp/one/cameras/gopro_1/frames/000000.png" "$d/cameras/gopro_1/frames/000001.png"; then
  ok; else ko "a frame differs when the clip starts elsewhere"; fi

# a lossless video and the Italian LabVIEW's decimal comma
expect 0 'video.mkv' -- "$felds" synth drop --duration 0.01 --decimal-comma --out "$tmp/mkv"
if grep -q "$(printf 'Decimal_Separator\t,')" "$tmp/mkv/loadcells.txt"; then ok; else ko "decimal comma"; fi

# a campaign: one folder per drop and the experiment that points at them
expect 0 '' -- "$felds" synth campaign --frames 0:1 --video png --out "$tmp/camp" --json
json_true '(.drops | length) == 5 and .drops[0].outcome == "docked" and .drops[3].outcome == "stall"
           and all(.drops[]; .cameras == 4)'
expect 0 '5 drops, 4 cameras' -- "$felds" config check "$tmp/camp/campaign.yaml"
if grep -q 'recordings: "drop4"' "$tmp/camp/campaign.yaml" && [ -s "$tmp/camp/drop4/loadcells.txt" ]; then
  ok; else ko "the campaign file does not point at drop4's recordings"; fi
expect 2 'drops.drop2.compression' -- "$felds" synth campaign --set drops.drop2.compression=-1mm --out "$tmp/bad"

# refused before anything is written
expect 2 "--frames: expected 2 values separated by ':'" -- "$felds" synth drop --frames 5 --out "$tmp/bad"
# a recording lasts at most the microgravity: 1e4 s once ran for hours, 1e18 s wrote 0 frames
expect 2 'within the microgravity' -- "$felds" synth drop --duration 1e4 --out "$tmp/long"
expect 2 'within the microgravity' -- "$felds" synth drop --duration 1e18 --out "$tmp/long"
expect 2 '0 <= A < B' -- "$felds" synth drop --frames 3:2 --out "$tmp/bad"
expect 2 'mkv, mp4 or png' -- "$felds" synth drop --video avi --out "$tmp/bad"
expect 2 'exclude each other' -- "$felds" synth drop --frames 0:2 --duration 1s --out "$tmp/bad"
expect 2 'cameras.photron_1.width: must be between 1 and 16384' -- "$felds" synth drop --set cameras.photron_1.width=20000 --out "$tmp/bad"
expect 2 'cameras.photron_1.exposure: must not be longer than a frame' -- "$felds" synth drop --set cameras.photron_1.exposure=2ms --out "$tmp/bad"
# a rolling shutter reads its rows within a frame
expect 0 'readout: 8 ms' -- "$felds" config show --set cameras.gopro_1.readout=8ms
expect 2 'cameras.gopro_1.readout: must not be longer than a frame' -- "$felds" synth drop --set cameras.gopro_1.readout=20ms --out "$tmp/bad"
expect 2 'cameras.cam9.x: a camera needs' -- "$felds" synth drop --set cameras.cam9.fps=10 --out "$tmp/bad"
expect 2 'cameras.gopro_1: the lens distortion' -- "$felds" synth drop --set cameras.gopro_1.k1=-0.5 --out "$tmp/bad"
expect 2 'drops.drop1.load_cell_rate: 1e\+09 Hz' -- "$felds" synth drop --drop drop1 --set drops.drop1.load_cell_rate=1e9 --out "$tmp/bad"
expect 2 "unit 'kg'" -- "$felds" synth drop --set cameras.gopro_1.exposure=2kg --out "$tmp/bad"
expect 2 'synth' -- "$felds" synth film
mkdir "$tmp/locked"
flock "$tmp/locked" sleep 4 &
sleep 0.5
expect 2 'in use by another felds run' -- "$felds" synth drop --frames 0:1 --out "$tmp/locked"
if [ "$(grep -c 'felds: error' "$tmp/err")" -eq 1 ]; then ok; else ko "a held folder said twice"; fi
wait

cli_summary
