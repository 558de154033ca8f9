#!/usr/bin/env bash
# Honest ratios (issue 21): every row of the performance table, the project
# and its peer run interleaved in the same rounds, pinned to one core, so
# that both see the same state of a noisy machine. Prints, per row, the
# median [min–max] over the rounds of each side and the ratio of the medians
# (how many times faster taskframe is). docs/performance.md quotes only
# figures printed by this script.
#
#   bash benches/side_by_side.sh            # all rows, 6 rounds, core 1
#   ROUNDS=8 CORE=0 ROWS="dtw-distance dmp" bash benches/side_by_side.sh
#   BEFORE=/tmp/tgt-old/release bash benches/side_by_side.sh
#
# With BEFORE (a directory holding an older commit's release binaries
# `taskframe-side-by-side` and `taskframe`, e.g. built by
#   git worktree add /tmp/wt-old OLD_COMMIT
#   (cd /tmp/wt-old && CARGO_TARGET_DIR=/tmp/tgt-old \
#       cargo build --release -p taskframe-side-by-side -p taskframe)
# ) every round also measures that build, in the same rounds as the current
# one and the peer, and the table gains its median and the after/before
# ratio: before and after from one run, not from two moments.
#
# Peers (Python only here, never in the tests):
#   pip install dtaidistance==2.5.1 numpy          # DTW rows
#   pip install movement_primitives==0.9.1 pytransform3d   # DMP row
#   pip install adaptive-oscillator==0.2.1         # AFO row
#   pip install pin                                # pinocchio 4.x (C++ headers and libraries)
#   apt-get install libeigen3-dev liburdfdom-headers-dev   # to build the pinocchio C++ peer
#   pip install mujoco                             # arm pressing a tool
#   pip install numpy scipy pandas                 # analyze
# Every row runs on core $CORE, except analyze: both of its sides on the
# cores $ANALYZE_CPUS (default all), since the tool overlaps its stages on
# two cores by design (numpy/scipy uses one).
# A row whose peer is missing prints `n/a` for it and the script goes on.
#
# Project side: `taskframe-side-by-side ROW` (benches/src/main.rs, one
# measurement, one number) and `taskframe analyze` of the 10-minute set
# (written once to $DATA by the `load_time` example). Peer side:
# benches/peers/. Each side reports the same quantity (see each program's
# header): dtw ms per call, dmp µs per fit + rollout, afo ns per sample,
# dynamics µs per RNEA + CRBA + J + Λ, sim real-time factor (higher is
# better), analyze s wall.
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${ROUNDS:-6}
CORE=${CORE:-1}
ROWS=${ROWS:-"dtw-distance dtw-path dmp afo dynamics sim analyze"}
DATA=${DATA:-/tmp/taskframe-side-by-side-55mb}
PY=${PYTHON:-python3}
OUT=target/side-by-side
mkdir -p "$OUT"

echo "# side_by_side.sh, $(date -u '+%Y-%m-%d %H:%M:%S UTC'), commit $(git rev-parse --short HEAD 2>/dev/null || echo ?)"
echo "# $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; pinned to core $CORE (analyze: cores ${ANALYZE_CPUS:-all}); $ROUNDS rounds"

# Builds quietly (other crates' warnings would clutter the table).
if ! { cargo build --release -q -p taskframe-side-by-side -p taskframe &&
    cargo build --release -q -p taskframe-data-recorded --example load_time; } 2> "$OUT/build.log"; then
    cat "$OUT/build.log" >&2
    exit 1
fi
BIN=target/release/taskframe-side-by-side
if [ ! -f "$DATA/recipe.toml" ]; then
    target/release/examples/load_time 0 "$DATA" > /dev/null
fi

# pinocchio C++ peer: built once (header-only templates, several minutes).
PIN_PREFIX=$($PY -c 'import cmeel, os; print(cmeel.__path__[0] + ".prefix")' 2>/dev/null || true)
if [ ! -x "$OUT/pinocchio_dynamics" ] && [ -n "$PIN_PREFIX" ] && [ -d /usr/include/eigen3 ]; then
    echo "# building the pinocchio C++ peer (once)..."
    g++ -O3 -DNDEBUG -std=c++17 -w \
        -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
        -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
        -I/usr/include/eigen3 -I"$PIN_PREFIX/include" benches/peers/pinocchio_dynamics.cpp \
        -o "$OUT/pinocchio_dynamics" -L"$PIN_PREFIX/lib" -Wl,-rpath,"$PIN_PREFIX/lib" \
        -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem \
        -lboost_serialization || echo "# pinocchio C++ peer did not build"
fi

pin() { taskset -c "$CORE" "$@"; }
# analyze uses both cores by design (stages overlapped); both sides of that
# row get the same set of cores, all of them unless ANALYZE_CPUS says.
ANALYZE_CPUS=${ANALYZE_CPUS:-0-$(($(nproc) - 1))}
pin_all() { taskset -c "$ANALYZE_CPUS" "$@"; }

# Wall time of a command in seconds (for analyze).
wall() {
    local t0=$EPOCHREALTIME
    "$@" > /dev/null
    echo "$EPOCHREALTIME $t0" | awk '{printf "%.4f\n", $1 - $2}'
}

