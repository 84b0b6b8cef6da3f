#!/usr/bin/env bash
# CLI tests: run the felds binary and check exit codes, messages, JSON and files.
# Usage: tests/cli.sh path/to/felds path/to/source-tree
set -u
felds=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0

ok() { passed=$((passed + 1)); }
ko() { failed=$((failed + 1)); echo "FAIL: $*"; }

# expect CODE PATTERN -- command...: exit code CODE, and PATTERN (grep -E) in stdout+stderr.
expect() {
  local code=$1 pattern=$2
  shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" -ne "$code" ]; then
    ko "$* -> exit $got, expected $code"; sed 's/^/    /' "$tmp/err" | head -5; return
  fi
  if [ -n "$pattern" ] && ! cat "$tmp/out" "$tmp/err" | grep -q -E -- "$pattern"; then
    ko "$* -> output lacks /$pattern/"; sed 's/^/    /' "$tmp/out" "$tmp/err" | head -5; return
  fi
  ok
}

# json_true FILTER: the last command's stdout is exactly one JSON object satisfying FILTER.
json_true() {
  if jq -e -s 'length == 1 and (.[0] | type) == "object"' "$tmp/out" >/dev/null 2>&1 &&
     jq -e "$1" "$tmp/out" >/dev/null 2>&1; then ok; else ko "json: $1"; head -c 300 "$tmp/out"; echo; fi
}

# --- usage, help, version ---
expect 0 '^felds [0-9]+\.[0-9]+\.[0-9]+$' -- "$felds" --version
expect 0 '^parallel: OpenMP (yes|no), MPI (yes|no)$' -- "$felds" --version
expect 2 'usage: felds' -- "$felds"
expect 2 "unknown command 'bogus'" -- "$felds" bogus
expect 0 'demo' -- "$felds" --help
expect 0 'usage: felds coil design' -- "$felds" help coil
expect 0 'usage: felds coil design' -- "$felds" coil design --help
expect 0 'usage: felds config show' -- "$felds" config --help
expect 2 "unknown command 'nope'" -- "$felds" help nope
expect 2 "option '--bogus'" -- "$felds" coil design --bogus
expect 2 "needs a value" -- "$felds" coil design --turns
expect 2 "unknown coil command" -- "$felds" coil redesign
expect 2 "unexpected argument" -- "$felds" config show a.yaml b.yaml

# --- coil design ---
expect 0 '' -- "$felds" coil design --json
json_true '.turns == 1100 and (.current - 1.1 | fabs) < 0.044 and (.power - 13 | fabs) < 0.4
           and (.wire_length - 190.07 | fabs) < 0.01 and (.length - 0.0264 | fabs) < 1e-9
           and (keys | contains(["turns","length","wire_length","resistance","current","power","copper_mass"]))'
expect 0 'resistance +11.293 Ohm' -- "$felds" coil design
expect 0 '' -- "$felds" coil design --voltage 12V --wire-diameter 0.512mm --r-inner 15.6mm \
  --r-outer "28.6 mm" --turns 1520 --json
json_true '(.wire_length / 212 - 1 | fabs) < 0.01 and (.current / 0.690 - 1 | fabs) < 0.015'
expect 0 '' -- "$felds" coil design --length 52.8mm --json
json_true '.turns == 2200'
expect 0 '' -- "$felds" coil design --current 1.1A --json
json_true '.current == 1.1 and (.voltage - 1.1 * .resistance | fabs) < 1e-12'
expect 0 '' -- "$felds" coil design --keep-electrical default --r-inner 35mm --r-outer 50mm --json
json_true '.turns == 712 and .kept_from.turns == 1100 and (.current / .kept_from.current - 1 | fabs) < 1e-3'
expect 0 '' -- "$felds" coil design --set magnet.coil.turns=2200 --json
json_true '.turns == 2200'
expect 2 'felds: error: --r-outer: must be > r_inner' -- "$felds" coil design --r-outer 10mm
expect 2 "felds: error: --voltage: unit 'kg'" -- "$felds" coil design --voltage 12kg
expect 2 'felds: error: --fill' -- "$felds" coil design --fill 0.95
expect 2 'felds: error: --set: probe.mas: unknown key' -- "$felds" coil design --set probe.mas=1
expect 2 'felds: error: --set: probe.mass: must be > 0' -- "$felds" coil design --set probe.mass=-1g
expect 2 'cannot open' -- "$felds" coil design --keep-electrical "$tmp/none.yaml"

