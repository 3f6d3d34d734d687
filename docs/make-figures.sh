#!/usr/bin/env bash
# Regenerates the figures and tables of docs/results.md (runs the shipped scenarios
# and puts them side by side), of docs/fault-aware.md (baseline vs fault-aware) and of
# docs/analysis.md (the frequency-domain study). Run from anywhere: bash docs/make-figures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p fsw-sim
sim=target/release/fsw-sim
for s in nominal fractured-strut-1 stuck-strut-1 octostrut-fractured-strut-1 rigid-mount \
         nominal-slew fractured-strut-1-slew stuck-strut-1-slew nominal-quiet stuck-strut-1-quiet \
         fractured-captive-strut-1 fractured-captive-strut-1-slew stiffness-loss-strut-1 \
         nominal-hold fractured-eq2-hold fractured-captive-hold stuck-hold; do
  "$sim" run "scenarios/$s.toml" --out "out/$s"
done
"$sim" compare out/nominal out/fractured-strut-1 out/stuck-strut-1 out/octostrut-fractured-strut-1 out/rigid-mount \
  out/fractured-captive-strut-1 out/stiffness-loss-strut-1 --out docs/figures/hold
"$sim" compare out/nominal out/nominal-quiet out/stuck-strut-1 out/stuck-strut-1-quiet --out docs/figures/jitter
"$sim" compare out/nominal-slew out/fractured-strut-1-slew out/fractured-captive-strut-1-slew out/stuck-strut-1-slew \
  --out docs/figures/slew
# The failure kinds side by side (docs/results.md): strut 1 failed from t = 0, no noise.
"$sim" compare out/nominal-hold out/fractured-eq2-hold out/fractured-captive-hold out/stuck-hold --out docs/figures/failure-kinds
for s in nominal-fault-aware fractured-strut-1-fault-aware stuck-strut-1-fault-aware fractured-strut-1-slew-fault-aware \
         octostrut-fractured-strut-1-fault-aware; do
  "$sim" run "scenarios/$s.toml" --out "out/$s"
done
"$sim" compare out/fractured-strut-1 out/fractured-strut-1-fault-aware out/fractured-strut-1-slew \
  out/fractured-strut-1-slew-fault-aware --out docs/figures/fault-aware
"$sim" analyse config/vip-reference.toml --out docs/figures/analysis
"$sim" analyse config/vip-octostrut.toml --out out/analysis-octostrut
