#!/usr/bin/env bash
# CLI tests: every value of every option checked where it enters. Generated from felds's own
# table of what each option takes (felds help options) and from every command's help, so that
# a new option is covered without a new test: an option whose help shows a value but which the
# table does not know fails here until its kind is stated.
. "$(dirname "$0")/common.sh"

"$felds" help options >"$tmp/rules"
families=$("$felds" --help | awk '/^commands:/ {f = 1; next} f && /^  [a-z]/ {print $1}')
declare -A subs usage
for c in $families; do
  subs[$c]=$("$felds" "$c" --help | grep -oE "felds $c [a-z]+" | awk '{print $3}' | sort -u | tr '\n' ' ')
  # each sub-command's usage lines, to walk an option on the sub-commands that take it
  while IFS=: read -r s text; do usage[$c.$s]=$text; done < <("$felds" "$c" --help | awk -v fam="$c" '
    { line = $0; while (match(line, "felds " fam " [a-z]+")) {
        s = substr(line, RSTART + length("felds " fam " "), RLENGTH - length("felds " fam " "))
        line = substr(line, RSTART + RLENGTH) }
      if (s != "") text[s] = text[s] " " $0 }
    /^$/ {s = ""}
    END {for (k in text) print k ":" text[k]}')
done
# the sub-commands of c whose usage shows option (all of them when none does)
subs_taking() {
  local c=$1 option=$2 s found=""
  for s in ${subs[$c]}; do
    case "${usage[$c.$s]:-} " in *" $option "* | *"[$option "* | *"[$option]"*) found="$found $s" ;; esac
  done
  echo "${found:-${subs[$c]}}"
}

# every option that the help shows with a value is in the table (or common to every command)
for c in $families; do
  for s in "" ${subs[$c]}; do
    for o in $("$felds" $c $s --help | grep -oE -- "--[a-z][a-z0-9-]* [A-Z][A-Za-z0-9_,.:|=/-]*" |
               awk '{print substr($1, 3)}' | sort -u); do
      case $o in set | out | cache) continue ;; esac
      if awk -v c="$c" -v o="--$o" '$0 ~ "^"c" " || $0 ~ " "c" " || /^\(every command\)/ {
             for (i = 1; i <= NF; i++) if ($i == o) found = 1 } END {exit !found}' "$tmp/rules"; then ok
      else ko "felds $c $s --$o takes a value that felds help options does not list"; fi
    done
  done
done

# each listed option, on each command (and sub-command) it belongs to, refuses what is not a
# value of its kind, naming the option, with exit 2: never read as something else
while read -r line; do
  option=$(grep -oE -- '--[a-z][a-z0-9-]*' <<<"$line" | head -1)
  kind=$(awk -v o="$option" '{for (i = 1; i < NF; i++) if ($i == o) print $(i + 1)}' <<<"$line")
  commands=${line%%--*}
  case $commands in "(every command)"*) commands=$families ;; esac
  if [ "$kind" = text ]; then values=(""); else values=("" nan -inf 1e999 1x "1,,2"); fi
  for c in $commands; do
    for s in "" $(subs_taking "$c" "$option"); do
      [ -n "$s" ] || [ -z "${subs[$c]// /}" ] || continue
      for v in "${values[@]}"; do
        expect 2 "$option" -- "$felds" $c $s "$option" "$v"
      done
    done
  done
done <"$tmp/rules"

# a value passed with its unit as a separate argument is named as such, not "cannot open"
expect 2 "'mm' looks like a unit: give a value and its unit as one argument, --r-inner 25mm" -- "$felds" coil design --r-inner 25 mm
expect 2 "'m' looks like a unit" -- "$felds" field --at 0,0,1 m
cli_summary
