#!/usr/bin/env bash
# CLI tests: fields and forces, reach, coil comparison, field maps, force tables.
. "$(dirname "$0")/common.sh"

# The bare coil, whose fields and forces are exact (the built-in magnet is its pot core).
"$felds" config show --set magnet.model=coil >"$tmp/coil.yaml"
coil=$tmp/coil.yaml

# a saved experiment keeps what was derived as a comment: edited, it derives again
expect 0 '' -- "$felds" field --set magnet.model=coil --set magnet.coil.turns=2200 --at 0,0,5cm --json
cp "$tmp/out" "$tmp/builtin-2200.json"
expect 0 '' -- "$felds" field "$coil" --set magnet.coil.turns=2200 --at 0,0,5cm --json
if cmp -s "$tmp/out" "$tmp/builtin-2200.json"; then ok; else ko "the saved experiment kept the derived length"; fi
if grep -q '^    # length: 26.4 mm  (derived)$' "$coil"; then ok; else ko "config show writes the derived length as a value"; fi

# no NaN or infinity that the user did not ask for: a point 1e300 m away has a field that
# underflows to 0, a permeability of 1e200 is refused by either door
expect 0 '' -- "$felds" field "$coil" --at 1e300,0,0 --at 1e200,1e200,1e200 --json
json_true '[.points[].B[]] | all(. == 0)'
expect 2 'probe.mu_r: must be between 1 and 1e7' -- "$felds" force "$coil" --set probe.mu_r=1e200 --at 0,0,5cm
expect 2 'mu-r must be between 1 and' -- "$felds" force "$coil" --mu-r 1e200 --sphere 25mm --at 0,0,5cm

# figures of nothing (a magnet without current) are drawn, not left half-written: PLplot
# ended the process on their empty ranges and left *.png.tmp.* behind
expect 0 '' -- "$felds" reach "$coil" --set magnet.supply.current=0 --out "$tmp/reach0" --json
expect 0 '' -- "$felds" field "$coil" --set magnet.supply.current=0 --map --out "$tmp/map0" --json
if [ -s "$tmp/reach0/reach_axis.png" ] && [ -s "$tmp/map0/field_map.png" ] &&
   [ -z "$(find "$tmp/reach0" "$tmp/map0" -name '*.tmp.*')" ]; then ok; else ko "figures of a magnet without current"; fi

# --- fields and forces ---
expect 0 '' -- "$felds" field --loop 1 --current 1 --at 1,0,1 --json
json_true '(.points[0].H[0] - 0.0910 | fabs) < 5e-4 and (.points[0].H[2] - 0.0768 | fabs) < 5e-4'
expect 0 '' -- "$felds" field --coil 20mm,35mm,26.4mm --turns 1100 --current 1.0625737898465166 --at 0,0,0 --json
json_true '(.points[0].B[2] - 0.024428026045 | fabs) < 1e-12'
expect 0 '' -- "$felds" field "$coil" --at 0,0,-13.2mm --at 0,0,5cm --json
json_true '(.points | length) == 2 and (.points[0].B[2] - 0.024428025 | fabs) < 1e-8'
# far away, on and off the axis, against 50 digits (tests/reference/coil_far_field.py): the
# exterior multipole series where the direct forms cancel (1.3e-3 at 1 km before it)
while read -r x z bx bz; do
  expect 0 '' -- "$felds" field --coil 0.02,0.035,0.0264 --turns 1100 --current 1.1 --at "$x,0,$z" --json
  json_true "(.points[0].B[0] - ($bx) | fabs) <= 1e-12 * ($bx | fabs) + 1e-12 * ($bz | fabs) and
             (.points[0].B[2] - ($bz) | fabs) <= 1e-12 * ($bz | fabs) + 1e-12 * ($bx | fabs)"
