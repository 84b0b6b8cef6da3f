#!/usr/bin/env bash
# CLI tests: sweeps and Monte Carlo.
. "$(dirname "$0")/common.sh"

# --- sweeps and Monte Carlo ---
expect 0 '' -- "$felds" sweep --vary gun.distance=0.1:0.3:2 --vary gun.speed=0.1:0.3:2 --out "$tmp/sweep.csv" --json
json_true '.flights == 4 and .outcomes.docked == 4'
if [ "$(wc -l < "$tmp/sweep.csv")" -eq 5 ]; then ok; else ko "sweep rows"; fi
expect 0 '' -- "$felds" sweep --quiet --vary gun.distance=0.1:0.3:2 --out "$tmp/sweep2.csv" --paths "$tmp/paths.png"
if [ "$(head -c 4 "$tmp/paths.png" | od -An -c | tr -d ' ')" = '211PNG' ]; then ok; else ko "sweep --paths wrote no PNG"; fi
expect 2 'a .png, .svg or .pdf' -- "$felds" sweep --vary gun.distance=0.1:0.3:2 --paths "$tmp/paths.jpg"
expect 2 'at most 200 flights' -- "$felds" sweep --vary gun.distance=0.1:0.3:201 --paths "$tmp/paths.png"
# a count past int is refused, not wrapped (4294967298 was 2 flights); a key varied twice too
expect 2 'COUNT 1..10000' -- "$felds" sweep --vary gun.distance=0.1:0.7:4294967298
expect 2 'COUNT 1..10000' -- "$felds" sweep --vary gun.distance=0.1:0.7:2x
expect 2 "drops.drop1.distance: a drop's value" -- "$felds" sweep --vary drops.drop1.distance=0.2:0.3:2
expect 2 'gun.distance: varied twice' -- "$felds" sweep --vary gun.distance=0.1:0.7:2 --vary gun.distance=0.2:0.3:2
expect 2 'probe.mass: varied twice' -- "$felds" montecarlo --runs 4 --dist probe.mass=uniform:0.1:0.3 --dist probe.mass=normal:0.2:0.01
expect 2 "option '--paths' does not go with felds montecarlo" -- "$felds" montecarlo --runs 2 --dist gun.speed=normal:0.3:0.01 --paths "$tmp/p.png"
expect 0 '' -- "$felds" montecarlo --runs 20 --seed 3 --dist gun.speed=normal:0.3:0.01 --json
json_true '.runs == 20 and .p_docked == 1 and (.ci95[0] - 0.8389 | fabs) < 1e-3 and .ci95[1] == 1'
expect 0 '' -- "$felds" montecarlo --runs 30 --seed 5 --dist gun.speed=uniform:0.02:0.3 --dist tether.friction=uniform:0:0.03 --json
cp "$tmp/out" "$tmp/mc1.json"
expect 0 '' -- "$felds" montecarlo --runs 30 --seed 5 --dist gun.speed=uniform:0.02:0.3 --dist tether.friction=uniform:0:0.03 --json
if cmp -s "$tmp/out" "$tmp/mc1.json"; then ok; else ko "Monte Carlo is not reproducible"; fi
# any thread count, and an interrupted run resumed from its checkpoint, give the same answer
# (the bare coil: its exact forces take long enough per run to interrupt between batches)
mc="--runs 300 --seed 9 --dist gun.speed=uniform:0.05:0.3 --set magnet.model=coil --json"
expect 0 '' -- "$felds" montecarlo $mc --threads 1
cp "$tmp/out" "$tmp/mc-one.json"
expect 0 '' -- "$felds" montecarlo $mc --threads 2
if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "Monte Carlo depends on the thread count"; fi
# signal_when SIGNAL FILE LINES -- command...: runs the command and sends it SIGNAL as soon as
# FILE has more than LINES lines (at most 60 s later); its exit status. Job control keeps
# SIGINT from being ignored in the background command.
signal_when() {
  local sig=$1 file=$2 lines=$3
  shift 4
  (
    set -m
    "$@" >/dev/null 2>&1 &
    pid=$!
    for _ in $(seq 6000); do
      kill -0 "$pid" 2>/dev/null || break
      [ "$(cat "$file" 2>/dev/null | wc -l)" -gt "$lines" ] && break
      sleep 0.01
    done
    kill -s "$sig" "$pid" 2>/dev/null
    wait "$pid"
  )
}
# The interruptions must really happen, between batches (16, 64, 256 runs, ...; one thread):
# Ctrl-C after the first batch ends with 130 and part of the runs recorded, a kill after the
# resumed first batch with 137 and more of them (a header line, then a line per run).
signal_when INT "$tmp/ck" 1 -- "$felds" montecarlo $mc --threads 1 --checkpoint "$tmp/ck"
got=$?
lines=$(wc -l <"$tmp/ck")
if [ "$got" -eq 130 ] && [ "$lines" -gt 1 ] && [ "$lines" -lt 301 ]; then ok; else ko "Ctrl-C: exit $got, $lines checkpoint lines"; fi
signal_when KILL "$tmp/ck" "$lines" -- "$felds" montecarlo $mc --threads 1 --checkpoint "$tmp/ck"
got=$?
after=$(wc -l <"$tmp/ck")
if [ "$got" -eq 137 ] && [ "$after" -gt "$lines" ] && [ "$after" -lt 301 ]; then ok; else ko "kill: exit $got, $lines then $after checkpoint lines"; fi
expect 0 '' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck"
if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a resumed Monte Carlo differs"; fi
# a kill can cut the checkpoint's last line: that run is flown again; damage elsewhere is refused
head -n 120 "$tmp/ck" | head -c -9 >"$tmp/ck-cut"
expect 0 '' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-cut"
if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a cut checkpoint resumed differs"; fi
{ head -n 50 "$tmp/ck"; echo '0 0x1p+0 oops'; tail -n 5 "$tmp/ck"; } >"$tmp/ck-bad"
expect 2 'damaged after run 49' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-bad"
# each record carries its run's index and a checksum: a deleted or repeated line, or an
# edited digit anywhere (the last whole line too), is refused
sed '31d' "$tmp/ck" >"$tmp/ck-gap"
expect 2 'damaged after run 29' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-gap"
sed '31p' "$tmp/ck" >"$tmp/ck-twice"
expect 2 'damaged after run 30' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-twice"
awk 'NR == 41 { sub(/ 0x1\.[0-9a-f]/, " 0x1.f") } { print }' "$tmp/ck" >"$tmp/ck-edit"
if ! cmp -s "$tmp/ck" "$tmp/ck-edit"; then ok; else ko "the edit changed nothing"; fi
expect 2 'damaged after run 39' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-edit"
awk -v n="$(wc -l <"$tmp/ck")" 'NR == n { sub(/ 0x1\.[0-9a-f]/, " 0x1.f") } { print }' "$tmp/ck" >"$tmp/ck-last"
expect 2 'damaged after run' -- "$felds" montecarlo $mc --checkpoint "$tmp/ck-last"
# one checkpoint, one run: a second run on it at the same time is refused
(
  "$felds" montecarlo $mc --runs 20000 --threads 1 --checkpoint "$tmp/ck-shared" >/dev/null 2>&1 &
  pid=$!
  for _ in $(seq 3000); do [ -s "$tmp/ck-shared" ] && break; sleep 0.01; done
  "$felds" montecarlo $mc --runs 20000 --threads 1 --checkpoint "$tmp/ck-shared" >"$tmp/out" 2>"$tmp/err"
  echo $? >"$tmp/second-rc"
  kill "$pid" 2>/dev/null
  wait "$pid"
)
if [ "$(cat "$tmp/second-rc")" -eq 2 ] && grep -q 'in use by another run' "$tmp/err"; then ok; else ko "a shared checkpoint: $(cat "$tmp/second-rc") $(head -1 "$tmp/err")"; fi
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
  # (mpirun does not pass Ctrl-C on: the processes get it themselves, as a terminal's would)
  timeout 300 mpirun -np 2 "$felds" montecarlo $mc --threads 1 --checkpoint "$tmp/ck-mpi" >/dev/null 2>&1 &
  pid=$!
  for _ in $(seq 6000); do
    [ "$(cat "$tmp/ck-mpi" 2>/dev/null | wc -l)" -gt 1 ] && break
    sleep 0.01
  done
  pkill -INT -f "^$felds montecarlo .*ck-mpi"
  wait "$pid"
  got=$?
  lines=$(wc -l <"$tmp/ck-mpi")
  if [ "$got" -eq 130 ] && [ "$lines" -gt 1 ] && [ "$lines" -lt 301 ]; then ok; else ko "mpirun Ctrl-C: exit $got, $lines checkpoint lines"; fi
  expect 0 '' -- timeout 300 mpirun -np 2 "$felds" montecarlo $mc --checkpoint "$tmp/ck-mpi"
  if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a Monte Carlo resumed under mpirun differs"; fi
  head -n 120 "$tmp/ck" | head -c -9 >"$tmp/ck-cut"
  expect 0 '' -- timeout 300 mpirun -np 3 "$felds" montecarlo $mc --checkpoint "$tmp/ck-cut"
  if cmp -s "$tmp/out" "$tmp/mc-one.json"; then ok; else ko "a serial checkpoint resumed under mpirun differs"; fi
