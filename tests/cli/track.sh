#!/usr/bin/env bash
# CLI tests: felds track, on recordings of a simulated drop (felds synth) and on bad input.
. "$(dirname "$0")/common.sh"

# the Photrons see the probe rise to the magnet from 3.45 s (frames 1450 on: 2 s + k ms)
d="$tmp/drop"
expect 0 '' -- "$felds" synth drop --drop drop1 --frames 1450:1520 --out "$d" --json
p1="$d/cameras/photron_1" p2="$d/cameras/photron_2"
expect 0 '' -- "$felds" track detect "$p1/video.mkv" --t0 3.45 --radius 20:80 --out "$tmp/a.csv" --json
json_true '.frames == 70 and .detected == 70 and .tracked >= 68 and .fps_processed > 0'
if [ "$(head -1 "$tmp/a.csv")" = 'frame,t_s,u_px,v_px,radius_px,score,partial,sigma_px' ]; then ok; else ko "detections header"; fi
expect 0 '' -- "$felds" track detect "$p2/video.mkv" --t0 3.45 --radius 20:80 --preview 10 --out "$tmp/b.csv" --json
json_true '.detected == 70 and (.preview | endswith("b_preview.png"))'
# a rolling shutter's readout times each detection by its centre's row: t + T v / (rows - 1)
expect 0 '' -- "$felds" track detect "$p1/video.mkv" --t0 3.45 --radius 20:80 --readout 0.5ms --out "$tmp/rolling.csv"
paste -d, <(tail -n +2 "$tmp/a.csv") <(tail -n +2 "$tmp/rolling.csv") |
  awk -F, '{ d = $10 - $2 - 0.5e-3 * $4 / 511; worst = d > worst ? d : -d > worst ? -d : worst; n++ }
           END { exit !(n == 70 && worst < 1e-9) }' && ok || ko "the rows' times of a rolling shutter"
if [ -s "$tmp/b_preview.png" ]; then ok; else ko "no preview"; fi
# against the truth: the projected centre is within 0.3 px of the silhouette's (perspective)
paste -d, <(tail -n +2 "$tmp/a.csv") <(tail -n +2 "$p1/truth.csv") |
  awk -F, '{ du = $3 - $11; dv = $4 - $12; s += du * du + dv * dv; n++ }
           END { exit !(n == 70 && sqrt(s / n) < 0.3) }' && ok || ko "detections against truth.csv"

# calibration from the target, then the path in 3-D against the truth (within 1 mm)
expect 0 '' -- "$felds" track calibrate "$p1/calibration.csv" --size 512x512 --out "$tmp/a.yaml" --json
json_true '.rms_px < 0.5 and .points == 67 and (.P | length) == 3 and (.position_m[0] - 0.4 | fabs) < 0.002'
expect 0 'reprojection rms' -- "$felds" track calibrate "$p2/calibration.csv" --size 512x512 --out "$tmp/b.yaml"
expect 0 '' -- "$felds" track triangulate --camera "$tmp/a.yaml" --detections "$tmp/a.csv" \
  --camera "$tmp/b.yaml" --detections "$tmp/b.csv" --out "$tmp/path.csv" --json
json_true '.points == 70 and .median_err_m < 2e-4'
paste -d, <(tail -n +2 "$tmp/path.csv") <(tail -n +2 "$p1/truth.csv") |
  awk -F, '{ dx = $2 - $13; dy = $3 - $14; dz = $4 - $15; s += dx * dx + dy * dy + dz * dz; n++ }
           END { exit !(n == 70 && sqrt(s / n) < 1e-3) }' && ok || ko "3-D path against truth.csv"
# err_m covers the truth as stated: 95 % of the points within 2 err_m of it, and err_m no
# more than twice the actual rms (an honest error, not a wide one)
paste -d, <(tail -n +2 "$tmp/path.csv") <(tail -n +2 "$p1/truth.csv") |
  awk -F, '{ dx = $2 - $13; dy = $3 - $14; dz = $4 - $15; d2 = dx * dx + dy * dy + dz * dz
             n++; inside += d2 <= 4 * $5 * $5; s += d2; e += $5 * $5 }
           END { exit !(inside >= 0.95 * n && e <= 4 * s) }' && ok || ko "err_m against the truth"
