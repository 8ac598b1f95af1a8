#!/usr/bin/env bash
# html_report_test.sh BIPEDMC SOURCE_DIR [SCREENSHOT.png]: ctest `html_report_browser` (label
# browser).  A campaign of studies/paper_margin.toml (120 samples and the search: requirements, so a
# verdict) reported with --html, then checked as a file and in headless Chromium (Debian's
# chromium, .ci/install-deps):
#   - the file fetches nothing: no http(s):// anywhere, no <script>, <link>, <img>, <iframe>, and
#     every href a fragment of the page (#p3);
#   - Chromium loads it with no console message and no error (--enable-logging=stderr: every
#     console call and uncaught exception is logged as CONSOLE(...) / Uncaught), and with every
#     host unresolvable (--host-resolver-rules), no network request can succeed unnoticed;
#   - the DOM Chromium built (--dump-dom) has the verdict banner with its text, both headline tables
#     with a row per metric, the requirements table, one histogram per headline metric each with
#     bars, the PRCC figures each with bars, the search table and the replay table, whose every
#     command names the campaign file;
#   - with a third argument, a screenshot of the page (--screenshot) is written there.
# Leaves nothing behind.
set -euo pipefail
bin=$1 src=$2 shot=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "html_report_test: $*" >&2; exit 1; }
browser=$(command -v chromium || true)
[ -n "$browser" ] || fail "chromium is not installed (.ci/install-deps installs it)"

"$bin" campaign "$src/studies/paper_margin.toml" --samples 120 --out "$tmp/c.h5" --quiet > /dev/null || [ $? -le 4 ]
set +e
"$bin" report "$tmp/c.h5" --html > "$tmp/report.log" 2>&1
status=$?
set -e
[ $status -le 4 ] && [ $status -ne 2 ] && [ $status -ne 3 ] || { cat "$tmp/report.log"; fail "report --html: status $status"; }
html=$tmp/c.report.html
[ -s "$html" ] || fail "no $html"
grep -q "and $html" "$tmp/report.log" || fail "report does not say it wrote $html"

# The file alone: nothing to fetch.
if grep -Eio 'https?://[^" <]*' "$html"; then fail "the page names a URL (above)"; fi
if grep -Eio '<(script|link|img|iframe|object|embed)[ >]' "$html"; then fail "the page loads something (above)"; fi
if grep -Eo '(src|href)="[^#][^"]*"' "$html"; then fail "the page refers to something outside it (above)"; fi

# In the browser.
chrome=(timeout 90 "$browser" --headless --disable-gpu --no-sandbox --no-first-run --disable-extensions
        --disable-background-networking --disable-component-update --disable-sync --user-data-dir="$tmp/profile"
        --host-resolver-rules="MAP * ~NOTFOUND" --enable-logging=stderr --v=0)
"${chrome[@]}" --dump-dom "file://$html" > "$tmp/dom.html" 2> "$tmp/console.log" || { cat "$tmp/console.log"; fail "chromium --dump-dom failed"; }
if grep -E 'CONSOLE|Uncaught|Failed to load resource|net::ERR' "$tmp/console.log"; then
  fail "the page logged a console message or a failed request (above)"
fi
/usr/bin/python3 - "$tmp/dom.html" "$tmp/c.h5" << 'PY'
import sys
from html.parser import HTMLParser

class Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack, self.by_id, self.svgs, self.text_of = [], {}, [], {}
    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        node = {"tag": tag, "attrs": a, "children": [], "text": ""}
        if self.stack:
            self.stack[-1]["children"].append(node)
        if tag not in ("br", "meta", "input", "hr", "wbr"):  # HTML's void elements; SVG's rect, line close
            self.stack.append(node)
        if "id" in a:
            self.by_id[a["id"]] = node
        if tag == "svg" and "figure" in a.get("class", ""):
            self.svgs.append(node)
    def handle_endtag(self, tag):
        while self.stack:
            n = self.stack.pop()
            if n["tag"] == tag:
                break
    def handle_data(self, data):
        for n in self.stack:
            n["text"] += data

