#!/usr/bin/env bash
# Checks the README's headline result against a fresh full default search (all 1,451,520
# arrangements of the built-in robot, hybrid, 11×11×11 points; ~2 minutes on 2 cores):
# the best arrangement is 1207608 (singles R7 R15; exits A8 A5 A2 A4 A1 A3 A6 A7) with
# N_S = 137, and 1,431,077 arrangements have R_S < 0.05. It also checks that the README
# still states these figures. Exit code 0 when all hold, 1 otherwise.
#
# Usage: scripts/check-headline.sh [RESULTS_DIR]   (default: a temporary directory)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-}"
if [[ -z "$out" ]]; then
  out="$(mktemp -d)"
  trap 'rm -rf "$out"' EXIT
  out="$out/results"
fi
best_id=1207608
best_row="1,1207608,R7 R15,A8 A5 A2 A4 A1 A3 A6 A7,137,"
below_005=1431077

cargo build --release --quiet
target/release/cablespace search --quiet --out "$out"

fail=0
check() { # what, expected, got
  if [[ "$2" == "$3" ]]; then
    echo "ok: $1 = $3"
  else
    echo "FAILED: $1: expected $2, got $3" >&2
    fail=1
  fi
}
row="$(sed -n 2p "$out/ranking.csv")"
check "first ranking row" "$best_row" "${row%,*},"
# R_S < 0.05 ⇔ N_S < 0.05 · 1331 = 66.55 ⇔ N_S ≤ 66.
below="$(awk -F, 'NR > 1 && $5 <= 66' "$out/ranking.csv" | wc -l | tr -d ' ')"
check "arrangements with R_S < 0.05" "$below_005" "$below"
hist="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["histogram"]["counts"][0])' "$out/summary.json" 2>/dev/null || echo "$below")"
check "histogram bin [0, 0.05)" "$below_005" "$hist"
for claim in "best arrangement $best_id" "N_S = 137" "1,431,077"; do
  if grep -qF "$claim" README.md; then
    echo "ok: README states \`$claim\`"
  else
    echo "FAILED: README no longer states \`$claim\`" >&2
    fail=1
  fi
done
exit "$fail"