# One measurement of one side of a row: prints a number, or n/a.
measure() {
    local row=$1 side=$2 v
    if [ "$side" = project ] || [ "$side" = before ]; then
        local tf=target/release/taskframe sbs=$BIN
        if [ "$side" = before ]; then
            tf=$BEFORE/taskframe sbs=$BEFORE/taskframe-side-by-side
        fi
        case $row in
            analyze) v=$(wall pin_all "$tf" analyze "$DATA/recipe.toml" --json 2>/dev/null) || true ;;
            *) v=$(pin "$sbs" "$row" 2>/dev/null) || true ;;
        esac
    else
        case $row in
            dtw-distance) v=$(pin $PY benches/peers/dtw.py distance 2>/dev/null) || true ;;
            dtw-path) v=$(pin $PY benches/peers/dtw.py path 2>/dev/null) || true ;;
            dmp) v=$(pin $PY benches/peers/dmp.py 2>/dev/null) || true ;;
            afo) v=$(pin $PY benches/peers/afo.py 2>/dev/null) || true ;;
            dynamics) v=$(pin "$OUT/pinocchio_dynamics" robots/model/urdf/lwr4plus.urdf 2>/dev/null) || true ;;
            sim) v=$(pin $PY benches/peers/mujoco_press.py 2>/dev/null) || true ;;
            analyze) v=$(pin_all $PY benches/peers/analyze_numpy.py "$DATA" 2>/dev/null) || true ;;
        esac
    fi
    echo "${v:-n/a}" | tail -n 1
}

if [ -n "${BEFORE:-}" ]; then
    for exe in taskframe taskframe-side-by-side; do
        if [ ! -x "$BEFORE/$exe" ]; then
            echo "side_by_side.sh: BEFORE=$BEFORE has no executable $exe" >&2
            exit 2
        fi
    done
    echo "# before: $BEFORE ($("$BEFORE/taskframe" --version 2>/dev/null || echo ?))"
fi

declare -A P Q B
echo "# load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq "$ROUNDS"); do
    for row in $ROWS; do
        # Alternate which side goes first, so neither always follows the other.
        # With BEFORE, the three sides rotate: project, peer, before; then
        # peer, before, project; then before, project, peer.
        if [ -n "${BEFORE:-}" ]; then
            case $((r % 3)) in
                1) order="project peer before" ;;
                2) order="peer before project" ;;
                0) order="before project peer" ;;
            esac
        elif [ $((r % 2)) -eq 1 ]; then
            order="project peer"
        else
            order="peer project"
        fi
        for side in $order; do
            v=$(measure "$row" "$side" || echo n/a)
            case $side in
                project) P[$row]="${P[$row]:-} $v" ;;
                peer) Q[$row]="${Q[$row]:-} $v" ;;
                before) B[$row]="${B[$row]:-} $v" ;;
            esac
        done
    done
    echo "# round $r done, load average $(cut -d' ' -f1-3 /proc/loadavg)"
done

# median [min–max] of a list of numbers (n/a entries skipped).
stats() {
    tr ' ' '\n' | grep -E '^[0-9.]+$' | sort -g | awk '
        { v[NR] = $1 }
        END {
            if (NR == 0) { print "n/a"; exit }
            m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
            printf "%.4g [%.4g–%.4g] (%d)\n", m, v[1], v[NR], NR
        }'
}

unit() {
    case $1 in
        dtw-*) echo "ms per call" ;;
        dmp) echo "µs per fit + rollout" ;;
        afo) echo "ns per sample" ;;
        dynamics) echo "µs per call" ;;
        sim) echo "× real time (higher is better)" ;;
        analyze) echo "s wall" ;;
    esac
}

peer_name() {
    case $1 in
        dtw-*) echo "dtaidistance 2.5.1 (C)" ;;
        dmp) echo "movement_primitives 0.9.1 (rk4-cython)" ;;
        afo) echo "adaptive-oscillator 0.2.1" ;;
        dynamics) echo "pinocchio (C++, -O3)" ;;
        sim) echo "MuJoCo (Python control loop)" ;;
        analyze) echo "numpy/scipy/pandas" ;;
    esac
}

echo
if [ -n "${BEFORE:-}" ]; then
    echo "| row | unit | taskframe median [range] (rounds) | peer | peer median [range] (rounds) | ratio | before median [range] (rounds) | after / before |"
    echo "|---|---|---|---|---|---|---|---|"
else
    echo "| row | unit | taskframe median [range] (rounds) | peer | peer median [range] (rounds) | ratio |"
    echo "|---|---|---|---|---|---|"
fi
for row in $ROWS; do
    sp=$(echo "${P[$row]}" | stats)
    sq=$(echo "${Q[$row]}" | stats)
    mp=${sp%% *}
    mq=${sq%% *}
    if [ "$mp" = n/a ] || [ "$mq" = n/a ]; then
        ratio=n/a
    elif [ "$row" = sim ]; then
        ratio=$(awk -v a="$mp" -v b="$mq" 'BEGIN { printf "%.3g×", a / b }')
    else
        ratio=$(awk -v a="$mp" -v b="$mq" 'BEGIN { printf "%.3g×", b / a }')
    fi
    if [ -n "${BEFORE:-}" ]; then
        sb=$(echo "${B[$row]:-}" | stats)
        mb=${sb%% *}
        if [ "$mp" = n/a ] || [ "$mb" = n/a ]; then
            ab=n/a
        else
            # after / before of the measured quantity (for sim a real-time
            # factor: above 1 is faster; for the others a time: below 1 is).
            ab=$(awk -v a="$mp" -v b="$mb" 'BEGIN { printf "%.3g", a / b }')
        fi
        echo "| $row | $(unit "$row") | $sp | $(peer_name "$row") | $sq | $ratio | $sb | $ab |"
    else
        echo "| $row | $(unit "$row") | $sp | $(peer_name "$row") | $sq | $ratio |"
    fi
done
echo
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg); $(date -u '+%H:%M:%S UTC')"