done <<'EOF'
0 10 0 5.892002562479600631e-10
6 8 4.242256876494490841e-10 2.7103589212370357757e-10
10 0 0 -2.9460489361346863117e-10
0 100 0 5.8920564803872560597e-13
60 80 4.2422808161961080273e-13 2.7103463584052642165e-13
100 0 0 -2.9460287167430528556e-13
0 1000 0 5.8920570195688708068e-16
600 800 4.2422810555927600367e-16 2.7103462327759520516e-16
1000 0 0 -2.9460285145499296992e-16
EOF
while read -r z fz; do
  expect 0 '' -- "$felds" force --coil 0.02,0.035,0.0264 --turns 1100 --current 1.1 --sphere 25mm --mu-r 1000 --at "0,0,$z" --json
  json_true "(.points[0].F[2] / ($fz) - 1 | fabs) <= 1e-12"
done <<'EOF'
1 -1.6214975881059395334e-10
10 -1.6224464520113399292e-17
100 -1.6224559126354189229e-24
1000 -1.6224560072388578728e-31
EOF
expect 2 "--at: expected 3 values separated by ','" -- "$felds" field --loop 1 --current 1 --at 1,2
expect 2 'give at least one point' -- "$felds" field --loop 1 --current 1
expect 2 "--loop: must be > 0 \\(got '-1'\\)" -- "$felds" field --loop -1 --current 1 --at 0,0,0
expect 2 'does not go with felds field' -- "$felds" field --sphere 1 --at 0,0,0
expect 0 '' -- "$felds" force --coil 20mm,35mm,26.4mm --turns 1100 --current 1.0626 --sphere 25mm --at 0,0,45mm --json
cp "$tmp/out" "$tmp/multipole.json"
expect 0 '' -- "$felds" force --coil 20mm,35mm,26.4mm --turns 1100 --current 1.0626 --sphere 25mm --at 0,0,45mm --model dipole --json
ratio=$(jq -n --slurpfile a "$tmp/multipole.json" --slurpfile b "$tmp/out" '$b[0].points[0].F[2] / $a[0].points[0].F[2]')
if jq -e -n "$ratio > 0.55 and $ratio < 0.7" >/dev/null; then ok; else ko "dipole/multipole ratio $ratio"; fi
expect 0 '' -- "$felds" force "$coil" --at 0,0,60mm --at 20mm,0,60mm --json
json_true '.points[0].F[2] < 0 and .points[1].F[0] < 0 and .points[0].saturated == false'
expect 2 'does not converge' -- "$felds" force "$coil" --at 27.5mm,0,20mm
expect 0 '' -- "$felds" force "$coil" --dipole 0.8 --moment-axis 1,0,0 --at 0,0,0.1 --json
json_true '(.points[0].torque | length) == 3 and .points[0].torque[1] < 0'
expect 2 'model must be multipole or dipole' -- "$felds" force --model exact --at 0,0,0.1
expect 2 "'-0.06,0.01,0.01' is not an option; a value that starts with '-' goes with its option" -- "$felds" field --at 0,0,1 --json -0.06,0.01,0.01
# the text shows every digit: the same double as the JSON
expect 0 '' -- "$felds" field "$coil" --at 0,0,5cm --json
bz=$(jq '.points[0].B[2]' "$tmp/out")
expect 0 '' -- "$felds" field "$coil" --at 0,0,5cm
if [ "$(awk 'NR == 2 {print $6}' "$tmp/out")" = "$bz" ]; then ok; else ko "text digits: $(awk 'NR == 2' "$tmp/out") against $bz"; fi

# --- points in bulk: --points FILE.csv or stdin, CSV out; the same numbers as --at ---
printf 'z_mm,x_mm,y_mm\n50,0,0\n30,10,2\n' >"$tmp/pts.csv"
expect 0 '' -- "$felds" field "$coil" --at 0,0,5cm --at 1cm,2mm,3cm --json
cp "$tmp/out" "$tmp/at.json"
expect 0 '' -- "$felds" field "$coil" --points "$tmp/pts.csv" --json
if cmp -s "$tmp/out" "$tmp/at.json"; then ok; else ko "--points JSON differs from --at"; fi
expect 0 '' -- "$felds" field "$coil" --points "$tmp/pts.csv" --out "$tmp/b.csv" --json
json_true '.points == 2 and .file != null'
if [ "$(head -1 "$tmp/b.csv")" = 'x_m,y_m,z_m,bx_T,by_T,bz_T,hx_A_m,hy_A_m,hz_A_m' ] &&
   [ "$(awk -F, 'NR == 2 {print $6}' "$tmp/b.csv")" = "$(jq '.points[0].B[2]' "$tmp/at.json")" ]; then ok; else ko "points CSV"; fi
