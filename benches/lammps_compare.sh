#!/usr/bin/env bash
# granhet against LAMMPS on the same scene, in the same run (issue: performance against
# LAMMPS side by side). The scene is written once by granhet's `vs_lammps` example as a
# LAMMPS data file, so both codes start from the same bits: a periodic hexagonal
# packing of 46,400 disks (diameter 0.01 m, spacing 0.0099 m, jitter up to 2e-4 m,
# density 2650, thickness 1 m), kn 5e9, ks 5e8, mu 0.3, no damping, dt 1e-6 s, 1000
# steps. LAMMPS gives sphere atoms a ball's mass even in 2D, so the data file's
# density is the one that gives the disks' masses (see the vs_lammps example); the
# moments of inertia differ (ball 2/5 m r^2 in LAMMPS, disk 1/2 m r^2 here). As a
# check that both run the same physics, the translational kinetic energy after the
# run is printed for each.
# LAMMPS: `pair_style gran/hertz/history` (the same force law), `fix nve/sphere`,
# `fix enforce2d`, skin 0.001 m (granhet's default: 0.1 of the mean diameter), on 1
# core and with `mpirun -np 2`. granhet with 1 and 2 threads.
#
# Prints, for each run, the loop time (LAMMPS's "Loop time", granhet's time of the
# 1000 steps; setup and the first neighbour build excluded in both), particle-steps
# per second, the ratio granhet / LAMMPS, and peak resident memory per particle (GNU
# time's maximum RSS of each process, summed over MPI ranks); for granhet also the peak
# of the bytes it held on the heap (its RSS less the process itself and the pages the
# allocator keeps).
#
#   bash benches/lammps_compare.sh [STEPS]
#   VS_LAMMPS_GRID=1000x1000 bash benches/lammps_compare.sh 100   # the 1e6-disk variant
#
# (VS_LAMMPS_GRID=COLUMNSxROWS, an even number of rows, sets the packing's size for
# both codes: `vs_lammps` writes the data file and runs the scene at that size.)
#
# Installs Debian's `lammps` package when `lmp` is missing (needs root and the
# Debian mirror).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
STEPS="${1:-1000}"
REPEATS="${REPEATS:-3}"

if ! command -v lmp >/dev/null; then
    echo "== installing LAMMPS (Debian package lammps)"
    apt-get update -qq && apt-get install -y -qq lammps >/dev/null
fi
if [ ! -x /usr/bin/time ]; then
    apt-get update -qq && apt-get install -y -qq time >/dev/null
fi

source "$ROOT/scripts/env.sh" >/dev/null
cargo build --release -q -p dem-core --example vs_lammps
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/vs_lammps"

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
"$BIN" data "$WORK/data.hex"
N=$(awk '/ atoms$/ {print $1; exit}' "$WORK/data.hex")
cat >"$WORK/in.hex" <<EOF
units si
dimension 2
atom_style sphere
boundary p p p
comm_modify vel yes
read_data data.hex
pair_style gran/hertz/history 5e9 5e8 0 0 0.3 0
pair_coeff * *
neighbor 0.001 bin
neigh_modify delay 0 every 1 check yes
fix 1 all nve/sphere
fix 2 all enforce2d
timestep 1e-6
thermo_style custom step ke
thermo $STEPS
run $STEPS
EOF

echo "scene: $N disks (grid ${VS_LAMMPS_GRID:-232x200}), $STEPS steps; best of $REPEATS runs each"
echo

# best (smallest) loop time of REPEATS runs, and the peak RSS of that run
best_lammps() { # ranks
    local ranks=$1 best="" mem=""
    for _ in $(seq "$REPEATS"); do
        rm -f "$WORK"/mem.*
        if [ "$ranks" = 1 ]; then
            (cd "$WORK" && /usr/bin/time -f %M -o mem.0 lmp -in in.hex -log log.lammps -screen none)
        else
            (cd "$WORK" && mpirun --allow-run-as-root --oversubscribe -np "$ranks" \
                sh -c '/usr/bin/time -f %M -o mem.$OMPI_COMM_WORLD_RANK lmp -in in.hex -log log.lammps -screen none')
        fi
        local t kb
        t=$(awk '/^Loop time of/ {print $4}' "$WORK/log.lammps")
        kb=$(cat "$WORK"/mem.* | awk '{s += $1} END {print s}')
        if [ -z "$best" ] || awk -v a="$t" -v b="$best" 'BEGIN {exit !(a < b)}'; then
            best=$t
            mem=$kb
        fi
    done
    echo "$best $mem"
}

best_granhet() { # threads
    local threads=$1 best="" mem="" heap=""
    for _ in $(seq "$REPEATS"); do
        local line t b h
        line=$("$BIN" run "$threads" "$STEPS")
        t=$(sed -E 's/.*loop_s=([^ ]+).*/\1/' <<<"$line")
        b=$(sed -E 's/.*peak_rss_bytes=([^ ]+).*/\1/' <<<"$line")
        h=$(sed -E 's/.*peak_heap_bytes=([^ ]+).*/\1/' <<<"$line")
        if [ -z "$best" ] || awk -v a="$t" -v b="$best" 'BEGIN {exit !(a < b)}'; then
            best=$t
            mem=$((b / 1024))
            heap=$h
        fi
    done
    echo "$best $mem $heap"
}

(cd "$WORK" && lmp -in in.hex -log log.lammps -screen none) # warm-up; version, energy
echo "$(head -1 "$WORK/log.lammps"), $(nproc) cores"
LAMMPS_KE=$(awk '$1 == "Step" {getline; getline; print $2}' "$WORK/log.lammps")
printf '%-8s %-8s %10s %14s %12s %10s\n' cores code loop_s particle_steps/s peak_B/part "ratio"
HEAPS=""
for cores in 1 2; do
    read -r lt lkb < <(best_lammps "$cores")
    read -r gt gkb gheap < <(best_granhet "$cores")
    HEAPS="$HEAPS $cores core(s) $((gheap / N)) B/particle;"
    awk -v c="$cores" -v n="$N" -v s="$STEPS" -v lt="$lt" -v lkb="$lkb" -v gt="$gt" -v gkb="$gkb" 'BEGIN {
        lps = n * s / lt; gps = n * s / gt
        printf "%-8s %-8s %10.3f %14.3e %12.0f %10s\n", c, "LAMMPS", lt, lps, lkb * 1024 / n, ""
        printf "%-8s %-8s %10.3f %14.3e %12.0f %9.2fx\n", c, "granhet", gt, gps, gkb * 1024 / n, gps / lps
    }'
done
echo "granhet's peak heap (bytes allocated at once, from the scene on):$HEAPS"
GRANHET_KE=$("$BIN" run 2 "$STEPS" | sed -E 's/.*kinetic_energy_j=([^ ]+).*/\1/')
echo
echo "translational kinetic energy after $STEPS steps: LAMMPS $LAMMPS_KE J, granhet $GRANHET_KE J"
