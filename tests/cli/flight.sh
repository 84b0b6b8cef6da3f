#!/usr/bin/env bash
# CLI tests: flight.
. "$(dirname "$0")/common.sh"

# --- flight ---
expect 0 '' -- "$felds" fly --json --trajectory "$tmp/traj.csv" --out "$tmp/fly"
# the built-in drop 1: the pot core's pull brings the probe in at about 1 m/s (thesis §5.1.5
# put it near 2 m/s with its forces raised by a third); launched as felds gun velocity says
json_true '.outcome == "docked" and .impact_speed > 0.9 and .impact_speed < 1.05 and (.launch_speed - 0.225610 | fabs) < 1e-6 and .bounces > 0 and .energy_error < 1e-8'
if [ "$(head -1 "$tmp/traj.csv" | cut -d, -f1-4)" = 't_s,x_m,y_m,z_m' ]; then ok; else ko "trajectory header"; fi
for f in flight_z.png flight_path.png; do
  if [ -s "$tmp/fly/$f" ]; then ok; else ko "fly did not write $f"; fi
done
expect 0 '' -- "$felds" fly --drop drop5 --set tether.friction=40mN --json
json_true '.outcome == "stall" and .t_contact == null'
# off the axis, friction that outlasts the pull stops the probe: a stall, not ten million
# steps of its axial speed hovering at 0 while the friction flips with that speed's sign (the
# line paying out as the probe drifts sideways), the pot core's and a coil's
expect 0 '' -- "$felds" fly --set tether.friction=12.9mN --set tether.friction_time=1.446s \
  --set gun.distance=16.13cm --set gun.compression=9.39mm --set gun.misalignment=-0.0116 \
  --rtol 1e-6 --json
json_true '.outcome == "stall" and .t_end > 1.2 and .t_end < 1.3 and .max_lateral > 1e-4'
expect 0 '' -- "$felds" fly --set magnet.model=coil --set magnet.coil.r_inner=40mm \
  --set magnet.coil.r_outer=53.33mm --set magnet.coil.turns=760 --set magnet.coil.wire_diameter=0.4714mm \
  --set gun.distance=26.82cm --set gun.compression=12.31mm --set tether.friction=6.86mN \
  --set tether.friction_time=3.9s --set gun.lateral_velocity_ratio=0.121 --set gun.misalignment=-0.00146 \
  --rtol 1e-6 --json
json_true '.outcome == "stall" and .t_end > 3.5 and .t_end < 3.9 and .max_lateral > 0.03'
# and after a bounce, drifting out to where the pull is weaker than the friction (run 1065)
expect 0 '' -- "$felds" montecarlo --runs 1066 --set magnet.model=coil --set magnet.coil.r_inner=35mm \
  --set magnet.coil.r_outer=50mm --set magnet.coil.turns=712 --dist tether.friction=uniform:0.003:0.015 \
  --dist tether.friction_time=uniform:0.3:4 --dist gun.lateral_velocity_ratio=uniform:0.10:0.15 \
  --dist gun.misalignment=normal:0:0.02 --json
json_true '.runs == 1066 and .outcomes.stall > 0 and .outcomes.docked > 500'
expect 0 '' -- "$felds" fly --set magnet.supply.current=0 --json
json_true '.outcome == "escaped" and (.energy_error | . < 1e-9)'
expect 0 '' -- "$felds" fly --set "gun.misalignment=20 deg" --set gun.speed=0.3 --json
json_true '.outcome == "miss"'
expect 2 "no drop 'drop7'" -- "$felds" fly --drop drop7
# a drop's values set like any other, by every door: --set edits the entry the drop is flown
# from, or adds one (drop 1 docks at 21 mm of compression and stalls at 5 mm)
expect 0 '' -- "$felds" fly --drop drop1 --set drops.drop1.compression=5mm --json
json_true '.outcome == "stall"'
expect 0 '' -- "$felds" fly --drop drop9 --set drops.drop9.compression=5mm --set drops.drop9.distance=30cm --json
json_true '.outcome == "stall"'
expect 0 '' -- "$felds" fly --drop drop1 --set drops.drop1.compression=5mm --set gun.compression=21mm --json
json_true '.outcome == "docked"'
expect 0 '' -- "$felds" campaign --set drops.drop1.compression=5mm --out "$tmp/camp5" --json
json_true '[.drops[] | select(.drop == "drop1")][0].simulated.outcome == "stall"'
# file < drop < --set: an override beats the drop's values
expect 0 '' -- "$felds" fly --drop drop2 --set gun.speed=0.2 --json
json_true '.launch_speed == 0.2'
expect 0 '' -- "$felds" sweep --vary gun.speed=0.2:0.4:2 --threads 2 --rtol 1e-6 --out "$tmp/sw2.csv" --json
json_true '.flights == 2'
expect 0 '' -- "$felds" sweep --vary gun.speed=0.2:0.4:2 --threads 1 --rtol 1e-6 --out "$tmp/sw1.csv" --json
if cmp -s "$tmp/sw1.csv" "$tmp/sw2.csv"; then ok; else ko "a sweep on two threads differs from one"; fi
# --- a coil off the axis: its force from a table made with error control, kept in the cache ---
lat="--set magnet.model=coil --set gun.lateral_velocity_ratio=0.02 --set gun.offset_x=3mm"
# two processes making the same table at once into an empty cache (--cache) both succeed
# alike, and the cache keeps one whole table and no temporary file
"$felds" fly $lat --cache "$tmp/c2" --json >"$tmp/p1.json" 2>&1 &
p1=$!
"$felds" fly $lat --cache "$tmp/c2" --json >"$tmp/p2.json" 2>&1 &
p2=$!
wait $p1; r1=$?
wait $p2; r2=$?
if [ $r1 -eq 0 ] && [ $r2 -eq 0 ] && cmp -s "$tmp/p1.json" "$tmp/p2.json"; then ok; else ko "two processes making one table: $r1 $r2"; fi
tables=$(find "$tmp/c2" -name 'table-*.bin' | wc -l)
left=$(find "$tmp/c2" -name '*.tmp*' | wc -l)
if [ "$tables" -eq 1 ] && [ "$left" -eq 0 ]; then ok; else ko "the cache after two processes: $tables tables, $left temporary files"; fi
expect 0 '' -- "$felds" fly $lat --cache "$tmp/c2" --json
if cmp -s "$tmp/out" "$tmp/p1.json"; then ok; else ko "the table from the cache flies differently"; fi
json_true '.outcome == "docked" and .force_table.error_ratio <= 1 and .force_table.nodes[0] > 17'
# against the multipole series at every step: the same flight to the table's tolerance
expect 0 '' -- "$felds" fly $lat --exact --cache off --json
exact=$(jq .impact_speed "$tmp/out")
json_true '.force_table == null'
if jq -e --argjson e "$exact" '((.impact_speed - $e) / $e | fabs) < 1e-5' "$tmp/p1.json" >/dev/null; then ok; else ko "table and exact flights differ: $(jq -c .impact_speed "$tmp/p1.json") against $exact"; fi
expect 2 'magnet.flight_force: exact is for a coil' -- "$felds" fly --exact --set gun.lateral_velocity_ratio=0.02
expect 2 'flight_force' -- "$felds" fly --set magnet.flight_force=approximate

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

