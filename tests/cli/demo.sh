#!/usr/bin/env bash
# CLI tests: demo.
. "$(dirname "$0")/common.sh"

# --- demo, stages 1-6 (tests/cli/story.sh: the whole demo) ---
expect 0 'coil_axial_field.png' -- "$felds" demo --quick --quiet --out "$tmp/demo"
for f in coil_design.json coil_axial_field.csv coil_axial_field.png probe_axial_force.csv probe_axial_force.png \
         flight.csv flight.png sec_drop.csv sec_drop.png fem_map.csv fem_map.png fem_axis.csv fem_axis.png; do
  if [ -s "$tmp/demo/$f" ]; then ok; else ko "demo did not write $f"; fi
done
if [ "$(head -c 4 "$tmp/demo/coil_axial_field.png" | od -An -c | tr -d ' ')" = '211PNG' ]; then ok; else ko "not a PNG"; fi
if [ "$(head -1 "$tmp/demo/coil_axial_field.csv")" = 'z_m,bz_T,hz_A_m' ]; then ok; else ko "CSV header"; fi
if [ -z "$(find "$tmp/demo" -name '*.tmp.*')" ]; then ok; else ko "temporary files left"; fi
# a demo that fails late (the FEM refuses a 5 km core) leaves the folder of the last one whole
before=$(cd "$tmp/demo" && md5sum * | md5sum)
expect 2 '' -- "$felds" demo --quick --quiet --set magnet.core.height=5km --out "$tmp/demo"
if [ "$(cd "$tmp/demo" && md5sum * | md5sum)" = "$before" ] && [ -z "$(find "$tmp" -maxdepth 1 -name 'demo.tmp.*')" ]; then ok; else ko "a failed demo changed the last one's folder"; fi
expect 0 '' -- "$felds" demo --quick --json --out "$tmp/demo2" --format svg
json_true '(.pot_core.force_at_1mm - -21.6 | fabs) < 0.2 and (.pot_core.iron_mass - 1.769 | fabs) < 0.01 and .pot_core.force_at_5mm > .pot_core.force_at_1mm and (.files | map(select(endswith(".svg"))) | length) == 6'
json_true '.coil.turns == 1100 and (.files | length) == 13 and (.coil.centre_field > 0.02) and .flight.outcome == "docked" and .flight.impact_speed > 0.9 and (.sec.first_mode_hz - 23.70 | fabs) < 0.05 and (.probe.reach_15mN - 0.0317 | fabs) < 5e-4 and .probe.dipole_model_ratio_at_1mm < 0.7'
expect 2 'format must be png, svg or pdf' -- "$felds" demo --format gif
expect 1 'cannot create directory' -- "$felds" demo --out /proc/felds-demo
expect 2 'probe.mass: must be > 0' -- "$felds" demo --set probe.mass=0 --out "$tmp/demo3"
if [ ! -e "$tmp/demo3" ]; then ok; else ko "a failed demo created its output directory"; fi
expect 2 'magnet.core.radius: must be > magnet.coil.r_outer' -- "$felds" demo --set magnet.core.radius=30mm --out "$tmp/demo3"
if [ ! -e "$tmp/demo3" ]; then ok; else ko "a demo with a bad core created its output directory"; fi

cli_summary
