#!/usr/bin/env bash
# The main commands' JSON on the built-in experiment against answer files (tests/golden/),
# so that moving code between cli/ and src/ cannot change a result unnoticed.
# Usage: tests/golden.sh path/to/felds path/to/source-tree [--update]
set -u
felds=$1
src=$2
update=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
passed=0
failed=0

# check NAME -- command...: its stdout (one JSON object) against golden/NAME.json, exactly.
check() {
  local name=$1
  shift 2
  if ! "$@" >"$name.json" 2>"$name.err"; then
    failed=$((failed + 1)); echo "FAIL: $name: $* exited non-zero"; head -3 "$name.err"; return
  fi
  # timings differ from run to run; everything else must not
  jq -c 'del(.seconds)' "$name.json" | sed "s|$tmp/||g" >"$name.norm" && mv "$name.norm" "$name.json"
  if [ "$update" = --update ]; then
    cp "$name.json" "$src/tests/golden/$name.json"
  fi
  if cmp -s "$name.json" "$src/tests/golden/$name.json"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1)); echo "FAIL: $name: $* differs from tests/golden/$name.json"
    diff "$src/tests/golden/$name.json" "$name.json" | head -6
  fi
}

check coil_design -- "$felds" coil design --json
check coil_compare -- "$felds" coil compare --out cmp --json
coil="--set magnet.model=coil" # the bare coil's exact fields and forces
check field -- "$felds" field $coil --at 0,0,5cm --at 1cm,2mm,3cm --json
check field_map -- "$felds" field $coil --map --step 4mm --out map --json
check force -- "$felds" force $coil --at 0,0,4.5cm --at 1cm,0,5cm --json
check force_dipole -- "$felds" force $coil --model dipole --at 0,0,4.5cm --json
check reach -- "$felds" reach $coil --out reach --json
check reach_pot_core -- "$felds" reach --out reach-pot --json
check force_pot_core -- "$felds" force --at 0,0,4.5cm --at 1cm,0,5cm --json
check fly -- "$felds" fly --json
check fly_drop2 -- "$felds" fly --drop drop2 --json
check fly_drop4 -- "$felds" fly --drop drop4 --json
check campaign -- "$felds" campaign --out camp --json
check fly_lateral -- "$felds" fly --set gun.offset_x=5mm --set gun.lateral_velocity_ratio=0.02 --json
check sweep -- "$felds" sweep --vary gun.distance=0.2:0.4:3 --vary probe.mass=0.1:0.2:2 --out sweep.csv --json
check montecarlo -- "$felds" montecarlo --runs 300 --seed 7 --dist gun.speed=uniform:0.1:0.8 \
  --dist probe.mass=uniform:0.1:0.3 --out runs.csv --json
check gun_velocity -- "$felds" gun velocity --compression 2cm --json
check gun_compression -- "$felds" gun compression --velocity 0.11 --json
check impact_contact -- "$felds" impact contact --h0 10cm --h 2cm --contact-time 1ms --mass 218g --json
check sec_modes -- "$felds" sec modes --json
check sec_simulate -- "$felds" sec simulate --out sec --json
check sec_simulate_drop -- "$felds" sec simulate --drop drop3 --out sec3 --json
check table_make -- "$felds" table make $coil --out t.csv --json
check fem_force -- "$felds" fem force --gap 1mm --gap 5mm --mesh coarse --json

if [ "$update" != --update ]; then
  # the files behind the JSON, too
  for f in sweep.csv; do
    cmp -s "$f" "$src/tests/golden/$f" && passed=$((passed + 1)) ||
      { failed=$((failed + 1)); echo "FAIL: $f differs from tests/golden/$f"; }
  done
else
  cp sweep.csv "$src/tests/golden/sweep.csv"
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
