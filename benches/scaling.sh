#!/usr/bin/env bash
# Cost per particle-step from 10^3 to 10^6 disks, frictional (Eq. 2 with rotation) and
# frictionless rotation-free, on the dense periodic packing of the step bench (every
# disk starts with six overlapping neighbours), peak resident memory per particle and
# the peak of the bytes allocated on the heap per particle (the process itself and the
# allocator's kept pages are the difference).
# Each size runs about 3e7 particle-steps (at least 100 steps); best of REPEATS runs.
#
#   bash benches/scaling.sh            # all cores
#   RAYON_NUM_THREADS=1 bash benches/scaling.sh
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REPEATS="${REPEATS:-3}"
source "$ROOT/scripts/env.sh" >/dev/null
cargo build --release -q -p dem-core --example footprint
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/footprint"

printf '%-10s %-13s %8s %12s %14s %12s %12s\n' disks physics steps ns/p-step p-steps/s \
    peak_B/part heap_B/part
for n in 1000 10000 100000 1000000; do
    steps=$((30000000 / n))
    [ "$steps" -lt 100 ] && steps=100
    for physics in frictional frictionless; do
        best="" mem="" heap=""
        for _ in $(seq "$REPEATS"); do
            out=$("$BIN" "$n" "$physics" "$steps")
            rate=$(awk '/particle-steps/ {print $(NF-1)}' <<<"$out")
            peak=$(sed -nE 's/.*peak RSS ([0-9]+) B\/particle.*/\1/p' <<<"$out")
            hp=$(sed -nE 's/.*peak heap ([0-9]+) B\/particle.*/\1/p' <<<"$out")
            disks=$(awk '/^n / {print $2}' <<<"$out")
            if [ -z "$best" ] || awk -v a="$rate" -v b="$best" 'BEGIN {exit !(a > b)}'; then
                best=$rate
                mem=$peak
                heap=$hp
            fi
        done
        awk -v n="$disks" -v p="$physics" -v s="$steps" -v r="$best" -v m="$mem" -v h="$heap" \
            'BEGIN {printf "%-10s %-13s %8d %12.1f %14.3e %12s %12s\n", n, p, s, 1e9 / r, r, m, h}'
    done
done
