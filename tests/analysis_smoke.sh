#!/usr/bin/env bash
# The analysis scripts run on real bipedmc output and write non-empty PNGs (ctest: analysis_smoke).
# Usage: analysis_smoke.sh BIPEDMC_BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
python=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin" simulate "$src/studies/paper.toml" --out "$work/sim.h5" > /dev/null
"$python" "$src/analysis/plot_simulation.py" "$work/sim.h5" --outdir "$work" --prefix sim > /dev/null
"$python" "$src/analysis/reference_geometry.py" "$work/sim.h5" > /dev/null
"$bin" campaign "$src/studies/paper.toml" --samples 24 --quiet --no-search --out "$work/c.h5" > /dev/null
"$bin" report "$work/c.h5" --no-search > /dev/null
if [ -f "$src/analysis/plot_campaign.py" ]; then
  "$python" "$src/analysis/plot_campaign.py" "$work/c.h5" --report "$work/c.report.json" --worst "$work/sim.h5" \
    --outdir "$work" --prefix c > /dev/null
fi
# Torque distributions on the same samples (the friction-optimal study, same box and seed).
"$bin" campaign "$src/studies/paper_friction_optimal.toml" --samples 24 --quiet --no-search --out "$work/fo.h5" > /dev/null
"$python" "$src/analysis/plot_distributions.py" "$work/c.h5" "$work/fo.h5" --outdir "$work" --prefix dist > /dev/null
if [ -f "$src/analysis/plot_tune.py" ]; then
  "$bin" tune "$src/studies/paper_tune.toml" --gain-sets 5 --samples 6 --quiet --out "$work/t.h5" > /dev/null
  "$python" "$src/analysis/plot_tune.py" "$work/t.h5" --outdir "$work" --prefix t > /dev/null
  [ -s "$work/t_pareto.png" ] || { echo "plot_tune.py wrote no figure"; exit 1; }
fi
n=0
for png in "$work"/*.png; do
  [ -s "$png" ] || { echo "empty figure: $png"; exit 1; }
  head -c 8 "$png" | od -An -c | grep -q "P   N   G" || { echo "not a PNG: $png"; exit 1; }
  n=$((n + 1))
done
[ "$n" -ge 4 ] || { echo "expected at least 4 figures, got $n"; exit 1; }
echo "analysis_smoke: $n figures"
