#!/usr/bin/env bash
# CLI tests: usage, help, version, coil design, experiment files.
. "$(dirname "$0")/common.sh"

# --- usage, help, version ---
expect 0 '^felds [0-9]+\.[0-9]+\.[0-9]+$' -- "$felds" --version
expect 0 '^parallel: OpenMP (yes|no), MPI (yes|no)$' -- "$felds" --version
expect 0 '^parts: FEM yes, figures yes, media yes$' -- "$felds" --version
expect 2 'usage: felds' -- "$felds"
expect 2 "unknown command 'bogus'" -- "$felds" bogus
expect 0 'demo' -- "$felds" --help
expect 0 'usage: felds coil design' -- "$felds" help coil
expect 0 'usage: felds coil design' -- "$felds" coil design --help
expect 0 'usage: felds config show' -- "$felds" config --help
expect 2 "unknown command 'nope'" -- "$felds" help nope
# help, for every command and sub-command its usage and exit 0 wherever --help stands, with an
# experiment that the command would refuse and an unknown option beside it: help loads nothing
for c in $("$felds" --help | awk '/^commands:/ {f = 1; next} f && /^  [a-z]/ {print $1}'); do
  for s in "" $("$felds" "$c" --help | grep -oE "felds $c [a-z]+" | awk '{print $3}' | sort -u); do
    expect 0 "usage: felds $c" -- "$felds" $c $s --set probe.model=dipole --bogus --help
  done
done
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
expect 0 '' -- "$felds" coil design --set magnet.model=coil --set magnet.coil.turns=2200 --json
json_true '.turns == 2200'
expect 2 'magnet.core.height: must be > magnet.coil.length' -- "$felds" coil design --set magnet.coil.turns=2200
# where each value comes from: the built-in file's line and its comment, derived, a default
expect 0 'mass: 218 g  # line [0-9]+: weighed \(§5.3.1\)' -- "$felds" config show --sources
expect 0 'height: 40 mm  # line [0-9]+: assumed' -- "$felds" config show --sources
expect 0 'length: 26.4 mm  # derived' -- "$felds" config show --sources
expect 0 'distance: 30 cm  # a default, a drop or --set' -- "$felds" config show --sources --set gun.distance=30cm
expect 0 'density: 7874 kg/m\^3  # derived' -- "$felds" config show --sources --set magnet.core.material=soft-iron
expect 2 '--sources goes with config show' -- "$felds" config check "$src/data/felds2014.yaml" --sources
# a file the experiment names must exist for config check to pass
"$felds" config show --set magnet.core.material=table --set magnet.core.bh_table=nothere.csv >"$tmp/bh.yaml"
line=$(grep -n 'bh_table:' "$tmp/bh.yaml" | cut -d: -f1)
expect 2 "bh.yaml:$line: magnet.core.bh_table: .*nothere.csv: cannot be read" -- "$felds" config check "$tmp/bh.yaml"
expect 2 '--set: tether.friction_table: /nope.csv: cannot be read' -- "$felds" config check "$src/data/felds2014.yaml" --set tether.friction_table=/nope.csv
# and each table it names is one: read as the commands read it (both were called valid)
printf 'H_A/m,B_T\n0,0\n100,0.5\n50,0.8\n1000,1.5\n' >"$tmp/bh-down.csv"
expect 2 'bh-down.csv: row 3: H must increase' -- "$felds" config check "$src/data/felds2014.yaml" \
  --set magnet.core.material=table --set magnet.core.bh_table="$tmp/bh-down.csv"
printf 'hello\n' >"$tmp/not-a-table.csv"
expect 2 'not-a-table.csv:1: the header needs x, z, fx and fz' -- "$felds" config check "$src/data/felds2014.yaml" \
  --set magnet.model=table --set magnet.table.file="$tmp/not-a-table.csv" --set magnet.face_radius=5cm
