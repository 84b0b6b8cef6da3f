# What the CLI tests share: run the felds binary and check exit codes, messages, JSON and
# files. Each tests/cli/NAME.sh sources this file and ends with cli_summary.
# Usage: bash tests/cli/NAME.sh path/to/felds path/to/source-tree
set -u
felds=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0

ok() { passed=$((passed + 1)); }
ko() { failed=$((failed + 1)); echo "FAIL: $*"; }

# The path after --out in a command line, or "".
out_of() {
  while [ $# -gt 0 ]; do
    case $1 in --out) echo "${2:-}"; return ;; --out=*) echo "${1#--out=}"; return ;; esac
    shift
  done
}

# expect CODE PATTERN -- command...: exit code CODE, and PATTERN (grep -E) in stdout+stderr.
# A refused command (exit 2) must also leave its --out untouched: what did not exist before
# does not exist after (the error catalogue's promise, docs/errors.md).
expect() {
  local code=$1 pattern=$2
  shift 3
  local out existed=1
  out=$(out_of "$@")
  [ -n "$out" ] && [ ! -e "$out" ] && existed=0
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [ "$got" -ne "$code" ]; then
    ko "$* -> exit $got, expected $code"; sed 's/^/    /' "$tmp/err" | head -5; return
  fi
  if [ "$code" -eq 2 ] && [ "$existed" -eq 0 ] && [ -e "$out" ]; then
    ko "$* -> refused, but wrote $out"; return
  fi
  if [ -n "$pattern" ] && ! cat "$tmp/out" "$tmp/err" | grep -q -E -- "$pattern"; then
    ko "$* -> output lacks /$pattern/"; sed 's/^/    /' "$tmp/out" "$tmp/err" | head -5; return
  fi
  ok
}

# json_true FILTER: the last command's stdout is exactly one JSON object satisfying FILTER.
json_true() {
  if jq -e -s 'length == 1 and (.[0] | type) == "object"' "$tmp/out" >/dev/null 2>&1 &&
     jq -e "$1" "$tmp/out" >/dev/null 2>&1; then ok; else ko "json: $1"; head -c 300 "$tmp/out"; echo; fi
}

# page_draws PAGE MIN: headless Chromium loads PAGE (a felds report) and draws every one of
# its figures, of which there are MIN or more (the page's body counts them once loaded).
page_draws() {
  local figures
  figures=$(grep -o '<img' "$1" | wc -l)
  if ! command -v chromium >/dev/null; then ko "chromium is not installed (scripts/setup.sh installs it)"; return; fi
  chromium --headless --no-sandbox --disable-gpu --virtual-time-budget=10000 --dump-dom \
    "file://$1" 2>/dev/null | grep -q "data-figures=\"$figures/$figures\"" && [ "$figures" -ge "$2" ] &&
    ok || ko "chromium does not draw all $figures figures of $1"
}

# The closing line ctest and CI read; the exit status says whether all passed.
cli_summary() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
