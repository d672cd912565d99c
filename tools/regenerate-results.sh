#!/usr/bin/env bash
# Regenerates every committed result folder under results/ and the CI baseline, in the order
# their inputs need (the staged identification's stages read the stage before). ~80 min on the
# 2-core CI machine. Run it after a change that alters runs.csv, then commit results/.
#   bash tools/regenerate-results.sh            # everything
#   bash tools/regenerate-results.sh table2 ci  # only the named steps (see `steps` below)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin safezones --example own_strategy
bin=./target/release/safezones
run() { "$bin" run "experiments/$1.toml" --out "results/$2" --force; }
steps=(table2 traces table1 table2-literal beyond plant-equivalence sweeps own-strategy scaling identify
  identify-staged leaderboard ci)
[ $# -gt 0 ] && steps=("$@")
for step in "${steps[@]}"; do
  start=$(date +%s)
  case "$step" in
    table2 | table1 | table2-literal | beyond | plant-equivalence | scaling | identify | leaderboard) run "$step" "$step" ;;
    traces)
      "$bin" trace experiments/table2.toml --sim 5 --approach 1 --html
      "$bin" trace experiments/table2.toml --sim 5 --approach 1,2,3 --html --gif
      "$bin" trace experiments/scaling.toml --sim 5 --approach path-stop,iso-scaling,opt-scaling --html ;;
    sweeps)
      for s in sweep-reaction-time sweep-restart-rule sweep-stop-count sweep-table-height sweep-fallback; do
        run "$s" "$s"
      done ;;
    own-strategy) ./target/release/examples/own_strategy --out results/own-strategy ;;
    identify-staged)
      for s in stage1-screen stage1 stage2 stage3 predictions families; do
        run "identify-staged/$s" "identify-staged/$s"
      done ;;
    ci)
      "$bin" run experiments/ci.toml --out target/ci-results --force
      "$bin" check target/ci-results --baseline results/baseline/ci.toml --write-baseline ;;
    *) echo "unknown step $step; allowed: ${steps[*]}" >&2; exit 2 ;;
  esac
  echo "regenerate: $step took $(( $(date +%s) - start )) s"
done