expect 2 'felds: error: --r-outer: must be > r_inner' -- "$felds" coil design --r-outer 10mm
expect 2 "felds: error: --voltage: unit 'kg'" -- "$felds" coil design --voltage 12kg
expect 2 'felds: error: --fill' -- "$felds" coil design --fill 0.95
expect 2 'felds: error: --set: probe.mas: unknown key' -- "$felds" coil design --set probe.mas=1
expect 2 'felds: error: --set: probe.mass: must be > 0' -- "$felds" coil design --set probe.mass=-1g
expect 2 'cannot open' -- "$felds" coil design --keep-electrical "$tmp/none.yaml"

# --- experiment files ---
# what would be silently ignored or would silently win is refused, with its line
printf 'felds: 1\n---\nfelds: 1\n' >"$tmp/two-docs.yaml"
expect 2 'two-docs.yaml:3: a second YAML document' -- "$felds" config check "$tmp/two-docs.yaml"
{ cat "$src/data/felds2014.yaml"; printf 'magnet.coil.r_inner: 30 mm\n'; } >"$tmp/dotted.yaml"
expect 2 'dotted.yaml:[0-9]+: magnet.coil.r_inner: a dotted key in a file' -- "$felds" config check "$tmp/dotted.yaml"
# line numbers past 65535 are right
{ for i in $(seq 70000); do echo "# $i"; done; sed 's/mass: 218 g/mass: -1 g/' "$src/data/felds2014.yaml"; } >"$tmp/long.yaml"
line=$(grep -n 'mass: -1 g' "$tmp/long.yaml" | cut -d: -f1)
expect 2 "long.yaml:$line: probe.mass: must be > 0" -- "$felds" config check "$tmp/long.yaml"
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

sed 's/^  mass: 218 g/  mas: 218 g/' "$src/data/felds2014.yaml" >"$tmp/bad.yaml"
line=$(grep -n '^  mas: ' "$tmp/bad.yaml" | cut -d: -f1)
expect 2 "^felds: error: $tmp/bad.yaml:$line: probe.mas: unknown key$" -- "$felds" config check "$tmp/bad.yaml"
sed 's/^  mass: 218 g/  mass: -218 g/' "$src/data/felds2014.yaml" >"$tmp/neg.yaml"
expect 2 "^felds: error: $tmp/neg.yaml:$line: probe.mass: must be > 0$" -- "$felds" config check "$tmp/neg.yaml"
sed 's/^  mass: 218 g/  mass: 218 cm/' "$src/data/felds2014.yaml" >"$tmp/unit.yaml"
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