fi
expect 2 'checkpoint of other runs' -- "$felds" montecarlo --runs 5 --seed 1 --dist gun.speed=uniform:0.1:0.2 --checkpoint "$tmp/ck"
expect 2 'normal:MEAN:SD' -- "$felds" montecarlo --runs 3 --dist gun.speed=gauss:1:2
# a seed out of range is refused, not wrapped; a sweep too large to count is refused, not "0 flights"
expect 2 "--seed: expected a whole number from 0 to 2\\^64 - 1 \\(got '-1'\\)" -- "$felds" montecarlo --runs 3 --seed -1 --dist gun.speed=normal:0.3:0.01
expect 2 "--seed: .*\\(got '99999999999999999999999'\\)" -- "$felds" montecarlo --runs 3 --seed 99999999999999999999999 --dist gun.speed=normal:0.3:0.01
expect 2 'a sweep has at most 1000000 flights' -- "$felds" sweep --vary gun.speed=0.1:0.2:8192 --vary gun.distance=0.1:0.2:8192 --vary probe.mass=0.1:0.2:8192 --vary tether.friction=0:0.1:8192 --vary tether.length=0.5:0.6:8192
expect 2 "--dist: expected key=normal:MEAN:SD or key=uniform:LO:HI, got 'gun.speed=normal:0.3:0.01x'" -- "$felds" montecarlo --runs 3 --dist gun.speed=normal:0.3:0.01x
expect 2 '--rtol: expected a number in .0, 1. .got .2..' -- "$felds" montecarlo --runs 3 --dist gun.speed=normal:0.3:0.01 --rtol 2
expect 2 '--rtol: expected a number in .0, 1. .got .x..' -- "$felds" bench flight --rtol x
expect 2 'give --runs' -- "$felds" montecarlo --dist gun.speed=normal:0.2:0.01
expect 2 'START:STOP:COUNT' -- "$felds" sweep --vary gun.speed=0.1:0.2
expect 2 'probe.mas: unknown key' -- "$felds" sweep --vary probe.mas=0.1:0.2:2 --out "$tmp/bad-sweep.csv"
if [ ! -e "$tmp/bad-sweep.csv" ]; then ok; else ko "a failed sweep left its file"; fi

# a run's values that make the experiment impossible are blamed on --vary or --dist, with the
# run and its values, never on --set
expect 2 '^felds: error: --vary: probe.mass: run 1 \(probe.mass = -0.1\): must be > 0' -- "$felds" sweep --vary probe.mass=-0.1:0.1:3 --out "$tmp/sw-bad.csv"
expect 2 '^felds: error: --dist: probe.mass: run 2 \(probe.mass = -0.31' -- "$felds" montecarlo --runs 10 --dist probe.mass=normal:0.2:1
if [ ! -e "$tmp/sw-bad.csv" ]; then ok; else ko "a refused sweep wrote its CSV"; fi
cli_summary
