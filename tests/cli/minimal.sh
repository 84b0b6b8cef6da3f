#!/usr/bin/env bash
# CLI tests of a felds built without its optional parts (-DFELDS_FEM=OFF -DFELDS_PLOT=OFF
# -DFELDS_MEDIA=OFF):
# what needs them fails with a clear message and exit 1, everything else works.
. "$(dirname "$0")/common.sh"

expect 0 '^parts: FEM no, figures no, media no$' -- "$felds" --version
# the built-in magnet is a pot core, which needs the FEM; its bare coil flies without
expect 1 'built without the FEM' -- "$felds" fly
expect 0 '' -- "$felds" fly --set magnet.model=coil --json
json_true '.outcome == "docked" and (.launch_speed - 0.225610 | fabs) < 1e-6'
expect 0 '' -- "$felds" montecarlo --set magnet.model=coil --runs 20 --seed 3 --dist gun.speed=normal:0.3:0.01 --json
json_true '.runs == 20 and .p_docked == 1'
expect 1 'built without the FEM' -- "$felds" fem force --gap 1mm
expect 1 'built without figures' -- "$felds" fly --set magnet.model=coil --out "$tmp/fly"
expect 1 'built without images and videos' -- "$felds" synth drop --set magnet.model=coil --video png --out "$tmp/synth"
if [ ! -e "$tmp/synth" ]; then ok; else ko "synth without media wrote its folder"; fi
cli_summary