# the files as other programs write them: the target tab-separated in millimetres, the
# detections with semicolons and only frame, u, v (timed by the camera's clock), both with
# decimal commas as a spreadsheet set to them writes: the same path
awk -F, 'NR == 1 { print "x_mm\ty_mm\tz_mm\tu_px\tv_px"; next }
         { printf "%.10g\t%.10g\t%.10g\t%s\t%s\n", 1e3 * $1, 1e3 * $2, 1e3 * $3, $4, $5 }' \
  "$p1/calibration.csv" | sed 's/\./,/g' >"$tmp/target.tsv"
expect 0 '' -- "$felds" track calibrate "$tmp/target.tsv" --size 512x512 --out "$tmp/a2.yaml" --json
json_true '.rms_px < 0.5 and .points == 67 and (.position_m[0] - 0.4 | fabs) < 0.002'
# (the camera's frames counted from its start, at the fps its file now gives)
for c in a b; do
  awk -F, 'NR == 1 { print "frame;u_px;v_px"; next } { print $1 + 3450 ";" $3 ";" $4 }' \
    "$tmp/$c.csv" | sed 's/\./,/g' >"$tmp/$c.txt"
  sed 's/^fps: 0$/fps: 1000/' "$tmp/$c.yaml" >"$tmp/${c}1000.yaml"
done
expect 2 'detections without t_s need the camera.s frame rate' -- "$felds" track triangulate \
  --camera "$tmp/a.yaml" --detections "$tmp/a.txt" --camera "$tmp/b.yaml" \
  --detections "$tmp/b.txt" --out "$tmp/path2.csv"
expect 0 '' -- "$felds" track triangulate --camera "$tmp/a1000.yaml" --detections "$tmp/a.txt" \
  --camera "$tmp/b1000.yaml" --detections "$tmp/b.txt" --out "$tmp/path2.csv" --json
paste -d, <(tail -n +2 "$tmp/path.csv") <(tail -n +2 "$tmp/path2.csv") |
  awk -F, '{ d = ($1 - $8) ^ 2 + ($2 - $9) ^ 2 + ($3 - $10) ^ 2 + ($4 - $11) ^ 2; m = d > m ? d : m; n++ }
           END { exit !(n == 70 && m < 1e-18) }' && ok || ko "a path from frame;u_px;v_px files"

# smoothing and the deceleration (the magnet's pull, here: the probe speeds up)
expect 0 '' -- "$felds" track smooth "$tmp/path.csv" --method savgol --window 15 --order 2 --out "$tmp/s.csv"
if [ "$(head -1 "$tmp/s.csv")" = 't_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,ax_m_s2,ay_m_s2,az_m_s2' ]; then
  ok; else ko "smooth header"; fi
for f in s_position.png s_velocity.png s_acceleration.png path_path.png; do
  if [ -s "$tmp/$f" ]; then ok; else ko "no figure $f"; fi
done
# the path stays on the axis: no bend; a drift that bends at 180 mm: found there
expect 0 'no bend' -- "$felds" track lateral "$tmp/path.csv"
awk 'BEGIN { print "t_s,x_m,y_m,z_m"; for (i = 0; i < 200; i++) { z = 0.3 - 0.0012 * i;
             x = z > 0.18 ? 0.002 * (0.3 - z) / 0.12 : 0.002 + 0.02 * (0.18 - z);
             printf "%g,%.9f,0,%.9f\n", i * 0.005, x, z } }' >"$tmp/bend.csv"
expect 0 '' -- "$felds" track lateral "$tmp/bend.csv" --out "$tmp/bend.png" --json
json_true '.found and (.bend_height_m - 0.18 | fabs) < 1e-6 and (.slope_after + 0.02 | fabs) < 1e-6'
if [ -s "$tmp/bend.png" ]; then ok; else ko "no lateral figure"; fi
expect 0 '' -- "$felds" track friction "$tmp/path.csv" --from 3.46 --to 3.51 --mass 218g --json
json_true '.samples == 51 and .accel_fit < 0 and .force_err > 0 and .accel_time_avg < 0'