# --- experiment files ---
expect 0 '^felds: 1' -- "$felds" config show
cp "$tmp/out" "$tmp/shown.yaml"
expect 0 'valid felds experiment \(5 drops, 4 cameras\)' -- "$felds" config check "$tmp/shown.yaml"
expect 0 '' -- "$felds" config show "$tmp/shown.yaml"
if cmp -s "$tmp/out" "$tmp/shown.yaml"; then ok; else ko "config show is not a fixed point"; fi
expect 0 '' -- "$felds" config check "$tmp/shown.yaml" --json
json_true '.valid == true and .drops == 5'
expect 0 'distance: 41 cm' -- "$felds" config show --set gun.distance=41cm
for f in "$src"/examples/*.yaml "$src"/data/felds2014.yaml; do
  expect 0 'valid' -- "$felds" config check "$f"
done

sed 's/^  mass: 150 g/  mas: 150 g/' "$src/data/felds2014.yaml" >"$tmp/bad.yaml"
line=$(grep -n '^  mas: ' "$tmp/bad.yaml" | cut -d: -f1)
expect 2 "^felds: error: $tmp/bad.yaml:$line: probe.mas: unknown key$" -- "$felds" config check "$tmp/bad.yaml"
sed 's/^  mass: 150 g/  mass: -150 g/' "$src/data/felds2014.yaml" >"$tmp/neg.yaml"
expect 2 "^felds: error: $tmp/neg.yaml:$line: probe.mass: must be > 0$" -- "$felds" config check "$tmp/neg.yaml"
sed 's/^  mass: 150 g/  mass: 150 cm/' "$src/data/felds2014.yaml" >"$tmp/unit.yaml"
expect 2 "unit.yaml:$line: probe.mass: unit 'cm'" -- "$felds" config check "$tmp/unit.yaml"
sed 's/^    r_outer: 35 mm/    r_outer: 15 mm/' "$src/data/felds2014.yaml" >"$tmp/ro.yaml"
expect 2 'ro.yaml:[0-9]+: magnet.coil.r_outer: must be > magnet.coil.r_inner' -- "$felds" config check "$tmp/ro.yaml"
printf 'felds: 1\nprobe: {radius: 1\n' >"$tmp/syntax.yaml"
expect 2 'syntax.yaml:[0-9]+: YAML syntax error' -- "$felds" config check "$tmp/syntax.yaml"
grep -v '^  radius:' "$src/data/felds2014.yaml" >"$tmp/missing.yaml"
expect 2 'missing.yaml: probe.radius: required' -- "$felds" config check "$tmp/missing.yaml"
expect 2 'none.yaml: cannot open' -- "$felds" config check "$tmp/none.yaml"
expect 2 'needs a FILE' -- "$felds" config check
expect 2 'cannot (open|read)' -- "$felds" config check "$tmp"

# --- fields and forces ---
expect 0 '' -- "$felds" field --loop 1 --current 1 --at 1,0,1 --json
json_true '(.points[0].H[0] - 0.0910 | fabs) < 5e-4 and (.points[0].H[2] - 0.0768 | fabs) < 5e-4'
expect 0 '' -- "$felds" field --coil 20mm,35mm,26.4mm --turns 1100 --current 1.0625737898465166 --at 0,0,0 --json
json_true '(.points[0].B[2] - 0.024428026045 | fabs) < 1e-12'
expect 0 '' -- "$felds" field --at 0,0,-13.2mm --at 0,0,5cm --json
json_true '(.points | length) == 2 and (.points[0].B[2] - 0.024428025 | fabs) < 1e-8'
expect 2 'expected X,Y,Z' -- "$felds" field --loop 1 --current 1 --at 1,2
expect 2 'give at least one point' -- "$felds" field --loop 1 --current 1
expect 2 'loop radius must be > 0' -- "$felds" field --loop -1 --current 1 --at 0,0,0
expect 2 'does not go with felds field' -- "$felds" field --sphere 1 --at 0,0,0
expect 0 '' -- "$felds" force --coil 20mm,35mm,26.4mm --turns 1100 --current 1.0626 --sphere 25mm --at 0,0,45mm --json
cp "$tmp/out" "$tmp/multipole.json"
expect 0 '' -- "$felds" force --coil 20mm,35mm,26.4mm --turns 1100 --current 1.0626 --sphere 25mm --at 0,0,45mm --model dipole --json
ratio=$(jq -n --slurpfile a "$tmp/multipole.json" --slurpfile b "$tmp/out" '$b[0].points[0].F[2] / $a[0].points[0].F[2]')
if jq -e -n "$ratio > 0.55 and $ratio < 0.7" >/dev/null; then ok; else ko "dipole/multipole ratio $ratio"; fi
expect 0 '' -- "$felds" force --at 0,0,60mm --at 20mm,0,60mm --json
json_true '.points[0].F[2] < 0 and .points[1].F[0] < 0 and .points[0].saturated == false'
expect 2 'does not converge' -- "$felds" force --at 27.5mm,0,20mm
expect 0 '' -- "$felds" force --dipole 0.8 --moment-axis 1,0,0 --at 0,0,0.1 --json
json_true '(.points[0].torque | length) == 3 and .points[0].torque[1] < 0'
expect 2 'model must be multipole or dipole' -- "$felds" force --model exact --at 0,0,0.1

# --- reach, coil comparison, field maps ---
expect 0 '' -- "$felds" reach --out "$tmp/reach" --json --step 4mm
json_true '(.axial_reach - 0.0317 | fabs) < 0.001 and .lateral_reach > 0.04 and (.files | length) == 4'
for f in reach_axis.csv reach_axis.png reach_contour.csv reach_contour.png; do
  if [ -s "$tmp/reach/$f" ]; then ok; else ko "reach did not write $f"; fi
done
expect 0 'stays below' -- "$felds" reach --threshold 10N --out "$tmp/reach2" --step 5mm
expect 0 '' -- "$felds" reach --dipole 0.8 --out "$tmp/reach3" --json --step 5mm
json_true '.axial_reach > 0.05'
expect 2 'does not go with felds reach' -- "$felds" reach --map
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
expect 2 'does not converge' -- "$felds" table make --z-range 0:30mm --out "$tmp/bad.csv" --quiet
if [ ! -e "$tmp/bad.csv" ]; then ok; else ko "a refused table was written"; fi
expect 2 'required' -- "$felds" table make

# --- launcher and impact ---
expect 0 '' -- "$felds" gun spring --wire-diameter 1.6mm --mean-diameter 50mm --active-turns 6.5 --json
json_true '(.stiffness - 80 | fabs) < 0.4 and (.mass - 0.021 | fabs) < 1e-4'
expect 0 '' -- "$felds" gun compression --stiffness 35N/m --velocity 0.233m/s --probe-mass 150g --ring-mass 313.5g --spring-mass 8.185g --friction 0.1N --json
json_true '(.compression - 0.0299 | fabs) < 5e-5 and (.friction_loss_fraction - 0.19 | fabs) < 0.005'
expect 0 'gun_energy.png' -- "$felds" gun compression --velocity 0.233 --friction 0.1N --out "$tmp/gun"
if [ "$(head -1 "$tmp/gun/gun_energy.csv")" = 'x_m,spring_J,needed_J' ]; then ok; else ko "energy CSV header"; fi
expect 0 '' -- "$felds" gun velocity --compression 21mm --json
json_true '.velocity > 0.3 and .velocity < 0.33'
expect 2 'needs --velocity' -- "$felds" gun compression
expect 2 "unit 'kg'" -- "$felds" gun velocity --compression 2kg
expect 0 '' -- "$felds" impact contact --h0 10cm --h 6cm --frames 40 --fps 220472 --mass 32g --json
json_true '(.restitution - 0.7746 | fabs) < 1e-4 and .xi > 0.08 and .xi < 0.082'
printf 'h0_m,h_m,contact_time_s,mass_kg\n0.1,0.06,1.8e-4,0.032\n0.1,0.062,1.9e-4,0.032\n' >"$tmp/drops.csv"
expect 0 '' -- "$felds" impact contact --measurements "$tmp/drops.csv" --json
json_true '.drops == 2 and .xi_sd > 0'
cp "$tmp/out" "$tmp/drops.json"
# columns are taken by name: the same drops in another column order give the same answer
printf 'mass_kg,contact_time_s,h_m,h0_m\n0.032,1.8e-4,0.06,0.1\n0.032,1.9e-4,0.062,0.1\n' >"$tmp/drops-reordered.csv"
expect 0 '' -- "$felds" impact contact --measurements "$tmp/drops-reordered.csv" --json
if cmp -s "$tmp/out" "$tmp/drops.json"; then ok; else ko "reordered measurement columns change the answer"; fi
printf 'h0_m,h_m,contact_time_s,mass_g\n0.1,0.06,1.8e-4,32\n' >"$tmp/drops-unknown.csv"
expect 2 "drops-unknown.csv:1: unknown column 'mass_g'" -- "$felds" impact contact --measurements "$tmp/drops-unknown.csv"
printf 'h0_m,h_m,h_m,mass_kg\n0.1,0.06,0.06,0.032\n' >"$tmp/drops-twice.csv"
expect 2 "drops-twice.csv:1: column 'h_m' appears twice" -- "$felds" impact contact --measurements "$tmp/drops-twice.csv"
printf 'h0_m,h_m,contact_time_s,mass_kg\n0.1,0.2,1e-4,0.03\n' >"$tmp/bad-drop.csv"
expect 2 'bad-drop.csv:2: the bounce height' -- "$felds" impact contact --measurements "$tmp/bad-drop.csv"
expect 2 'needs --h0' -- "$felds" impact contact --contact-time 1e-4
expect 0 '' -- "$felds" impact brinell --hb 120 --radius 25mm --mass 150g --velocity 0.4 --json
json_true '(.contact_time - 8.949e-5 | fabs) < 1e-8 and (.peak_force - 2106.3 | fabs) < 0.5'
expect 2 'needs --hb' -- "$felds" impact brinell --radius 25mm

# --- SEC ---
expect 0 '' -- "$felds" sec modes --out "$tmp/sec" --json
json_true '(.frequencies_hz | length) == 2 and .frequencies_hz[0] < .frequencies_hz[1]
           and (.frequencies_hz[0] - 24.85 | fabs) < 0.05 and .damping_ratios[0] > 0.05'
cp "$tmp/out" "$tmp/alone.json"
expect 0 '' -- "$felds" sec modes --with-probe --out "$tmp/sec" --json
f0=$(jq '.frequencies_hz[0]' "$tmp/alone.json"); f1=$(jq '.frequencies_hz[0]' "$tmp/out")
if jq -e -n "$f1 < $f0" >/dev/null; then ok; else ko "the docked probe should lower the first mode"; fi
if [ "$(head -1 "$tmp/sec/sec_frf.csv")" = 'f_Hz,magnitude,phase_rad' ]; then ok; else ko "FRF header"; fi
expect 0 '' -- "$felds" sec simulate --drop drop2 --out "$tmp/sec" --json
json_true '(.preload - 8.793 | fabs) < 1e-3 and .impact_speed > 0.2 and .impact_speed < 0.6
           and (.resolution_g - 0.0916 | fabs) < 1e-3 and (.files | length) == 2'
if [ "$(head -1 "$tmp/sec/sec_drop.csv")" = 't_s,cell_force_N,deflection_percent,recorded_V,recorded_g' ]; then ok; else ko "drop CSV header"; fi
expect 0 'bounced' -- "$felds" sec simulate --set sec.contact.stiffness=1e6 --set sec.contact.damping=1 --out "$tmp/sec"
expect 2 "no drop 'drop9'" -- "$felds" sec simulate --drop drop9 --out "$tmp/sec"
expect 2 'sec.dampers.count: required' -- "$felds" sec modes --set sec.dampers.count=0 --out "$tmp/sec"

# --- flight ---
expect 0 '' -- "$felds" fly --json --trajectory "$tmp/traj.csv" --out "$tmp/fly"
json_true '.outcome == "docked" and (.impact_speed - 0.390 | fabs) < 0.002 and (.launch_speed - 0.3179 | fabs) < 1e-4 and .bounces > 0'
if [ "$(head -1 "$tmp/traj.csv" | cut -d, -f1-4)" = 't_s,x_m,y_m,z_m' ]; then ok; else ko "trajectory header"; fi
for f in flight_z.png flight_path.png; do
  if [ -s "$tmp/fly/$f" ]; then ok; else ko "fly did not write $f"; fi
done
expect 0 '' -- "$felds" fly --drop drop5 --set tether.friction=40mN --json
json_true '.outcome == "stall" and .t_contact == null'
expect 0 '' -- "$felds" fly --set magnet.supply.current=0 --json
json_true '.outcome == "escaped" and (.energy_error | . < 1e-9)'
expect 0 '' -- "$felds" fly --set "gun.misalignment=20 deg" --set gun.speed=0.3 --json
json_true '.outcome == "miss"'
expect 2 "no drop 'drop7'" -- "$felds" fly --drop drop7
# file < drop < --set: an override beats the drop's values
expect 0 '' -- "$felds" fly --drop drop2 --set gun.speed=0.2 --json
json_true '.launch_speed == 0.2'
expect 0 '' -- "$felds" sweep --vary gun.speed=0.2:0.4:2 --threads 2 --rtol 1e-6 --out "$tmp/sw2.csv" --json
json_true '.flights == 2'
expect 0 '' -- "$felds" sweep --vary gun.speed=0.2:0.4:2 --threads 1 --rtol 1e-6 --out "$tmp/sw1.csv" --json
if cmp -s "$tmp/sw1.csv" "$tmp/sw2.csv"; then ok; else ko "a sweep on two threads differs from one"; fi
# tether friction against time: a rising table stalls the probe, a bad one is refused
printf 't_s,friction_mN\n0,0\n1,200\n' >"$tmp/friction.csv"
expect 0 '' -- "$felds" fly --set "tether.friction_table=$tmp/friction.csv" --json
json_true '.outcome == "stall"'
printf 't_s,friction_N\n0,0.01\n0.5,0.02\n0.4,0.03\n' >"$tmp/friction-bad.csv"
expect 2 'friction-bad.csv: row 3: t must increase' -- "$felds" fly --set "tether.friction_table=$tmp/friction-bad.csv"
printf 'time,force\n0,1\n1,2\n' >"$tmp/friction-header.csv"
expect 2 'friction-header.csv:1: the header needs columns t_s and friction_N' -- "$felds" fly --set "tether.friction_table=$tmp/friction-header.csv"
grep -v '^  compression:' "$src/data/felds2014.yaml" >"$tmp/nospeed.yaml"
expect 2 'gun.speed: required' -- "$felds" fly "$tmp/nospeed.yaml"

# a flight through a force table beside its experiment file
mkdir -p "$tmp/tab"
expect 0 '' -- "$felds" table make --z-range 25.5mm:175.5mm --x-range 0:50mm --step 2.5mm --out "$tmp/tab/forces.csv" --quiet
expect 0 'file: "forces.csv"' -- "$felds" config show --set magnet.model=table --set magnet.table.file=forces.csv --set magnet.face_radius=35mm
cp "$tmp/out" "$tmp/tab/exp.yaml"
expect 0 '' -- "$felds" fly "$tmp/tab/exp.yaml" --json
json_true '.outcome == "docked" and (.impact_speed - 0.390 | fabs) < 0.004'
expect 2 'magnet.table.file: required' -- "$felds" fly --set magnet.model=table --set magnet.face_radius=35mm

# --- sweeps and Monte Carlo ---
expect 0 '' -- "$felds" sweep --vary gun.distance=0.1:0.3:2 --vary gun.speed=0.1:0.3:2 --out "$tmp/sweep.csv" --json
json_true '.flights == 4 and .outcomes.docked == 4'
if [ "$(wc -l < "$tmp/sweep.csv")" -eq 5 ]; then ok; else ko "sweep rows"; fi
expect 0 '' -- "$felds" sweep --quiet --vary gun.distance=0.1:0.3:2 --out "$tmp/sweep2.csv" --paths "$tmp/paths.png"
if [ "$(head -c 4 "$tmp/paths.png" | od -An -c | tr -d ' ')" = '211PNG' ]; then ok; else ko "sweep --paths wrote no PNG"; fi
expect 2 'a .png, .svg or .pdf' -- "$felds" sweep --vary gun.distance=0.1:0.3:2 --paths "$tmp/paths.jpg"
expect 2 'at most 200 flights' -- "$felds" sweep --vary gun.distance=0.1:0.3:201 --paths "$tmp/paths.png"
expect 2 "option '--paths' does not go with felds montecarlo" -- "$felds" montecarlo --runs 2 --dist gun.speed=normal:0.3:0.01 --paths "$tmp/p.png"
expect 0 '' -- "$felds" montecarlo --runs 20 --seed 3 --dist gun.speed=normal:0.3:0.01 --json
json_true '.runs == 20 and .p_docked == 1 and (.ci95[0] - 0.8389 | fabs) < 1e-3 and .ci95[1] == 1'
expect 0 '' -- "$felds" montecarlo --runs 30 --seed 5 --dist gun.speed=uniform:0.02:0.3 --dist tether.friction=uniform:0:0.03 --json
cp "$tmp/out" "$tmp/mc1.json"
expect 0 '' -- "$felds" montecarlo --runs 30 --seed 5 --dist gun.speed=uniform:0.02:0.3 --dist tether.friction=uniform:0:0.03 --json
if cmp -s "$tmp/out" "$tmp/mc1.json"; then ok; else ko "Monte Carlo is not reproducible"; fi
# any thread count, and an interrupted run resumed from its checkpoint, give the same answer
mc="--runs 300 --seed 9 --dist gun.speed=uniform:0.05:0.3 --json"
expect 0 '' -- "$felds" montecarlo $mc --threads 1
cp "$tmp/out" "$tmp/mc-one.json"
expect 0 '' -- "$felds" montecarlo $mc --threads 2
if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "Monte Carlo depends on the thread count"; fi
timeout -s INT 0.3 "$felds" montecarlo $mc --checkpoint "$tmp/ck" >/dev/null 2>&1
timeout -s KILL 0.5 "$felds" montecarlo $mc --checkpoint "$tmp/ck" >/dev/null 2>&1
expect 0 '' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck"
if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a resumed Monte Carlo differs"; fi
# a kill can cut the checkpoint's last line: that run is flown again; damage elsewhere is refused
head -n 120 "$tmp/ck" | head -c -9 >"$tmp/ck-cut"
expect 0 '' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-cut"
if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a cut checkpoint resumed differs"; fi
{ head -n 50 "$tmp/ck"; echo '0 0x1p+0 oops'; tail -n 5 "$tmp/ck"; } >"$tmp/ck-bad"
expect 2 'damaged after run 49' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-bad"
# under mpirun the runs are shared among processes and the answer does not change
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
if ! "$felds" --version | grep -q 'MPI yes'; then
  echo "skip: felds built without MPI"
elif ! timeout 60 mpirun -np 2 true >/dev/null 2>&1; then
  echo "skip: mpirun cannot start processes here"
else
  expect 0 '' -- timeout 300 mpirun -np 3 "$felds" montecarlo $mc
  if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "Monte Carlo under mpirun differs"; fi
  "$felds" montecarlo --runs 12 --seed 2 --dist gun.speed=uniform:0.1:0.3 --out "$tmp/mc-serial" >/dev/null
  expect 0 '' -- timeout 300 mpirun -np 2 "$felds" montecarlo --runs 12 --seed 2 --dist gun.speed=uniform:0.1:0.3 --out "$tmp/mc-mpi"
  if diff -r "$tmp/mc-serial" "$tmp/mc-mpi" >/dev/null; then ok; else ko "mpirun result files differ"; fi
  # process 0 keeps the checkpoint: interrupted under mpirun, resumed with another count
  timeout -s INT 1 mpirun -np 2 "$felds" montecarlo $mc --checkpoint "$tmp/ck-mpi" >/dev/null 2>&1
  expect 0 '' -- timeout 300 mpirun -np 2 "$felds" montecarlo $mc --checkpoint "$tmp/ck-mpi"
  if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a Monte Carlo resumed under mpirun differs"; fi
  head -n 120 "$tmp/ck" | head -c -9 >"$tmp/ck-cut"
  expect 0 '' -- timeout 300 mpirun -np 3 "$felds" montecarlo $mc --checkpoint "$tmp/ck-cut"
  if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a serial checkpoint resumed under mpirun differs"; fi
fi
expect 2 'checkpoint of other runs' -- "$felds" montecarlo --runs 5 --seed 1 --dist gun.speed=uniform:0.1:0.2 --checkpoint "$tmp/ck"
expect 2 'normal:MEAN:SD' -- "$felds" montecarlo --runs 3 --dist gun.speed=gauss:1:2
expect 2 '--rtol: expected a number in .0, 1., got .2.' -- "$felds" montecarlo --runs 3 --dist gun.speed=normal:0.3:0.01 --rtol 2
expect 2 '--rtol: expected a number in .0, 1., got .x.' -- "$felds" bench flight --rtol x
expect 2 'give --runs' -- "$felds" montecarlo --dist gun.speed=normal:0.2:0.01
expect 2 'START:STOP:COUNT' -- "$felds" sweep --vary gun.speed=0.1:0.2
expect 2 'probe.mas: unknown key' -- "$felds" sweep --vary probe.mas=0.1:0.2:2 --out "$tmp/bad-sweep.csv"
if [ ! -e "$tmp/bad-sweep.csv" ]; then ok; else ko "a failed sweep left its file"; fi

# --- fem ---
expect 0 '' -- "$felds" fem field --at 0,0,0 --at 10mm,0,20mm --mesh coarse --json
json_true '.nodes > 1000 and .newton_iterations == 1 and .iron_mass == 0 and (.points[0].B[2] - 0.0193324 | fabs) < 2e-4 * 0.0193324'
expect 0 '' -- "$felds" fem force --set magnet.model=pot-core --gap 5mm --gap 2mm --mesh coarse --out "$tmp/fem" --json
json_true '(.points | length) == 2 and .points[0].F[2] < 0 and .points[1].F[2] < .points[0].F[2] and .points[0].newton_iterations > 1 and (.iron_mass - 1.769 | fabs) < 0.01 and (.copper_mass - 0.4815 | fabs) < 0.001'
if [ "$(head -1 "$tmp/fem/fem_force.csv")" = "gap_m,fz_N" ] && [ "$(wc -l <"$tmp/fem/fem_force.csv")" -eq 3 ] && [ -s "$tmp/fem/fem_force.png" ]; then ok; else ko "fem force --out"; fi
# the figures of Fig. 6.1 and 6.2: the field along the axis (H vanishes in the iron) and the map
expect 0 '' -- "$felds" fem field --set magnet.model=pot-core --mesh coarse --out "$tmp/fem"
if [ -s "$tmp/fem/fem_map.png" ] && [ -s "$tmp/fem/fem_axis.png" ] && [ -s "$tmp/fem/fem_map.csv" ]; then ok; else ko "fem field --out figures"; fi
awk -F, 'NR > 1 && $1 > -0.03 && $1 < -0.005 { if ($3 * 4e-7 * 3.14159 > 0.01 * $2) bad = 1; n++ } END { exit bad || n < 10 }' "$tmp/fem/fem_axis.csv" && ok || ko "mu0 H in the pole is not small against B"
expect 0 '' -- "$felds" fem force --set magnet.model=pot-core --set magnet.core.pole=false --gap 5mm --mesh coarse --json
json_true '(.iron_mass - 1.530 | fabs) < 0.01'
printf 'H_kA/m,B_T\n0.1,0.2\n0.5,0.8\n2,1.3\n10,1.6\n100,2.0\n' >"$tmp/bh.csv"
printf 'H_kA/m,B_T\n0.1,0.2\n0.05,0.8\n' >"$tmp/bh-bad.csv"
expect 0 '' -- "$felds" fem force --set magnet.model=pot-core --set magnet.core.material=table --set "magnet.core.bh_table=$tmp/bh.csv" --gap 5mm --mesh coarse --json
json_true '.points[0].F[2] < -1 and .points[0].newton_iterations > 1'
expect 2 'bh-bad.csv: row 2: H must increase' -- "$felds" fem force --set magnet.model=pot-core --set magnet.core.material=table --set "magnet.core.bh_table=$tmp/bh-bad.csv" --gap 5mm
expect 2 'magnet.core.bh_table: goes with magnet.core.material: table' -- "$felds" fem force --set magnet.model=pot-core --set "magnet.core.bh_table=$tmp/bh.csv" --gap 5mm
expect 2 'magnet.core.bh_table: required for magnet.core.material: table' -- "$felds" fem force --set magnet.model=pot-core --set magnet.core.material=table --gap 5mm
expect 2 '--gap must be > 0' -- "$felds" fem force --gap 0
expect 2 'at least 0.05 mm from the face' -- "$felds" fem force --gap 0.01mm
expect 2 'at takes X,Y,Z' -- "$felds" fem field --at 1,2
expect 2 "option '--gap' does not go with felds fem field" -- "$felds" fem field --gap 1mm
expect 2 'mesh: an element size' -- "$felds" fem force --gap 1mm --mesh 1m
expect 2 'magnet.core.radius: must be > magnet.coil.r_outer' -- "$felds" fem force --set magnet.model=pot-core --set magnet.core.radius=30mm --gap 1mm
expect 2 'magnet.core.material' -- "$felds" fem force --set magnet.model=pot-core --set magnet.core.material=brass --gap 1mm
# a pot core's table: the field map + multipole method meets the FEM on the axis far away,
# and the core's answer to the probe multiplies the force near the face
expect 0 '' -- "$felds" table make --set magnet.model=pot-core --step 10mm --mesh coarse --out "$tmp/pot.csv" --json
json_true '(.axis_checks | length) == 10 and (.axis_checks[9].ratio - 1 | fabs) < 5e-3 and (.axis_checks[8].ratio - 1 | fabs) < 5e-3 and .axis_checks[0].ratio > 2 and .nx == 11'
expect 0 '' -- "$felds" fly --set magnet.model=table --set "magnet.table.file=$tmp/pot.csv" --set magnet.face_radius=50mm --json
json_true '.outcome == "docked" and .impact_speed > 0.8'
# a pot core flies through the table the FEM makes for it at set-up (made once for a Monte Carlo)
expect 0 '' -- "$felds" fly --set magnet.model=pot-core --json
json_true '.outcome == "docked" and (.impact_speed - 1.19 | fabs) < 0.02 and .t_contact < 1.06'
expect 0 '' -- "$felds" montecarlo --set magnet.model=pot-core --runs 40 --dist probe.mass=normal:0.15:0.01 --json
json_true '.runs == 40 and .docked == 40'
# its face is the core's: 45 mm off the axis meets the face (the bare coil's 35 mm face is missed)
expect 0 '' -- "$felds" fly --set magnet.model=pot-core --set magnet.supply.current=0 --set gun.offset_y=45mm --set gun.speed=0.3 --json
json_true '.outcome == "escaped" and .contact_point[1] == 0.045'
expect 0 '' -- "$felds" bench fem --json
json_true '.nodes >= 50000 and .newton_iterations > 1 and .solve_s > 0 and .force < 0'

# --- demo ---
expect 0 'coil_axial_field.png' -- "$felds" demo --quiet --out "$tmp/demo"
for f in coil_design.json coil_axial_field.csv coil_axial_field.png probe_axial_force.csv probe_axial_force.png \
         flight.csv flight.png sec_drop.csv sec_drop.png fem_map.csv fem_map.png fem_axis.csv fem_axis.png; do
  if [ -s "$tmp/demo/$f" ]; then ok; else ko "demo did not write $f"; fi
done
if [ "$(head -c 4 "$tmp/demo/coil_axial_field.png" | od -An -c | tr -d ' ')" = '211PNG' ]; then ok; else ko "not a PNG"; fi
if [ "$(head -1 "$tmp/demo/coil_axial_field.csv")" = 'z_m,bz_T,hz_A_m' ]; then ok; else ko "CSV header"; fi
if [ -z "$(find "$tmp/demo" -name '*.tmp.*')" ]; then ok; else ko "temporary files left"; fi
expect 0 '' -- "$felds" demo --json --out "$tmp/demo2" --format svg
json_true '(.pot_core.force_at_1mm - -21.6 | fabs) < 0.2 and (.pot_core.iron_mass - 1.769 | fabs) < 0.01 and .pot_core.force_at_5mm > .pot_core.force_at_1mm and (.files | map(select(endswith(".svg"))) | length) == 6'
json_true '.coil.turns == 1100 and (.files | length) == 13 and (.coil.centre_field > 0.02) and .flight.outcome == "docked" and (.sec.first_mode_hz - 24.08 | fabs) < 0.05 and (.probe.reach_15mN - 0.0317 | fabs) < 5e-4 and .probe.dipole_model_ratio_at_1mm < 0.7'
expect 2 'format must be png, svg or pdf' -- "$felds" demo --format gif
expect 1 'cannot create directory' -- "$felds" demo --out /proc/felds-demo
expect 2 'probe.mass: must be > 0' -- "$felds" demo --set probe.mass=0 --out "$tmp/demo3"
if [ ! -e "$tmp/demo3" ]; then ok; else ko "a failed demo created its output directory"; fi
expect 2 'magnet.core.radius: must be > magnet.coil.r_outer' -- "$felds" demo --set magnet.core.radius=30mm --out "$tmp/demo3"
if [ ! -e "$tmp/demo3" ]; then ok; else ko "a demo with a bad core created its output directory"; fi

echo "cli: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
