#!/usr/bin/env bash
# The preliminary design study of thesis §2.2.1 (Fig. 2.4, Table 2.2): GUN-to-magnet distances
# of 10-70 cm for probes of 0.1, 0.2 and 0.5 kg, each launched with the lateral disturbance
# V_y/V_x of Table 2.2 (its minimum and maximum), at 0.25 m/s, with a tether long enough not
# to run out. A CSV and a figure of the paths per probe mass in DIR (about half a minute).
# Usage: examples/design-study.sh [path/to/felds] [DIR]
set -euo pipefail
felds=${1:-build/felds}
dir=${2:-design-study}
mkdir -p "$dir"
# mass: the two disturbance ratios of Table 2.2
declare -A ratios=([0.1]="0.15:0.2:2" [0.2]="0.1:0.15:2" [0.5]="0.05:0.1:2")
for mass in 0.1 0.2 0.5; do
  "$felds" sweep --quiet --set probe.mass="$mass" --set gun.speed=0.25 --set tether.length=1m \
    --vary gun.distance=0.1:0.7:7 --vary gun.lateral_velocity_ratio="${ratios[$mass]}" \
    --out "$dir/mass_${mass}kg.csv" --paths "$dir/mass_${mass}kg.png"
done