# the flash, in frame 50 of the Photrons (2.05 s, half of that frame's exposure)
f="$tmp/flash"
expect 0 '' -- "$felds" synth drop --drop drop1 --frames 44:58 --video png --out "$f"
expect 0 '' -- "$felds" track flash "$f/cameras/photron_1/frames" --fps 1000 --t0 2.044 --exposure 0.5ms --json
json_true '.frame == 6 and .frames_lit == 8 and (.onset_s - 2.05 | fabs) < 5e-6'

# a rolling shutter's flash, in frames written here (perl): 60 rows read out over 6 ms, each
# exposed for 4 ms, 100 frames/s, the flash at 0.2023 s, so that frame 20's rows are lit in
# part by 0.43 to 0.99 of it; read by its rows, the onset comes back within microseconds,
# where the frame's mean share (as a global shutter's) puts it 2.8 ms early
rs="$tmp/rolling"
mkdir -p "$rs"
perl -e 'my ($dir, $e, $step, $tf) = ($ARGV[0], 4e-3, 6e-3 / 59, 0.2023);
  for my $k (0 .. 39) {
    open(my $out, ">", sprintf("%s/frame_%04d.pgm", $dir, $k)) or die;
    binmode $out; print $out "P5\n80 60\n255\n";
    for my $r (0 .. 59) {
      my $lit = ($k / 100 + $e / 2 + $r * $step - $tf) / $e;
      $lit = $lit < 0 ? 0 : $lit > 1 ? 1 : $lit; $lit = 0 if $k >= 30;
      print $out chr(int(50 + 30 * $lit + 0.5)) x 80;
    }
    close $out;
  }' "$rs"
expect 0 '' -- "$felds" track flash "$rs" --fps 100 --exposure 4ms --readout 6ms --json
json_true '.frame == 20 and (.onset_s - 0.2023 | fabs) < 3 * .sigma_s and .sigma_s < 3e-5'
expect 0 '' -- "$felds" track flash "$rs" --fps 100 --exposure 4ms --json
json_true '.onset_s < 0.2013'
expect 2 '--readout needs --exposure' -- "$felds" track flash "$rs" --fps 100 --readout 6ms
expect 2 '--readout: must be > 0' -- "$felds" track flash "$rs" --fps 100 --exposure 4ms --readout 0

# bad input: a clear message and exit 2
expect 2 'needs --fps|give a frame rate' -- "$felds" track flash "$f/cameras/photron_1/frames"
expect 2 'cannot open|No such file' -- "$felds" track detect "$tmp/none.mkv" --out "$tmp/x.csv"
echo hello >"$tmp/text.mp4"
expect 2 'cannot read the video' -- "$felds" track detect "$tmp/text.mp4" --out "$tmp/x.csv"
expect 2 "--radius: expected 2 values separated by ':'" -- "$felds" track detect "$p1/video.mkv" --radius 20 --out "$tmp/x.csv"
expect 2 "--min-score: must be <= 1 .got '2'." -- "$felds" track detect "$p1/video.mkv" --min-score 2 --out "$tmp/x.csv"
# an output that is an input is refused, and the input kept (the CSV once replaced the video)
cp "$p1/calibration.csv" "$tmp/points.csv"
size=$(stat -c %s "$p1/video.mkv")
expect 2 'is the input .* too' -- "$felds" track detect "$p1/video.mkv" --out "$p1/video.mkv"
expect 2 'is the input .* too' -- "$felds" track calibrate "$tmp/points.csv" --size 512x512 --out "$tmp/points.csv"
if [ "$(stat -c %s "$p1/video.mkv")" = "$size" ] && cmp -s "$tmp/points.csv" "$p1/calibration.csv"; then ok; else ko "an input was written over"; fi
# points no camera could have seen make no camera (it wrote rms inf, fx 0, fy < 0, exit 0)
awk 'BEGIN {srand(3); print "x_m,y_m,z_m,u_px,v_px"; for (i = 0; i < 20; i++)
  printf "%g,%g,%g,%g,%g\n", rand() * 0.1, rand() * 0.1, rand() * 0.1, rand() * 512, rand() * 512}' >"$tmp/random.csv"
