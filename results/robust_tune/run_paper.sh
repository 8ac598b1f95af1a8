#!/usr/bin/env bash
# The paper's case (studies/paper_robust.toml): the synthesis, then its verification on fresh
# samples: a 10 000-sample campaign with its search of the certified study and of the paper's
# gains (studies/paper_margin.toml: the same box, design, seed and N, so the comparison is
# paired), their comparison, and the margins of the certified study.  From the project root:
#   BIPEDMC=build/bipedmc bash results/robust_tune/run_paper.sh
set -euo pipefail
B=${BIPEDMC:-build/bipedmc}
out=results/robust_tune
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
timed() { local start end; start=$(date +%s.%N); "$@"; end=$(date +%s.%N); echo "wall $(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }') s" >&2; }
timed "$B" synthesize studies/paper_robust.toml --out "$out/paper_robust_synthesis.h5" \
  --write-study "$out/paper_robust_certified.toml" --force --threads 2 > "$out/paper_robust.txt" 2> "$out/paper_robust.progress"
tail -1 "$out/paper_robust.progress" >> "$out/paper_robust.txt" || true
set +e
"$B" campaign "$out/paper_robust_certified.toml" --samples 10000 --out "$tmp/certified.h5" --threads 2 -q > "$out/certified_campaign.txt"
"$B" campaign studies/paper_margin.toml --samples 10000 --out "$tmp/paper.h5" --threads 2 -q > "$out/paper_campaign.txt"
"$B" report "$tmp/certified.h5" > /dev/null && cp "$tmp/certified.report.md" "$out/certified_campaign.report.md"
"$B" report "$tmp/paper.h5" > /dev/null && cp "$tmp/paper.report.md" "$out/paper_campaign.report.md"
"$B" compare "$tmp/paper.h5" "$tmp/certified.h5" --json "$out/compare.json" > "$out/compare.md"
"$B" margin "$out/paper_robust_certified.toml" --json "$out/certified_margin.json" --markdown "$out/certified_margin.md" \
  --threads 2 --force -q > "$out/certified_margin.txt"
set -e