printf '0 0 0.06\n0.02\t0\t0.06\n' | "$felds" force "$coil" --points - --out "$tmp/f.csv" --json >"$tmp/out" 2>"$tmp/err"
json_true '.points == 2'
if [ "$(head -1 "$tmp/f.csv")" = 'x_m,y_m,z_m,fx_N,fy_N,fz_N' ] && [ "$(grep -c . "$tmp/f.csv")" -eq 3 ]; then ok; else ko "force points CSV"; fi
printf 'x_m,y_m,z_m\n0,0,0.05\n0,0,oops\n' >"$tmp/bad-pts.csv"
expect 2 'bad-pts.csv:3: not a finite number: oops' -- "$felds" field "$coil" --points "$tmp/bad-pts.csv" --out "$tmp/bad-b.csv"
if [ ! -e "$tmp/bad-b.csv" ]; then ok; else ko "a refused --points wrote its CSV"; fi
printf 'x_m,z_m\n0,1\n' >"$tmp/bad-hdr.csv"
expect 2 'bad-hdr.csv:1: the header needs columns x, y and z' -- "$felds" field "$coil" --points "$tmp/bad-hdr.csv"
printf 'x_m,y_m,z_m\n0,0,20mm\n' >"$tmp/bad-pt.csv"
expect 2 'bad-pt.csv:2: not a finite number: 20mm' -- "$felds" force "$coil" --points "$tmp/bad-pt.csv"
printf 'x_m,y_m,z_m\n0.0275,0,0.02\n' >"$tmp/near.csv"
expect 2 'near.csv: point 1' -- "$felds" force "$coil" --points "$tmp/near.csv"
expect 2 '--out goes with --points' -- "$felds" field "$coil" --at 0,0,1 --out "$tmp/x.csv"
expect 2 'no points in it' -- "$felds" field "$coil" --points /dev/null

# --- reach, coil comparison, field maps ---
expect 0 '' -- "$felds" reach "$coil" --out "$tmp/reach" --json --step 4mm
json_true '(.axial_reach - 0.0317 | fabs) < 0.001 and .lateral_reach > 0.04 and (.files | length) == 4'
for f in reach_axis.csv reach_axis.png reach_contour.csv reach_contour.png; do
  if [ -s "$tmp/reach/$f" ]; then ok; else ko "reach did not write $f"; fi