# --- the campaign as flown (Table 4.1): drops 1-3 dock, 4-5 stall on their jammed tether ---
expect 0 '' -- "$felds" campaign --out "$tmp/camp" --json
json_true '[.drops[].simulated.outcome] == ["docked","docked","docked","stall","stall"] and .agreeing == 5 and .recorded == 5
           and (.drops[3].simulated.launch_speed / .drops[3].recorded.launch_speed - 1 | fabs) < 0.05
           and (.drops[1].simulated.bend / .drops[1].recorded.bend - 1 | fabs) < 0.1
           and ([.drops[3,4].simulated.t_end] | all(. > 1.5 and . < 3.5)) and (.files | length) == 11'
if [ "$(head -1 "$tmp/camp/campaign_drop4.csv")" = 't_s,gap_m,vz_m_s,tether_friction_N,magnetic_force_N' ] &&
   [ "$(grep -c . "$tmp/camp/campaign.csv")" -eq 6 ]; then ok; else ko "campaign CSV files"; fi
# the jam, not the magnet, stops drop 4: without it the probe docks, and fly says so
expect 0 'drop4 was recorded as not docked; the model gives docked' -- "$felds" fly --drop drop4 --set tether.jam.active=false --json
json_true '.outcome == "docked" and .recorded_docked == false'
# --set beats every drop's own values: without their jams drops 4 and 5 dock too
expect 0 '' -- "$felds" campaign --set tether.jam.active=false --out "$tmp/camp2" --json
json_true '[.drops[].simulated.outcome] == ["docked","docked","docked","docked","docked"] and .agreeing == 3'
expect 2 'drops.drop2.release: must be 1 .torsion spring. or 2' -- "$felds" campaign --set drops.drop2.release=3 --out "$tmp/camp3"
if [ ! -e "$tmp/camp3" ]; then ok; else ko "a refused campaign wrote its folder"; fi

# a flight through a force table beside its experiment file: the bare coil's, against its
# direct flight
mkdir -p "$tmp/tab"
"$felds" config show --set magnet.model=coil >"$tmp/coil.yaml"
expect 0 '' -- "$felds" fly "$tmp/coil.yaml" --json
direct=$(jq .impact_speed "$tmp/out")
expect 0 '' -- "$felds" table make "$tmp/coil.yaml" --z-range 25.5mm:175.5mm --x-range 0:50mm --step 2.5mm --out "$tmp/tab/forces.csv" --quiet
expect 0 'file: "forces.csv"' -- "$felds" config show "$tmp/coil.yaml" --set magnet.model=table --set magnet.table.file=forces.csv --set magnet.face_radius=35mm
cp "$tmp/out" "$tmp/tab/exp.yaml"
expect 0 '' -- "$felds" fly "$tmp/tab/exp.yaml" --json
json_true ".outcome == \"docked\" and (.impact_speed / $direct - 1 | fabs) < 0.004"
expect 2 'magnet.table.file: required' -- "$felds" fly --set magnet.model=table --set magnet.face_radius=35mm

# a full disk: a figure cut short is refused (exit 1), and no half figure is left behind
mkdir -p "$tmp/tiny"
if mount -t tmpfs -o size=60k tmpfs "$tmp/tiny" 2>/dev/null; then
  dd if=/dev/zero of="$tmp/tiny/fill" bs=1k count=40 2>/dev/null
  expect 1 'flight_z.png: the figure was not written whole' -- "$felds" fly --out "$tmp/tiny/fly"
  if [ -z "$(ls -A "$tmp/tiny/fly" 2>/dev/null)" ]; then ok; else ko "a full disk left files: $(ls "$tmp/tiny/fly")"; fi
  umount "$tmp/tiny"
else
  echo "skip: no tmpfs can be mounted here for the full-disk test"
fi

# a dipole probe with the pot core: the key that does not fit is named
expect 2 'probe.model: must be sphere: the FEM and the force tables take an iron sphere' -- "$felds" fly --set probe.model=dipole --set probe.moment=0.5
cli_summary
