#!/usr/bin/env bash
# CLI tests: fem.
. "$(dirname "$0")/common.sh"

# --- fem ---
expect 0 '' -- "$felds" fem field --set magnet.model=coil --at 0,0,0 --at 10mm,0,20mm --mesh coarse --json
json_true '.nodes > 1000 and .newton_iterations == 1 and .iron_mass == 0 and (.points[0].B[2] - 0.0193324 | fabs) < 2e-4 * 0.0193324'
# a solution kept in the cache reads back the same field; a damaged entry is solved again
fc="--cache $tmp/fc"
expect 0 '' -- "$felds" fem field --at 0,0,50mm --at 10mm,0,20mm --mesh coarse $fc --json
cp "$tmp/out" "$tmp/fem-first.json"
expect 0 '' -- "$felds" fem field --at 0,0,50mm --at 10mm,0,20mm --mesh coarse $fc --json
if cmp -s "$tmp/out" "$tmp/fem-first.json"; then ok; else ko "a cached FEM solution gives another field"; fi
entry=$(find "$tmp/fc" -name 'fem-*.bin' | head -1)
if [ -n "$entry" ]; then ok; else ko "no FEM solution in the cache"; fi
head -c 5000 "$entry" >"$tmp/cut" && mv "$tmp/cut" "$entry"
expect 0 '' -- "$felds" fem field --at 0,0,50mm --at 10mm,0,20mm --mesh coarse $fc --json
if cmp -s "$tmp/out" "$tmp/fem-first.json" && [ "$(wc -c <"$entry")" -gt 5000 ]; then ok; else ko "a damaged cache entry was not solved again"; fi
# many points: the same field as --at, or a CSV
expect 0 '' -- "$felds" fem field --at 0,0,50mm --at 10mm,0,20mm --mesh coarse --json
cp "$tmp/out" "$tmp/fem-at.json"
printf 'x_mm,y_mm,z_mm\n0,0,50\n10,0,20\n' >"$tmp/fem-pts.csv"
expect 0 '' -- "$felds" fem field --points "$tmp/fem-pts.csv" --mesh coarse --json
if cmp -s "$tmp/out" "$tmp/fem-at.json"; then ok; else ko "fem field --points differs from --at"; fi
expect 0 '' -- "$felds" fem field --points - --mesh coarse --out "$tmp/fem-b.csv" --json <"$tmp/fem-pts.csv"
json_true '.points == 2 and .nodes > 1000'
if [ "$(head -1 "$tmp/fem-b.csv")" = 'x_m,y_m,z_m,bx_T,by_T,bz_T' ] && [ "$(grep -c . "$tmp/fem-b.csv")" -eq 3 ]; then ok; else ko "fem points CSV"; fi
expect 2 "option '--points' does not go with felds fem force" -- "$felds" fem force --points "$tmp/fem-pts.csv" --gap 1mm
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
expect 2 "--gap: must be > 0 \\(got '0'\\)" -- "$felds" fem force --gap 0
# what the mesher cannot do is refused before it starts (it aborted the process, rc 134, or
# gave a field of 0 with rc 0)
expect 2 'the model spans 5e\+07 elements of 0.002 m' -- "$felds" fem force --gap 1e5 --mesh coarse
# (a 100 km core is refused sooner still, by the experiment's ranges, with its key)
expect 2 'magnet.core.radius: 100000 m is beyond what felds takes' -- "$felds" fem force --set magnet.core.radius=100km --gap 1mm --mesh coarse
expect 2 'the model spans .* elements' -- "$felds" fem force --set magnet.core.radius=9km --gap 1mm --mesh coarse
expect 2 'the model spans 2.5e\+03 elements' -- "$felds" fem force --set magnet.core.radius=5m --gap 1mm --mesh coarse
expect 2 'probe.radius: 100000 m is beyond' -- "$felds" fly --set probe.radius=100km
expect 2 'the model spans' -- "$felds" fly --set probe.radius=5km
expect 2 'at least 0.05 mm from the face' -- "$felds" fem force --gap 0.01mm
expect 2 "--at: expected 3 values separated by ','" -- "$felds" fem field --at 1,2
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
json_true '.outcome == "docked" and (.impact_speed - 0.974 | fabs) < 0.02 and .t_contact < 1.6'
expect 0 '' -- "$felds" montecarlo --set magnet.model=pot-core --runs 40 --dist probe.mass=normal:0.15:0.01 --json
json_true '.runs == 40 and .docked == 40'
# its face is the core's: 45 mm off the axis meets the face (the bare coil's 35 mm face is missed)
expect 0 '' -- "$felds" fly --set magnet.model=pot-core --set magnet.supply.current=0 --set gun.offset_y=45mm --set gun.speed=0.3 --json
json_true '.outcome == "escaped" and .contact_point[1] == 0.045'

cli_summary
