#!/bin/bash
# Wall time of `BIN analyze RECIPE --json` for several binaries, their runs
# interleaved in the same rounds (so that a machine that changes speed
# treats them alike); prints the load average before and after and per
# binary the median [range] in ms. Issue 21's before/after figures:
#
#   data/recorded/scripts/time_analyze.sh 11 /tmp/bench55/recipe.toml /tmp/taskframe-before target/release/taskframe
set -u
N=$1; R=$2; shift 2
echo "# $(date -u '+%F %T') UTC, load average $(cut -d' ' -f1-3 /proc/loadavg), $N rounds"
declare -A W
for _ in $(seq "$N"); do
  for b in "$@"; do
    s=$(date +%s%N); "$b" analyze "$R" --json > /dev/null; e=$(date +%s%N)
    W[$b]="${W[$b]:-} $(( (e - s) / 1000 ))"
  done
done
for b in "$@"; do
  echo "$b: $(echo ${W[$b]} | tr ' ' '\n' | sort -n | awk '{a[NR]=$1} END {m=(NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2; printf "median %.1f ms [%.1f-%.1f] over %d runs", m/1000, a[1]/1000, a[NR]/1000, NR}')"
done
echo "# load average after $(cut -d' ' -f1-3 /proc/loadavg)"
