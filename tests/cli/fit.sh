#!/usr/bin/env bash
# CLI tests: felds fit, on paths of known truth (a flight flown with other values, and the
# same through the cameras and the tracking) and on bad input.
. "$(dirname "$0")/common.sh"

# drop 1 flown with the thesis's pull (1.33 times the model's) and 6 mN of friction
expect 0 '' -- "$felds" fly --drop drop1 --set magnet.force_scale=1.33 --set tether.friction=6mN \
  --trajectory "$tmp/t.csv" --json
expect 0 '' -- "$felds" fit --drop drop1 --trajectory "$tmp/t.csv" --free scale,friction,speed \
  --out "$tmp/fit" --json
json_true '.converged and .points > 1500 and .rms_residual_m < 1e-5 and .outcome == "docked"
  and (.parameters.scale.value - 1.33 | fabs) < 1e-4 and (.parameters.friction.value - 0.006 | fabs) < 1e-6
  and (.parameters.speed.value - 0.2256 | fabs) < 1e-4 and .parameters.scale.initial == 1
  and (.correlation | length) == 3 and (.warnings | length) == 0'
if [ "$(head -1 "$tmp/fit/fit.csv")" = 't_s,x_m,y_m,z_m,fit_x_m,fit_y_m,fit_z_m,fit_vx_m_s,fit_vy_m_s,fit_vz_m_s,vz_m_s' ]; then
  ok; else ko "fit.csv header"; fi
for f in fit_position.png fit_velocity.png fit_residual.png; do
  if [ -s "$tmp/fit/$f" ]; then ok; else ko "no figure $f"; fi
done
# along the axis the lateral friction never acts: said, not made up
expect 0 'warning: lateral_friction is not identifiable' -- "$felds" fit --drop drop1 \
  --set tether.friction=6mN --trajectory "$tmp/t.csv" --free scale,lateral_friction
expect 0 '' -- "$felds" fit --drop drop1 --set tether.friction=6mN --trajectory "$tmp/t.csv" \
  --free scale,lateral_friction --json
json_true '(.warnings | length) == 1 and .parameters.lateral_friction.identifiable == false
  and .parameters.lateral_friction.stderr == null'
# a window, and the path's clock 2 s ahead of the flight's
awk -F, 'NR == 1 { print; next } { $1 += 2; print }' OFS=, "$tmp/t.csv" >"$tmp/t2.csv"
expect 0 '' -- "$felds" fit --drop drop1 --set magnet.force_scale=1.33 --set tether.friction=6mN \
  --trajectory "$tmp/t2.csv" --launch-time 1.995 --free launch_time --window 2.5:3.4 --json
json_true '(.parameters.launch_time.value - 2 | fabs) < 1e-6 and .points == 901'

# through the cameras: drop 1 filmed by the Photrons near the magnet, tracked, triangulated
d="$tmp/drop"
expect 0 '' -- "$felds" synth drop --drop drop1 --set magnet.force_scale=1.33 --frames 1150:1560 \
  --out "$d" --json
for c in 1 2; do
  p="$d/cameras/photron_$c"
  expect 0 '' -- "$felds" track detect "$p/video.mkv" --t0 3.15 --radius 20:80 --out "$tmp/d$c.csv"
  expect 0 '' -- "$felds" track calibrate "$p/calibration.csv" --size 512x512 --out "$tmp/c$c.yaml"
done
for r in 0 25mm; do
  expect 0 '' -- "$felds" track triangulate --camera "$tmp/c1.yaml" --detections "$tmp/d1.csv" \
    --camera "$tmp/c2.yaml" --detections "$tmp/d2.csv" $([ $r = 0 ] || echo --probe-radius $r) \
    --out "$tmp/path_$r.csv"
done
# taken for points, the probe's silhouettes stretch the path by 0.4 % about the cameras' axes,
# and the pull comes out 0.6 % strong; as a sphere's, 0.2 %, and the path 3 times closer
expect 0 '' -- "$felds" fit --drop drop1 --trajectory "$tmp/path_0.csv" --launch-time 2 --free scale --json
json_true '.points == 410 and (.parameters.scale.value - 1.338 | fabs) < 0.004 and .rms_residual_m > 5e-5'
expect 0 '' -- "$felds" fit --drop drop1 --trajectory "$tmp/path_25mm.csv" --launch-time 2 --free scale --json
json_true '.points == 410 and (.parameters.scale.value - 1.33 | fabs) < 0.004 and .rms_residual_m < 3e-5'

# bad input
expect 2 "'nonsense' is not a value" -- "$felds" fit --trajectory "$tmp/t.csv" --free scale,nonsense
expect 2 "--free: 'scale' is given twice" -- "$felds" fit --trajectory "$tmp/t.csv" --free scale,friction,scale
# a path with a row twice, or a place no drop reaches, is refused at its row (both were fitted)
awk -F, 'NR == 3 {print; print; next} {print}' "$tmp/t.csv" >"$tmp/twice.csv"
expect 2 'twice.csv: row 3: the times must increase' -- "$felds" fit --trajectory "$tmp/twice.csv" --free scale
awk -F, 'BEGIN {OFS = ","} NR == 5 {$4 = 1e6} {print}' "$tmp/t.csv" >"$tmp/far.csv"
expect 2 'far.csv: row 4: .* m is beyond 1000 m' -- "$felds" fit --trajectory "$tmp/far.csv" --free scale
expect 2 'needs --trajectory' -- "$felds" fit --free scale
expect 2 'needs --free' -- "$felds" fit --trajectory "$tmp/t.csv"
expect 2 'T1 must be after T0' -- "$felds" fit --trajectory "$tmp/t.csv" --free scale --window 3:2
expect 2 'jams' -- "$felds" fit --drop drop1 --trajectory "$tmp/t.csv" --free jam_mu --out "$tmp/no"
expect 2 'replaces' -- "$felds" fit --trajectory "$tmp/t.csv" --free friction_curve,friction
expect 2 'too few' -- "$felds" fit --trajectory "$tmp/t.csv" --free scale --window 9:10
expect 2 'missing.csv' -- "$felds" fit --trajectory "$tmp/missing.csv" --free scale --out "$tmp/no"
printf 't_s,x_m,y_m,z_m\n0,0,0,0.3\n0.001,0,zero,0.3\n' >"$tmp/bad.csv"
expect 2 'bad.csv:3' -- "$felds" fit --trajectory "$tmp/bad.csv" --free scale
# a stalled drop's jam is there to fit
expect 0 '' -- "$felds" fly --drop drop4 --trajectory "$tmp/t4.csv"
expect 0 '' -- "$felds" fit --drop drop4 --trajectory "$tmp/t4.csv" --free jam_start,jam_mu --json
json_true '.converged and .outcome == "stall" and .rms_residual_m < 1e-5'

cli_summary
