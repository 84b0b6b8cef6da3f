#!/usr/bin/env bash
# CLI tests: felds design optimise.
. "$(dirname "$0")/common.sh"

d="$felds design optimise"
# --- refusals: exit 2, a message naming what is wrong, nothing written ---
expect 2 'give at least one --vary' -- $d --out "$tmp/no"
expect 2 "magnet.coil.nothing: unknown key" -- $d --vary magnet.coil.nothing=1:2 --out "$tmp/no"
expect 2 "is not a number" -- $d --vary magnet.model=1:2 --out "$tmp/no"
expect 2 "HI must be above LO" -- $d --vary gun.distance=40cm:20cm --out "$tmp/no"
expect 2 "unit" -- $d --vary gun.distance=1kg:2kg --out "$tmp/no"
expect 2 "no figure of a design .*p_docked" -- $d --vary gun.distance=0.2:0.4 --maximise speed --out "$tmp/no"
expect 2 "figure<=LIMIT" -- $d --vary gun.distance=0.2:0.4 --constraint 'magnet.power=13W' --out "$tmp/no"
expect 2 "unit" -- $d --vary gun.distance=0.2:0.4 --constraint 'magnet.power<=13kg' --out "$tmp/no"
expect 2 "one --maximise or --minimise" -- $d --vary gun.distance=0.2:0.4 --maximise reach --minimise reach --out "$tmp/no"
expect 2 "cobyla, bobyqa or subplex" -- $d --vary gun.distance=0.2:0.4 --algorithm newton --out "$tmp/no"
expect 2 "at most --runs" -- $d --vary gun.distance=0.2:0.4 --runs 100 --search-runs 200 --out "$tmp/no"
expect 2 "normal:MEAN:SD" -- $d --vary gun.distance=0.2:0.4 --dist gun.speed=0.2 --out "$tmp/no"
expect 2 "tether.fricton: unknown key" -- $d --vary gun.distance=0.2:0.4 --dist tether.fricton=uniform:0:1 --out "$tmp/no"
# a limit nothing meets: every candidate scored, none kept, the reason of a refusal told
expect 0 'no candidate of [0-9]+ met every limit' -- $d --vary gun.distance=0.2:0.4 \
  --constraint 'magnet.mass<=1kg' --evaluations 4 --starts 1 --out "$tmp/none"
if [ -s "$tmp/none/design_history.csv" ] && [ ! -e "$tmp/none/design_best.yaml" ]; then ok; else ko "none"; fi
expect 0 'the first refused: magnet.coil.r_inner: makes magnet.coil.r_outer .* fail' -- $d --set magnet.model=coil \
  --vary magnet.coil.r_inner=40mm:60mm --evaluations 4 --starts 1 --out "$tmp/none"

# --- a problem with a known optimum (tests/test_design.c checks it against a grid): the coil
# of 13 W (and so of a given copper mass) that reaches farthest, about 60 mm in outer radius ---
coil="--set magnet.model=coil --set magnet.coil.r_inner=5mm --vary magnet.coil.r_outer=10mm:90mm
  --vary magnet.coil.turns=300:5000 --constraint magnet.power<=13W --maximise reach"
expect 0 '' -- $d $coil --starts 2 --out "$tmp/coil" --json
json_true '.found and (.objective.value - 0.03890 | fabs) < 2e-5 and
  (.keys["magnet.coil.r_outer"] - 0.0598 | fabs) < 0.002 and .constraints[0].active and
  .constraints[0].value <= 13 and (.files | length) == 3 and .objective.fresh == null'
cp "$tmp/out" "$tmp/coil.json"
for f in design_history.csv design_history.png design_best.yaml; do
  if [ -s "$tmp/coil/$f" ]; then ok; else ko "design optimise did not write $f"; fi
done
rows=$(($(wc -l <"$tmp/coil/design_history.csv") - 1))
if [ "$rows" -eq "$(jq .candidates "$tmp/coil.json")" ]; then ok; else ko "history rows $rows"; fi
# the best design is an experiment that felds reads back, with the keys found
"$felds" config show "$tmp/coil/design_best.yaml" >"$tmp/best-shown.yaml"
r_outer=$(jq '.keys["magnet.coil.r_outer"] * 1000' "$tmp/coil.json")
if grep -q "r_outer: ${r_outer:0:8}" "$tmp/best-shown.yaml" &&
   grep -q "turns: $(jq '.keys["magnet.coil.turns"]' "$tmp/coil.json")$" "$tmp/best-shown.yaml"
then ok; else ko "design_best.yaml does not hold the keys found"; fi
expect 0 'docked' -- "$felds" fly "$tmp/coil/design_best.yaml"
# the other searches: Subplex, and BOBYQA (limits through an augmented Lagrangian)
expect 0 'limit magnet.power<=13 W +1[23]\.[0-9]+ \(active\)' -- \
  $d $coil --starts 1 --algorithm subplex --out "$tmp/coil-subplex"
if grep -q '^best of [0-9]* candidates: reach = 0.038' "$tmp/out"; then ok; else ko "text"; fi
for alg in subplex bobyqa; do
  expect 0 '' -- $d $coil --starts 1 --algorithm $alg --out "$tmp/coil-$alg" --json
  json_true '.objective.value > 0.0387 and .constraints[0].value <= 13'
done