for lens in k1k2 none; do
  expect 2 'the points do not make a camera' -- "$felds" track calibrate "$tmp/random.csv" --size 512x512 --lens $lens --out "$tmp/random.yaml"
done
expect 2 'the radii must satisfy' -- "$felds" track detect "$p1/video.mkv" --radius 50:20 --out "$tmp/x.csv"
expect 2 'needs --out' -- "$felds" track detect "$p1/video.mkv"
printf 'x_m,y_m,z_m,u_px\n0,0,0,1\n1,1,1,2\n' >"$tmp/short.csv"
expect 2 "short.csv:1: no column 'v_px'" -- "$felds" track calibrate "$tmp/short.csv" --size 512x512 --out "$tmp/c.yaml"
awk -F, 'NR == 1 || $3 == 0.01' "$p1/calibration.csv" >"$tmp/flat.csv"
expect 2 'in a plane or a line' -- "$felds" track calibrate "$tmp/flat.csv" --size 512x512 --out "$tmp/c.yaml"
expect 2 '--size: expected WIDTHxHEIGHT in pixels' -- "$felds" track calibrate "$p1/calibration.csv" --size 512 --out "$tmp/c.yaml"
grep -v '^K:\|^  - \[1' "$tmp/a.yaml" >"$tmp/noK.yaml"
expect 2 'noK.yaml.*K' -- "$felds" track triangulate --camera "$tmp/noK.yaml" --detections "$tmp/a.csv" \
  --camera "$tmp/b.yaml" --detections "$tmp/b.csv" --out "$tmp/y.csv"
expect 2 'two or more --camera' -- "$felds" track triangulate --camera "$tmp/a.yaml" --detections "$tmp/a.csv" --out "$tmp/y.csv"
# a GoPro's camera with a Photron's detections (100 against 1000 fps) is refused, not paired
expect 2 'camera 1 films at 100 fps, its detections at 1000 fps' -- "$felds" track triangulate \
  --camera "$d/cameras/gopro_1/camera.yaml" --detections "$tmp/a.csv" --camera "$tmp/b.yaml" \
  --detections "$tmp/b.csv" --out "$tmp/y.csv"
awk -F, 'BEGIN {OFS = ","} NR > 1 {$3 += 600} {print}' "$tmp/a.csv" >"$tmp/wide.csv"
expect 2 "camera 1's detection at .* lies outside its 512 x 512 image" -- "$felds" track triangulate \
  --camera "$tmp/a.yaml" --detections "$tmp/wide.csv" --camera "$tmp/b.yaml" --detections "$tmp/b.csv" --out "$tmp/y.csv"
printf 'frame,t_s,u_px,v_px,radius_px,score\n0,1,2,3,4,1\n1,0.5,2,3,4,1\n' >"$tmp/back.csv"
expect 2 'back.csv:3.*times must increase' -- "$felds" track triangulate --camera "$tmp/a.yaml" \
  --detections "$tmp/back.csv" --camera "$tmp/b.yaml" --detections "$tmp/b.csv" --out "$tmp/y.csv"
printf 'frame,t_s,u_px,v_px,radius_px,score\n0,1,2,3,4,1\n1.5,2,2,3,4,1\n' >"$tmp/half.csv"
expect 2 'half.csv:3: frame: a frame is a whole number' -- "$felds" track triangulate \
  --camera "$tmp/a.yaml" --detections "$tmp/half.csv" --camera "$tmp/b.yaml" \
  --detections "$tmp/b.csv" --out "$tmp/y.csv"
expect 2 'window must be odd' -- "$felds" track smooth "$tmp/path.csv" --method savgol --window 4 --out "$tmp/z.csv"
expect 2 'method: moving, repeated or savgol' -- "$felds" track smooth "$tmp/path.csv" --method spline --window 5 --out "$tmp/z.csv"
expect 2 'needs --from, --to and --mass' -- "$felds" track friction "$tmp/path.csv" --from 3.46
expect 2 'preview 999: the input has 70 frames' -- "$felds" track detect "$p1/video.mkv" --radius 20:80 --preview 999 --out "$tmp/pv.csv"
if [ ! -e "$tmp/pv_preview.png" ]; then ok; else ko "a refused detect left its preview"; fi

cli_summary