def count(node, tag):
    return sum((c["tag"] == tag) + count(c, tag) for c in node["children"])

p = Page()
p.feed(open(sys.argv[1], encoding="utf-8").read())
fail = []
v = p.by_id.get("verdict")
if v is None or not v["text"].strip().startswith("Verdict:"):
    fail.append("no verdict banner: %r" % (v and v["text"][:80]))
for t, rows in (("headline_larger", 7), ("headline_lower", 2), ("requirements", 3), ("outcomes", 5),
                ("lyapunov", 3), ("search", 2), ("points", 2)):
    n = p.by_id.get(t)
    if n is None or count(n, "tr") < rows or not n["text"].strip():
        fail.append("table %s missing or with fewer than %d rows" % (t, rows))
def figures(section):
    kids = p.by_id.get(section, {"children": []})["children"]
    return [c for c in kids if c["tag"] == "svg"]
dist, sens = figures("distributions"), figures("sensitivity")
heads = count(p.by_id["headline_larger"], "tr") + count(p.by_id["headline_lower"], "tr") - 2
if len(dist) != heads:
    fail.append("%d histograms for %d headline metrics" % (len(dist), heads))
for s in dist + sens:
    if count(s, "rect") == 0:
        fail.append("figure %s has no bar" % s["attrs"].get("data-metric"))
if not sens:
    fail.append("no sensitivity figure")
def limit_lines(node):
    return sum((c["attrs"].get("class") in ("limit", "lim limit-off")) + limit_lines(c) for c in node["children"])
if sum(limit_lines(s) for s in dist) == 0:
    fail.append("no requirement limit drawn on any histogram")
cmds = p.by_id["points"]["text"]
if "bipedmc simulate --from " + sys.argv[2] + " --sample " not in cmds or " --worst " not in cmds:
    fail.append("the replay table lacks the sample or worst-point commands")
if fail:
    print("\n".join(fail))
    sys.exit(1)
print("dom: verdict %r; %d histograms, %d PRCC figures; replay table with %d rows"
      % (v["text"].strip()[:60], len(dist), len(sens), count(p.by_id["points"], "tr") - 1))
PY
# Every replay link's target row exists (the commands are the page's traceability).
for target in $(grep -Eo 'href="#p[0-9]+"' "$html" | sort -u | grep -Eo 'p[0-9]+'); do
  grep -q "<tr id=\"$target\">" "$tmp/dom.html" || fail "link #$target has no row"
done
# The comparison page (compare A B --html): loads without a console message, verdict and tables.
"$bin" compare "$tmp/c.h5" "$tmp/c.h5" --html "$tmp/cmp.html" > /dev/null || fail "compare --html failed"
if grep -Eio 'https?://|<script|src=' "$tmp/cmp.html"; then fail "the comparison page refers outside it (above)"; fi
"${chrome[@]}" --dump-dom "file://$tmp/cmp.html" > "$tmp/cmp_dom.html" 2> "$tmp/cmp_console.log" || fail "chromium: comparison page"
if grep -E 'CONSOLE|Uncaught|net::ERR' "$tmp/cmp_console.log"; then fail "the comparison page logged a console message"; fi
grep -q '<div id="verdict" class="verdict none"><b>Verdict: same</b>' "$tmp/cmp_dom.html" || fail "no verdict on the comparison page"
[ "$(grep -o '<table class="md">' "$tmp/cmp_dom.html" | wc -l)" -ge 2 ] || fail "the comparison page lacks its tables"
[ "$(grep -o '<svg class="figure"' "$tmp/cmp_dom.html" | wc -l)" -ge 9 ] || fail "the comparison page lacks its shift figures"
if [ -n "$shot" ]; then
  "${chrome[@]}" --hide-scrollbars --window-size=1200,3000 --screenshot="$shot" "file://$html" 2> "$tmp/shot.log" ||
    { cat "$tmp/shot.log"; fail "chromium --screenshot failed"; }
  echo "screenshot: $shot"
fi
echo "html_report_test: ok"