# --- a trade-off front: the farthest reach for each power, with the copper at most 0.5 kg.
# Its cheap end is the least power that 0.5 kg of copper allows at 12 V through 0.6 mm wire,
# P = V^2 A^2 rho_Cu / (rho m) = 12.27 W; the reach grows with the power along it ---
front="--set magnet.model=coil --set magnet.coil.r_inner=5mm --vary magnet.coil.r_outer=10mm:90mm
  --vary magnet.coil.turns=300:5000 --constraint magnet.copper_mass<=0.5kg
  --pareto reach,magnet.power --pareto-points 3 --starts 1"
expect 0 '' -- $d $front --out "$tmp/front" --json
json_true '.objective == "reach" and .cost == "magnet.power" and (.front | length) == 3 and
  all(.front[]; .feasible) and (.front[0].cost - 12.27 | fabs) < 0.1 and
  .front[0].cost < .front[1].cost and .front[1].cost < .front[2].cost and
  .front[0].objective < .front[1].objective and .front[1].objective < .front[2].objective and
  (.files | length) == 3'
if [ "$(wc -l <"$tmp/front/design_pareto.csv")" -eq 4 ] && [ -s "$tmp/front/design_pareto.png" ]
then ok; else ko "the front's files"; fi
expect 2 'not --maximise' -- $d $front --maximise p_docked --out "$tmp/no"
expect 2 'OBJECTIVE,COST' -- $d --vary gun.distance=0.2:0.4 --pareto reach --out "$tmp/no"
expect 2 'keeps no --checkpoint' -- $d $front --checkpoint "$tmp/ck-front" --out "$tmp/no"

# --- the capture probability on the built-in experiment, with common random numbers ---
# A faster launch loses fewer probes to the tether's friction and hits harder: the best
# launch is the fastest that the load cells' limit on the impact speed allows.
mc="--vary gun.compression=3mm:40mm --dist gun.misalignment=normal:0:0.08
  --dist tether.friction=uniform:0.003:0.02 --dist tether.friction_time=uniform:0.2:1.5
  --constraint impact_speed<=1.05m/s --runs 300 --starts 2 --evaluations 12"
expect 0 '' -- $d $mc --threads 2 --out "$tmp/mc" --json
json_true '.found and .objective.figure == "p_docked" and .objective.value > 0.8 and
  .objective.fresh > 0.8 and .objective.ci95[0] < .objective.fresh and
  .objective.fresh < .objective.ci95[1] and .figures.p_docked_lower < .figures.p_docked and
  .constraints[0].active and .figures.impact_speed <= 1.05'
cp "$tmp/out" "$tmp/mc.json"
# the same on one thread
expect 0 '' -- $d $mc --threads 1 --out "$tmp/mc1" --json
if cmp -s "$tmp/out" <(sed "s|$tmp/mc/|$tmp/mc1/|g" "$tmp/mc.json"); then ok; else ko "one thread differs"; fi
# the searches ran on a quarter of the runs, the best again on all, and once on fresh draws
if awk -F, 'NR > 1 { n[$2 ":" $3]++ } END { exit !(n["0:75"] && n["2:300"] && n["-1:300"] == 1) }' \
    "$tmp/mc/design_history.csv"; then ok; else ko "history's searches and runs"; fi

# --- interrupted (Ctrl-C: exit 130, the best so far written) and resumed from the checkpoint ---
$d $mc --threads 1 --checkpoint "$tmp/ck" --out "$tmp/cut" >/dev/null 2>"$tmp/cut-err" &
pid=$!
for _ in $(seq 3000); do [ "$(cat "$tmp/ck" 2>/dev/null | wc -l)" -gt 4 ] && break; sleep 0.01; done
kill -INT "$pid"
wait "$pid"
got=$?
if [ "$got" -eq 130 ] && grep -q 'resumes from the checkpoint' "$tmp/cut-err" &&
   [ -s "$tmp/cut/design_history.csv" ]; then ok; else ko "interrupted: exit $got"; fi
expect 0 '' -- $d $mc --threads 1 --checkpoint "$tmp/ck" --out "$tmp/mc" --json
if cmp -s "$tmp/out" "$tmp/mc.json"; then ok; else ko "resumed run differs"; fi
expect 2 'another optimisation' -- $d $mc --starts 3 --checkpoint "$tmp/ck" --out "$tmp/no"

# --- under mpirun each candidate's flights are shared, and the answer does not change ---
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
if ! "$felds" --version | grep -q 'MPI yes'; then
  echo "skip: felds built without MPI"
elif ! timeout 60 mpirun -np 2 true >/dev/null 2>&1; then
  echo "skip: mpirun cannot start processes here"
else
  expect 0 '' -- timeout 300 mpirun -np 2 $d $mc --threads 1 --out "$tmp/mc" --json
  if cmp -s "$tmp/out" "$tmp/mc.json"; then ok; else ko "design under mpirun differs"; fi
fi
# the output folder is taken before the search, as every command takes it: a folder another
# run holds is refused at once (the search once ran and wrote into it)
mkdir -p "$tmp/held"
flock "$tmp/held" sleep 60 &
holder=$!
until ! flock -n "$tmp/held" true 2>/dev/null; do sleep 0.1; done
expect 2 'in use by another felds run' -- "$felds" design optimise --vary magnet.coil.turns=500:2000 \
  --maximise reach --out "$tmp/held"
kill "$holder" 2>/dev/null; wait "$holder" 2>/dev/null
if [ ! -e "$tmp/held/design_history.csv" ]; then ok; else ko "the search wrote into a held folder"; fi
cli_summary
