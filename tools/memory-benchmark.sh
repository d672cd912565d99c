#!/usr/bin/env bash
# Peak resident memory of `safezones run` against the batch size: the smoke set-up (Table 2's
# approaches 1-3) on native-euler for 10^2, 10^3 and 10^4 simulations (3 * 10^4 runs, ~15 min
# on 2 cores), each from a fresh process, measured by GNU time's maximum resident set size.
# The goal (issue 34): 10^4 simulations within 1.2x the RSS of 10^2.
#   bash tools/memory-benchmark.sh            # 100 1000 10000
#   bash tools/memory-benchmark.sh 100 1000   # only these sizes
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin safezones 2>&1 | tail -n 1
bin=./target/release/safezones
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(100 1000 10000)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^kind = "rapier".*/kind = "native-euler"/; s#"\.\./#"'"$PWD"'/#' experiments/smoke.toml > "$work/smoke.toml"
grep -q '^kind = "native-euler"' "$work/smoke.toml"
echo "simulations,runs,peak_rss_mb,wall_s"
base=""
for n in "${sizes[@]}"; do
  start=$(date +%s.%N)
  /usr/bin/time -f "%M" -o "$work/rss" "$bin" run "$work/smoke.toml" --simulations "$n" --out "$work/out-$n" --force \
    > /dev/null 2> "$work/log-$n" || { cat "$work/log-$n" >&2; exit 1; }
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  kb=$(tail -n 1 "$work/rss")
  printf '%s,%s,%.1f,%.0f\n' "$n" "$(( n * 3 ))" "$(echo "$kb / 1024" | bc -l)" "$wall"
  base=${base:-$kb}
  rm -rf "$work/out-$n"
done
