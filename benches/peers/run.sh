#!/usr/bin/env bash
# Side by side on this machine: LAMMPS granular (gran/hooke/history), LAMMPS harmonic bonds +
# granular contacts, LAMMPS peri/lps, and mca's elastic and elastic-plastic MCA, on the same-size
# 3D block (about 1e5 particles), in alternating rounds so that the machine's drift hits every
# code alike. Prints particle-steps per second per round, the medians and the ratios to LAMMPS
# granular. Not part of CI (it takes a few minutes and installs LAMMPS if missing).
#
#   benches/peers/run.sh                 # 3 rounds, one core each
#   ROUNDS=5 PROCS=2 benches/peers/run.sh   # two MPI ranks for LAMMPS, two threads for mca
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
ROUNDS=${ROUNDS:-3}
PROCS=${PROCS:-1}
N_CELLS=${N_CELLS:-29}   # fcc: 4 n³ = 97 556 spheres
M_SC=${M_SC:-46}         # simple cubic: 46³ = 97 336 points
SECONDS_MCA=${SECONDS_MCA:-5}

if ! command -v lmp >/dev/null; then
  echo "== installing LAMMPS (Debian package lammps: GRANULAR, MOLECULE, PERI)"
  if [ "$(id -u)" = 0 ]; then apt-get install -y lammps >/dev/null; else sudo apt-get install -y lammps >/dev/null; fi
fi
echo "== building mca's throughput example"
(cd "$root" && cargo build --release --quiet --example throughput)
mca="$root/target/release/examples/throughput"

lammps() { # deck, var, value, steps -> rate
  local cmd=(lmp)
  if [ "$PROCS" -gt 1 ]; then cmd=(mpirun --allow-run-as-root --oversubscribe -np "$PROCS" lmp); fi
  (cd "$here" && "${cmd[@]}" -in "$1.in" -var "$2" "$3" -var steps "$4" -log none 2>/dev/null) |
    awk '/^Loop time of/ { t = $4; s = $9; a = $12 } END { if (t > 0 && s > 0) printf "%.4e\n", a * s / t; else print "nan" }'
}
mca_rate() { # law -> rate
  "$mca" --dim 3 --n 100000 --threads "$PROCS" --seconds "$SECONDS_MCA" --law "$1" --out "$(mktemp -d)" |
    awk -F'= ' '/automaton-steps/ { split($2, x, " "); print x[1] }'
}

names=("LAMMPS granular (hooke/history)" "LAMMPS bonds + granular" "LAMMPS peri/lps" "mca elastic MCA" "mca elastic-plastic MCA")
declare -A rates
echo "== $ROUNDS rounds, $PROCS core(s) each; particle-steps per second"
for r in $(seq 1 "$ROUNDS"); do
  rates[0,$r]=$(lammps granular n "$N_CELLS" 200)
  rates[1,$r]=$(lammps bonds n "$N_CELLS" 200)
  rates[2,$r]=$(lammps peri m "$M_SC" 10)
  rates[3,$r]=$(mca_rate elastic)
  rates[4,$r]=$(mca_rate plastic)
  echo "round $r: ${rates[0,$r]} ${rates[1,$r]} ${rates[2,$r]} ${rates[3,$r]} ${rates[4,$r]}"
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
base=$(median $(for r in $(seq 1 "$ROUNDS"); do echo "${rates[0,$r]}"; done))
echo
echo "| code | rounds | median | ratio to LAMMPS granular |"
echo "|---|---|---|---|"
for k in 0 1 2 3 4; do
  all=$(for r in $(seq 1 "$ROUNDS"); do echo -n "${rates[$k,$r]} "; done)
  m=$(median $all)
  printf '| %s | %s| %.3e | %.3f |\n' "${names[$k]}" "$all" "$m" "$(awk -v a="$m" -v b="$base" 'BEGIN { print a / b }')"
done
