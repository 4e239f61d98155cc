#!/usr/bin/env bash
# Compare builds of the `throughput` example on a noisy machine: run each binary in turn, round
# after round, and print each one's median and best figure and its median ratio, round by round,
# to the first binary (automaton-steps/s of the elastic block, N = 1e5, one thread).
#   benches/alternate.sh ROUNDS DIM BIN_BEFORE BIN_AFTER...
# e.g. cp target/release/examples/throughput /tmp/before; (change, build);
#      benches/alternate.sh 8 2 /tmp/before target/release/examples/throughput
set -euo pipefail
rounds=$1; dim=$2; shift 2
out=$(mktemp)
for r in $(seq "$rounds"); do
  for b in "$@"; do
    v=$("$b" --dim "$dim" --n 100000 --seconds 1.5 | grep automata | sed 's/.*= \([0-9.e]*\) automaton.*/\1/')
    echo "$r $b $v" | tee -a "$out"
  done
done
python3 - "$out" "$1" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
rounds = {}
for r, b, v in rows:
    rounds.setdefault(r, {})[b] = float(v)
first = sys.argv[2]
for b in next(iter(rounds.values())):
    vals = [x[b] for x in rounds.values()]
    rat = [x[b] / x[first] for x in rounds.values()]
    print(f"{b}: median {statistics.median(vals):.3e}, best {max(vals):.3e}, "
          f"ratio to the first: median {statistics.median(rat):.3f} ({min(rat):.2f}-{max(rat):.2f})")
PY
rm -f "$out"
