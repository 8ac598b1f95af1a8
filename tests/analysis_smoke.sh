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
if [ -f "$src/analysis/plot_margin.py" ]; then
  # A cheap margin study: the paper's margin study with 6 samples per level, a 25 % bracket.
  sed 's/^samples = 200/samples = 6/; s/^tolerance = 0.01/tolerance = 0.25/; s/^evaluations = 600/evaluations = 2/;
       s/^oat_max = 5/oat_max = 1/; s/^k_max = 8/k_max = 2/' "$src/studies/paper_margin.toml" > "$work/pm.toml"
  "$bin" margin "$work/pm.toml" --only parameters,oat -q --json "$work/pm.json" --markdown "$work/pm.md" > /dev/null
  "$python" "$src/analysis/plot_margin.py" "$work/pm.json" --bin "$bin" --outdir "$work" --prefix pm > /dev/null
  for f in pm_yield pm_tornado pm_worst; do
    [ -s "$work/$f.png" ] || { echo "plot_margin.py wrote no $f.png"; exit 1; }
  done
fi
# Every script answers --help with its usage (exit 0), never a traceback (issue #29); the Python
# module's example only where the module is built.
for script in "$src"/analysis/*.py; do
  case "$script" in
  */example_python_campaign.py) [ -d "$(dirname "$bin")/python/bipedmc" ] || continue ;;
  esac
  PYTHONPATH="$(dirname "$bin")/python" "$python" "$script" --help > /dev/null 2>&1 ||
    { echo "$script --help failed"; exit 1; }
done
n=0
for png in "$work"/*.png; do
  [ -s "$png" ] || { echo "empty figure: $png"; exit 1; }
  head -c 8 "$png" | od -An -c | grep -q "P   N   G" || { echo "not a PNG: $png"; exit 1; }
  n=$((n + 1))
done
[ "$n" -ge 4 ] || { echo "expected at least 4 figures, got $n"; exit 1; }
echo "analysis_smoke: $n figures"
