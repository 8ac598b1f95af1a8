#!/bin/bash
# Robust synthesis against the box scale (issue #28): the robustness objective (the largest scale k
# of the paper's box at which gains are certified) and the front of the worst mu against k.
# Run from the project root: BIPEDMC=build/bipedmc bash results/robust_tune/box_scale/run.sh
set -euo pipefail
B=${BIPEDMC:-build/bipedmc}
D=results/robust_tune/box_scale
# The study: studies/paper_robust.toml with [synthesis] objective and box_scale changed.
make_study() { # name objective box_scale points tolerance
  sed -e "s/^objective = \"change\"/objective = \"$2\"\nbox_scale = $3\nbox_scale_points = $4\nbox_scale_tolerance = $5/" \
      -e "s/^name = \"paper_robust\"/name = \"$1\"/" studies/paper_robust.toml > $D/$1.toml
}
make_study paper_k_star box_scale "[1, 1.5]" 3 0.01
make_study paper_mu_front mu_required "[0.5, 1.25]" 4 0.01
for s in paper_k_star paper_mu_front; do
  /usr/bin/time -f "wall %e s, max RSS %M kB" nice -n 5 "$B" synthesize $D/$s.toml --out $D/$s.h5 --force \
      --write-study $D/${s}_gains.toml > $D/$s.txt 2> $D/$s.progress || true
done
