#!/usr/bin/env bash
# CLI tests, the test of record of the analysis chain: the built-in campaign recorded with a
# known truth (the pull 1.33 times the model's, Table 4.1's frictions, drops 4 and 5 jammed at
# 1.5 and 1.0 s), then felds report: every drop's outcome as recorded, and every fitted value
# within three of its stated standard errors (the fit's and the cameras' clocks') of the truth.
. "$(dirname "$0")/common.sh"

expect 0 '' -- "$felds" synth campaign --set magnet.force_scale=1.33 --out "$tmp/camp" --json
expect 0 '' -- "$felds" report "$tmp/camp/campaign.yaml" --out "$tmp/rep" --json
cp "$tmp/out" "$tmp/report.json"
json_true '.agreeing == 5 and .recorded == 5
  and ([.drops[] | .docked] == [true, true, true, false, false])'
# truth per drop: friction (N), jam start (s); the launch speed is the model's flight's
truth='{"drop1": [0.010, null], "drop2": [0.006, null], "drop3": [0.003, null],
        "drop4": [0.006, 1.5], "drop5": [0.006, 1.0]}'
jq -r --argjson truth "$truth" '.drops[] | .drop as $d | .simulated.launch_speed_m_s as $v
  | .parameters | to_entries[] | .key as $k
  | ({scale: 1.33, friction: $truth[$d][0], speed: $v, jam_start: $truth[$d][1]}[$k]) as $t
  | "\($d) \($k) \(.value.value) \(.value.stderr) \(.value.clock_stderr) \($t)"' \
  "$tmp/report.json" >"$tmp/pulls"
while read -r drop name value stderr clock want; do
  pull=$(awk -v v="$value" -v e="$stderr" -v t="$want" 'BEGIN { printf "%.2f", (v - t) / e }')
  echo "  $drop $name: $value +- $stderr (clocks $clock), truth $want: $pull sigma"
  if awk -v p="$pull" -v c="$clock" 'BEGIN { exit !(p > -3 && p < 3 && c > 0) }'; then ok
  else ko "$drop $name is $pull standard errors from the truth"; fi
done <"$tmp/pulls"
if [ "$(wc -l <"$tmp/pulls")" -eq 15 ]; then ok; else ko "not 15 fitted values"; fi

cli_summary