done
expect 0 'stays below' -- "$felds" reach "$coil" --threshold 10N --out "$tmp/reach2" --step 5mm
expect 0 '' -- "$felds" reach "$coil" --dipole 0.8 --out "$tmp/reach3" --json --step 5mm
json_true '.axial_reach > 0.05'
expect 2 'does not go with felds reach' -- "$felds" reach --map
expect 2 "option '--at' does not go with felds reach" -- "$felds" reach --at 0,0,1
# the pot core as flown: its 15 mN reach within 10 % of where drop 2's path bent (5.5 cm,
# thesis §5.1.6), through the flight's force table; its field by the FEM, above the coil's
expect 0 '' -- "$felds" reach --out "$tmp/reach4" --json
json_true '(.axial_reach / 0.055 - 1 | fabs) < 0.1 and (.files | length) == 4'
expect 0 '' -- "$felds" force --at 0,0,60mm --json
json_true '.points[0].F[2] < -0.05 and .points[0].F[0] == 0'
expect 2 'outside the pot core.s force table' -- "$felds" force --at 0,0,50cm
# the table's edge, in metres or millimetres (0.026 and 0.026000000000000002 m): the same force
expect 0 '' -- "$felds" force --at 0,0,0.026 --json
cp "$tmp/out" "$tmp/edge.json"
expect 0 '' -- "$felds" force --at 0,0,26mm --json
if [ "$(jq '.points[0].F[2]' "$tmp/out")" = "$(jq '.points[0].F[2]' "$tmp/edge.json")" ]; then ok; else ko "the table's edge in m and mm"; fi
expect 2 'outside the pot core.s force table' -- "$felds" force --at 0,0,25.9mm
expect 2 'the experiment.s own probe' -- "$felds" force --dipole 0.8 --at 0,0,0.1
expect 0 '' -- "$felds" field --at 0,0,5cm --json
b_iron=$(jq '.points[0].B[2]' "$tmp/out")
expect 0 '' -- "$felds" field "$coil" --at 0,0,5cm --json
b_coil=$(jq '.points[0].B[2]' "$tmp/out")
if jq -e -n "$b_iron > 2 * $b_coil" >/dev/null; then ok; else ko "pot core $b_iron T vs coil $b_coil T"; fi
expect 0 '' -- "$felds" coil compare --out "$tmp/compare" --json
json_true '(.coils | length) == 3 and .coils[1].turns == 712 and (.coils[0].current / .coils[2].current - 1 | fabs) < 1e-3
           and .coils[1].axial_reach > .coils[0].axial_reach'
expect 2 'geometry' -- "$felds" coil compare --geometry 20mm
expect 0 '' -- "$felds" field --map --extent 40mm,60mm --step 2mm --out "$tmp/map" --json
json_true '.nx == 41 and (.files | length) == 2'
if [ "$(head -1 "$tmp/map/field_map.csv")" = 'x_m,z_m,bx_T,bz_T,b_T' ]; then ok; else ko "map CSV header"; fi
expect 2 'go with --map' -- "$felds" field --extent 1,1 --at 0,0,0

# --- force tables ---
expect 0 '' -- "$felds" table make --x-range 0:10mm --z-range 40mm:60mm --step 5mm --out "$tmp/table.csv" --json --quiet
json_true '.nx == 3 and .nz == 5 and .axisymmetric == true and .max_force > 0'
if [ "$(head -1 "$tmp/table.csv")" = 'x_m,z_m,fx_N,fz_N,truncation' ]; then ok; else ko "table header"; fi
expect 0 '' -- "$felds" table import "$tmp/table.csv" --scale 1.33 --out "$tmp/scaled.csv" --json
json_true '.nx == 3 and .nz == 5'
a=$(awk -F, 'NR==2{print $4}' "$tmp/table.csv"); b=$(awk -F, 'NR==2{print $4}' "$tmp/scaled.csv")
if jq -e -n "($b / $a - 1.33 | fabs) < 1e-9" >/dev/null; then ok; else ko "scale: $a -> $b"; fi
printf '0,10\n0,10\n' >"$tmp/X"; printf '0,0\n5,5\n' >"$tmp/Y"; printf '1,2\n3,4\n' >"$tmp/FX"; printf '0,0\n0,0\n' >"$tmp/FY"
expect 0 '2 x 2 points' -- "$felds" table import --matrices "$tmp/X,$tmp/Y,$tmp/FX,$tmp/FY" --length-unit mm --out "$tmp/m.csv"
expect 2 'header needs x, z, fx and fz' -- "$felds" table import "$tmp/X" --out "$tmp/bad.csv"
printf 'x_m,z_m,fx_N,fz_N\n0,0,1,1\n1,0,1,1\n0,1,1,1\n' >"$tmp/gap.csv"
expect 2 'complete regular' -- "$felds" table import "$tmp/gap.csv" --out "$tmp/bad.csv"
expect 2 'does not converge' -- "$felds" table make "$coil" --z-range 0:30mm --out "$tmp/bad.csv" --quiet
if [ ! -e "$tmp/bad.csv" ]; then ok; else ko "a refused table was written"; fi
expect 2 'required' -- "$felds" table make

cli_summary
