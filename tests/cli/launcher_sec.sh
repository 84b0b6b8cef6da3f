#!/usr/bin/env bash
# CLI tests: launcher and impact, SEC.
. "$(dirname "$0")/common.sh"

# --- launcher and impact ---
expect 0 '' -- "$felds" gun spring --wire-diameter 1.6mm --mean-diameter 50mm --active-turns 6.5 --json
json_true '(.stiffness - 80 | fabs) < 0.4 and (.mass - 0.021 | fabs) < 1e-4'
expect 0 '' -- "$felds" gun compression --stiffness 35N/m --velocity 0.233m/s --probe-mass 150g --ring-mass 313.5g --spring-mass 8.185g --friction 0.1N --json
json_true '(.compression - 0.0299 | fabs) < 5e-5 and (.friction_loss_fraction - 0.19 | fabs) < 0.005'
expect 0 'gun_energy.png' -- "$felds" gun compression --velocity 0.233 --friction 0.1N --out "$tmp/gun"
if [ "$(head -1 "$tmp/gun/gun_energy.csv")" = 'x_m,spring_J,needed_J' ]; then ok; else ko "energy CSV header"; fi
expect 0 '' -- "$felds" gun velocity --compression 21mm --json
# 218 g probe, 0.1 N guide friction: v = sqrt((35 0.021^2 - 2 0.1 0.021) / (0.218 + 0.008185 / 3))
json_true '(.velocity - 0.225610 | fabs) < 1e-6'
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
           and (.frequencies_hz[0] - 24.79 | fabs) < 0.05 and .damping_ratios[0] > 0.01'
cp "$tmp/out" "$tmp/alone.json"
expect 0 '' -- "$felds" sec modes --with-probe --out "$tmp/sec" --json
f0=$(jq '.frequencies_hz[0]' "$tmp/alone.json"); f1=$(jq '.frequencies_hz[0]' "$tmp/out")
if jq -e -n "$f1 < $f0" >/dev/null; then ok; else ko "the docked probe should lower the first mode"; fi
if [ "$(head -1 "$tmp/sec/sec_frf.csv")" = 'f_Hz,magnitude,phase_rad' ]; then ok; else ko "FRF header"; fi
expect 0 '' -- "$felds" sec simulate --drop drop2 --out "$tmp/sec" --json
json_true '(.preload - 8.793 | fabs) < 1e-3 and .impact_speed > 0.8 and .impact_speed < 1.1
           and (.resolution_g - 0.0916 | fabs) < 1e-3 and (.files | length) == 2'
if [ "$(head -1 "$tmp/sec/sec_drop.csv")" = 't_s,cell_force_N,deflection_percent,recorded_V,recorded_g,cell_2_force_N,cell_3_force_N' ]; then ok; else ko "drop CSV header"; fi
# the magnet 3 mm off along x rocks the SEC about y: cell 1 against cells 2 and 3, each half
# as much, at the rocking mode about y (not the one about x: nothing moves it)
expect 0 '' -- "$felds" sec modes --out "$tmp/sec" --json
json_true '(.body_frequencies_hz | length) == 6 and (.rocking_frequencies_hz | length) == 4
           and .body_tilt_shares[0] < 0.5 and .body_tilt_shares[1] > 0.5'
f_y=$(jq '.body_frequencies_hz[2]' "$tmp/out")
expect 0 '' -- "$felds" sec simulate --out "$tmp/sec" --json
json_true "(.rocking_release_hz - $f_y | fabs) < 0.7 and (.cells | length) == 3
           and (.cells[1].rocking_phase_release_deg | fabs) > 170
           and (.cells[2].rocking_phase_release_deg | fabs) > 170
           and (.cells[1].rocking_amplitude_release / .cells[0].rocking_amplitude_release - 0.5 | fabs) < 0.05"
# on the axis nothing rocks: no frequency, no phase
expect 0 '' -- "$felds" sec simulate --set sec.magnet_offset.x=0 --out "$tmp/sec" --json
json_true '.rocking_release_hz == null and .cells[1].rocking_phase_release_deg == null'
expect 2 'sec.magnet_offset.x' -- "$felds" sec simulate --set sec.magnet_offset.x=5cm --out "$tmp/sec"
expect 0 'bounced' -- "$felds" sec simulate --set sec.contact.stiffness=1e6 --set sec.contact.damping=1 --out "$tmp/sec"
expect 2 "no drop 'drop9'" -- "$felds" sec simulate --drop drop9 --out "$tmp/sec"
expect 2 'sec.dampers.count: must be > 0' -- "$felds" sec modes --set sec.dampers.count=0 --out "$tmp/sec"
# a count of 0 is a value given (refused where it must be positive), not an absent one
expect 2 'load_cells.adc_bits: must be > 0' -- "$felds" sec modes --set load_cells.adc_bits=0
expect 2 'drops.drop1.release: must be > 0' -- "$felds" sec modes --set drops.drop1.release=0
# counts are checked before they become sizes
expect 2 'load_cells.sample_rate: must be between 1 and 100000' -- "$felds" sec simulate --set load_cells.sample_rate=1e9 --out "$tmp/sec-big"
expect 2 'drops.drop1.load_cell_rate: 1e\+09 Hz' -- "$felds" sec simulate --drop drop1 --set drops.drop1.load_cell_rate=1e9 --out "$tmp/sec-big"
if [ ! -e "$tmp/sec-big" ]; then ok; else ko "a refused sec simulate created its output folder"; fi

cli_summary
