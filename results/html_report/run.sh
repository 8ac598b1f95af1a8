#!/usr/bin/env bash
# results/html_report: the HTML report of the paper's margin study (studies/paper_margin.toml:
# the paper's box with [requirements] and a yield target, so a verdict), 1000 samples, and its
# screenshot in headless Chromium, with the margins of results/margin_paper drawn on it.  From the project root, after building:
#   bash results/html_report/run.sh [BUILD_DIR]
# writes results/html_report/paper_margin.report.html and screenshot.png (the campaign file and
# its Markdown/JSON reports are left in a temporary directory and removed).
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=$(cd "${1:-build}" && pwd)/bipedmc
out=results/html_report
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" campaign studies/paper_margin.toml --samples 1000 --out "$tmp/paper_margin.h5" --force --quiet > /dev/null
# The replay commands name the campaign as written on the command line: paper_margin.h5.
# With the margin result of the same study (results/margin_paper/paper_margin.json, bipedmc margin).
(cd "$tmp" && "$bin" report paper_margin.h5 --html --margin "$OLDPWD/results/margin_paper/paper_margin.json" > /dev/null) ||
  [ $? -le 4 ]
cp "$tmp/paper_margin.report.html" "$out/paper_margin.report.html"
timeout 90 chromium --headless --disable-gpu --no-sandbox --no-first-run --user-data-dir="$tmp/profile" \
  --host-resolver-rules="MAP * ~NOTFOUND" --hide-scrollbars --window-size=1200,9000 \
  --screenshot="$out/screenshot.png" "file://$PWD/$out/paper_margin.report.html" 2> /dev/null
echo "wrote $out/paper_margin.report.html and $out/screenshot.png"
