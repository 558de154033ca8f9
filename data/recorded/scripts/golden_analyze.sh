#!/bin/bash
# `taskframe analyze --json` of every example recipe and of the 10-minute
# set, one file per recipe, to compare two builds byte for byte (issue 21:
# the reported numbers stay bit-identical).
#
#   data/recorded/scripts/golden_analyze.sh BIN OUTDIR [SET_DIR]
#   data/recorded/scripts/golden_analyze.sh --compare BIN_A BIN_B [SET_DIR]
#
# SET_DIR (default /tmp/bench55) holds the 10-minute set, written by
# `cargo run --release -p taskframe-data-recorded --example load_time -- 0 SET_DIR`
# (recipe.toml there; recipe-*.toml beside it are run too). OUTDIR gets
# <recipe path with / as _>.json, .err and a `status` file (exit code per
# recipe). --compare runs both binaries into temp dirs and lists every
# document that differs; exit status 1 if any does.
# tests/golden/analyze_<set>.json are the documents of examples/data/<set>
# (tests/golden.rs compares them in `cargo test`).
set -u
cd "$(dirname "$0")/../../.."
run() {
  local bin=$1 out=$2 set=$3
  mkdir -p "$out"; : > "$out/status"
  for r in examples/*.toml examples/data/*/recipe.toml examples/data/recipes/*.toml "$set"/recipe*.toml; do
    [ -f "$r" ] || continue
    local n; n=$(echo "$r" | sed 's|/|_|g')
    "$bin" analyze "$r" --json > "$out/$n.json" 2> "$out/$n.err"
    echo "$? $r" >> "$out/status"
  done
}
if [ "${1:-}" = "--compare" ]; then
  a=$(mktemp -d); b=$(mktemp -d); set=${4:-/tmp/bench55}
  run "$2" "$a" "$set"; run "$3" "$b" "$set"
  fail=0
  for f in "$a"/*.json; do
    cmp -s "$f" "$b/$(basename "$f")" || { echo "DIFF $(basename "$f" .json)"; fail=1; }
  done
  cmp -s "$a/status" "$b/status" || { echo "DIFF exit codes:"; diff "$a/status" "$b/status"; fail=1; }
  [ $fail = 0 ] && echo "identical: $(ls "$a"/*.json | wc -l) documents"
  rm -rf "$a" "$b"; exit $fail
fi
run "$1" "$2" "${3:-/tmp/bench55}"