# outputs through symbolic links and to special files: the link stays, its target (made if
# the link dangles) gets the file; a device or pipe is written, never replaced
printf 'x_m,y_m,z_m\n0,0,0.05\n' >"$tmp/one.csv"
coil="--set magnet.model=coil"
ln -s "$tmp/real.csv" "$tmp/link.csv"
expect 0 '' -- "$felds" field $coil --points "$tmp/one.csv" --out "$tmp/link.csv"
if [ -L "$tmp/link.csv" ] && [ "$(head -1 "$tmp/real.csv" | cut -d, -f1)" = x_m ]; then ok; else ko "a CSV through a dangling symbolic link"; fi
expect 0 '' -- "$felds" field $coil --points "$tmp/one.csv" --out "$tmp/link.csv"
if [ -L "$tmp/link.csv" ] && [ -f "$tmp/real.csv" ] && [ ! -L "$tmp/real.csv" ]; then ok; else ko "a CSV through a symbolic link, again"; fi
expect 0 '' -- "$felds" field $coil --points "$tmp/one.csv" --out /dev/null
if [ -c /dev/null ]; then ok; else ko "/dev/null was replaced"; fi
expect 0 'bx_T' -- "$felds" field $coil --points "$tmp/one.csv" --out /dev/stdout
ln -s /dev/null "$tmp/null.png"
expect 0 '' -- "$felds" sweep --vary gun.speed=0.2:0.3:2 --paths "$tmp/null.png" --out "$tmp/sw-null.csv"
if [ -L "$tmp/null.png" ] && [ -c /dev/null ]; then ok; else ko "a figure through a link to /dev/null"; fi
mkdir -p "$tmp/adir"
expect 2 'is a directory' -- "$felds" field $coil --points "$tmp/one.csv" --out "$tmp/adir"
ln -s "$tmp/loop-b" "$tmp/loop-a" && ln -s "$tmp/loop-a" "$tmp/loop-b"
expect 2 'symbolic links go round' -- "$felds" field $coil --points "$tmp/one.csv" --out "$tmp/loop-a"
if [ -z "$(find "$tmp" -name '*.tmp.*')" ]; then ok; else ko "temporary files left behind"; fi
# a run takes its output folder whole: one that another run holds is refused
mkdir -p "$tmp/held"
flock -n "$tmp/held" sleep 1.5 &
holder=$!
sleep 0.3
expect 2 'in use by another felds run' -- "$felds" campaign --out "$tmp/held"
wait "$holder"
expect 0 '' -- "$felds" campaign --out "$tmp/held" --json
# a kill request (SIGTERM) or a hang-up removes what was being written: no *.tmp.* is left
"$felds" montecarlo --runs 200000 --dist gun.speed=uniform:0.1:0.3 --set magnet.model=coil --threads 1 --quiet --out "$tmp/runs.csv" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 3000); do ls "$tmp"/runs.csv.tmp.* >/dev/null 2>&1 && break; sleep 0.01; done
kill -TERM "$pid"; wait "$pid"; got=$?
if [ "$got" -eq 143 ] && ! ls "$tmp"/runs.csv* >/dev/null 2>&1; then ok; else ko "SIGTERM: exit $got, left $(ls "$tmp" | grep runs.csv)"; fi
# values no solver can take are refused by config check with their key
expect 2 'probe.radius: 1e\+308 m is beyond what felds takes' -- "$felds" config check "$src/data/felds2014.yaml" --set probe.radius=1e308
expect 2 'probe.mass: 1e-303 kg is below what felds takes' -- "$felds" config check "$src/data/felds2014.yaml" --set "probe.mass=1e-300 g"
expect 2 'gun.speed: 1e\+300 m/s is beyond' -- "$felds" fly --set gun.speed=1e300
expect 0 '' -- "$felds" config check "$src/data/felds2014.yaml" --set gun.offset_x=0
# keys given but not used are a warning on stderr, with their file and line, and the run
# goes on; the built-in experiment's own keys are never the user's slip
sed 's/^  mass: 218 g/  mass: 218 g\n  moment: 0.5 A m^2/' "$src/data/felds2014.yaml" >"$tmp/moment.yaml"
line=$(grep -n '^  moment:' "$tmp/moment.yaml" | cut -d: -f1)
expect 0 "warning: $tmp/moment.yaml:$line: probe.moment: not used: an iron sphere has no moment" -- "$felds" config check "$tmp/moment.yaml"
expect 0 'warning: --set: magnet.core.mu_r: not used' -- "$felds" config check "$src/data/felds2014.yaml" --set magnet.core.mu_r=500
expect 0 '' -- "$felds" config show --set probe.model=dipole --set probe.moment=0.5
if ! grep -q 'warning' "$tmp/err"; then ok; else ko "the built-in experiment's keys were warned of: $(head -1 "$tmp/err")"; fi
expect 2 'give --turns or --length, not both' -- "$felds" coil design --turns 1000 --length 2cm
# a check between two keys that an override broke is the override's error, not the file's
expect 2 '^felds: error: --set: magnet.coil.r_inner: makes magnet.coil.r_outer \(.*felds2014.yaml:[0-9]+\) fail: must be > magnet.coil.r_inner \(0.04 m\)' -- "$felds" config check "$src/data/felds2014.yaml" --set magnet.coil.r_inner=40mm
cli_summary
