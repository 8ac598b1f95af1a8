#include "report/report_html.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>

#include "campaign/campaign_data.hpp"
#include "exec/build_info.hpp"
#include "report/compare.hpp"
#include "report/headline_text.hpp"
#include "report/report_markdown.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

namespace {

using report_text::fmt; // the report's numbers, as the Markdown report writes them (headline_text.hpp)
using report_text::shown;

/// Inline Markdown of the report's prose: **bold** and `code`, the rest escaped.
std::string inline_markdown(const std::string& text) {
  std::string out;
  bool bold = false, code = false;
  for (size_t i = 0; i < text.size(); ++i) {
    if (!code && text.compare(i, 2, "**") == 0) {
      out += bold ? "</b>" : "<b>";
      bold = !bold;
      ++i;
    } else if (text[i] == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else {
      out += html_escape(std::string(1, text[i]));
    }
  }
  if (bold) out += "</b>";
  if (code) out += "</code>";
  return out;
}

/// A section of the Markdown report ("## title" and "- item" lines) as HTML.
std::string markdown_section(const std::string& md) {
  std::istringstream in(md);
  std::string line, out;
  bool list = false;
  while (std::getline(in, line)) {
    if (line.rfind("- ", 0) == 0) {
      if (!list) out += "<ul>\n";
      list = true;
      out += "<li>" + inline_markdown(line.substr(2)) + "</li>\n";
      continue;
    }
    if (list) out += "</ul>\n";
    list = false;
    if (line.rfind("|", 0) == 0) {
      // A table: the header row, the |---| row, the body rows.
      const auto cells = [](const std::string& row) {
        std::vector<std::string> c;
        std::string cell;
        for (size_t i = 1; i < row.size(); ++i) {
          if (row[i] == '\\' && i + 1 < row.size() && row[i + 1] == '|') {
            cell += '|', ++i;
          } else if (row[i] == '|') {
            const size_t a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
            c.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1));
            cell.clear();
          } else {
            cell += row[i];
          }
        }
        return c;
      };
      out += "<table class=\"md\"><tr>";
      for (const std::string& c : cells(line))
        out += "<th>" + inline_markdown(c) + "</th>";
      out += "</tr>\n";
      std::getline(in, line); // |---|
      while (in.peek() == '|' && std::getline(in, line)) {
        out += "<tr>";
        for (const std::string& c : cells(line))
          out += "<td>" + inline_markdown(c) + "</td>";
        out += "</tr>\n";
      }
      out += "</table>\n";
      continue;
    }
    if (line.rfind("# ", 0) == 0)
      out += "<h1>" + inline_markdown(line.substr(2)) + "</h1>\n";
    else if (line.rfind("## ", 0) == 0)
      out += "<h2>" + inline_markdown(line.substr(3)) + "</h2>\n";
    else if (!line.empty())
      out += "<p>" + inline_markdown(line) + "</p>\n";
  }
  if (list) out += "</ul>\n";
  return out;
}

/// The replay commands of the points the page shows, in the order first shown: each gets an
/// anchor id (#p1, #p2, ...) that the tables and figures link to.
struct Points {
  std::string file;
  std::vector<std::pair<std::string, std::string>> rows; ///< what, command

  /// The link to the replay of campaign sample `index` ("#12" linking to its row).
  std::string sample(long index, const std::string& what) {
    if (index < 0) return "n/a";
    return link("bipedmc simulate --from " + file + " --sample " + std::to_string(index), what,
                "#" + std::to_string(index));
  }
  /// The link to the replay of the stored worst point of objective `name`.
  std::string worst(const std::string& name, const std::string& what) {
    return link("bipedmc simulate --from " + file + " --worst " + name, what, "replay");
  }
  std::string link(const std::string& command, const std::string& what, const std::string& label) {
    size_t k = 0;
    while (k < rows.size() && rows[k].second != command)
      ++k;
    if (k == rows.size())
      rows.emplace_back(what, command);
    else if (rows[k].first.find(what) == std::string::npos)
      rows[k].first += "; " + what;
    return "<a href=\"#p" + std::to_string(k + 1) + "\" title=\"" + html_escape(command) + "\">" +
           html_escape(label) + "</a>";
  }
};

/// The limits of the study's requirements on headline h, in h's display units, with their names.
std::vector<std::pair<double, std::string>> limits_on(const Headline& h, const RequirementResults& q) {
  std::vector<std::pair<double, std::string>> out;
  std::vector<int> same; // requirements of each entry (peak_tau: one per actuator, often one value)
  for (const Requirement& req : q.list) {
    bool on = false;
    switch (req.kind) {
    case RequirementKind::kTracking: on = h.metric == kMaxAbsE && h.col == req.index; break;
    case RequirementKind::kMu: on = h.metric == kMuRequired; break;
    case RequirementKind::kNormalForce: on = h.metric == kMinNormalForce; break;
    case RequirementKind::kPeakTau: on = h.metric == kPeakTau; break;
    case RequirementKind::kNuBelowOne: on = h.metric == kNuRealized; break;
    case RequirementKind::kAlphaMargin: on = h.metric == kAlphaMargin; break;
    case RequirementKind::kContactKept: break;
    }
    if (!on || !std::isfinite(req.limit)) continue;
    const double v = h.display_scale * req.limit;
    size_t k = 0;
    while (k < out.size() && out[k].first != v)
      ++k;
    if (k == out.size()) {
      out.emplace_back(v, req.name);
      same.push_back(1);
    } else if (++same[k] == 2) {
      out[k].second = h.name;
    }
  }
  for (size_t k = 0; k < out.size(); ++k)
    if (same[k] > 1) out[k].second += " (" + std::to_string(same[k]) + " limits)";
  return out;
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(5);
  s << v;
  return s.str();
}

/// A histogram of `values` (display units) as inline SVG, with the requirement limits as red
/// dashed lines, the median as a grey line, and the censored samples counted beside it.
std::string histogram_svg(const Headline& h, const std::vector<double>& values, size_t censored,
                          double median, const std::vector<std::pair<double, std::string>>& limits) {
  const double W = 420, H = 230, left = 46, right = 12, top = 26, bottom = 40;
  std::ostringstream s;
  s << "<svg class=\"figure\" data-metric=\"" << h.name << "\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" role=\"img\"><title>" << h.name << ": histogram of "
    << values.size() << " samples that ended ok</title>";
  s << "<text x=\"" << left << "\" y=\"16\" class=\"ft\">" << h.name << " [" << h.display_units << "]</text>";
  if (values.empty()) {
    s << "<text x=\"" << W / 2 << "\" y=\"" << H / 2
      << "\" text-anchor=\"middle\">no sample ended ok</text></svg>";
    return s.str();
  }
  // The range of the values; a limit within that range again beyond it is drawn on the scale, one
  // farther away is named at the edge it lies beyond (off scale), so that the bins stay readable.
  const double vmin = *std::min_element(values.begin(), values.end());
  const double vmax = *std::max_element(values.begin(), values.end());
  const double span = std::max(vmax - vmin, std::abs(vmax) * 1e-3);
  double lo = vmin, hi = vmax;
  std::vector<std::pair<double, std::string>> on_scale, off_scale;
  for (const auto& [v, name] : limits) {
    if (v >= vmin - span && v <= vmax + span) {
      on_scale.emplace_back(v, name);
      lo = std::min(lo, v), hi = std::max(hi, v);
    } else {
      off_scale.emplace_back(v, name);
    }
  }
  if (hi <= lo) hi = lo + (lo == 0.0 ? 1.0 : std::abs(lo) * 0.01);
  const double pad = 0.03 * (hi - lo);
  lo = vmin >= 0.0 && lo >= 0.0 ? std::max(0.0, lo - pad) : lo - pad;
  hi += pad;
  constexpr int kBins = 30;
  std::vector<long> count(kBins, 0);
  for (const double v : values)
    ++count[static_cast<size_t>(std::clamp(static_cast<int>((v - lo) / (hi - lo) * kBins), 0, kBins - 1))];
  const long cmax = *std::max_element(count.begin(), count.end());
  const double pw = W - left - right, ph = H - top - bottom;
  const auto x = [&](double v) { return left + (v - lo) / (hi - lo) * pw; };
  // Headroom above the tallest bar for the limits' labels.
  const auto y = [&](double c) { return top + ph - c / (1.2 * static_cast<double>(cmax)) * ph; };
  for (int b = 0; b < kBins; ++b) {
    if (count[static_cast<size_t>(b)] == 0) continue;
    s << "<rect class=\"bar\" x=\"" << num(left + b * pw / kBins) << "\" y=\""
      << num(y(count[static_cast<size_t>(b)])) << "\" width=\"" << num(pw / kBins - 0.5) << "\" height=\""
      << num(top + ph - y(count[static_cast<size_t>(b)])) << "\"/>";
  }
  // Axes: the range and the largest count.
  s << "<line class=\"axis\" x1=\"" << left << "\" y1=\"" << top + ph << "\" x2=\"" << W - right << "\" y2=\""
    << top + ph << "\"/><line class=\"axis\" x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left
    << "\" y2=\"" << top + ph << "\"/>";
  for (int t = 0; t <= 4; ++t) {
    const double v = lo + (hi - lo) * t / 4.0;
    s << "<text x=\"" << num(x(v)) << "\" y=\"" << top + ph + 14
      << "\" text-anchor=\"middle\" class=\"tick\">" << fmt(v, 3) << "</text>";
  }
  s << "<text x=\"" << left - 4 << "\" y=\"" << num(y(static_cast<double>(cmax)) + 4)
    << "\" text-anchor=\"end\" class=\"tick\">" << cmax << "</text><text x=\"" << left - 4 << "\" y=\""
    << top + ph << "\" text-anchor=\"end\" class=\"tick\">0</text>";
  if (std::isfinite(median))
    s << "<line class=\"median\" x1=\"" << num(x(median)) << "\" y1=\"" << top << "\" x2=\"" << num(x(median))
      << "\" y2=\"" << top + ph << "\"><title>median " << fmt(median) << "</title></line>";
  int k = 0;
  for (const auto& [v, name] : on_scale) {
    s << "<line class=\"limit\" x1=\"" << num(x(v)) << "\" y1=\"" << top << "\" x2=\"" << num(x(v))
      << "\" y2=\"" << top + ph << "\"><title>requirement " << name << ": " << fmt(v) << "</title></line>";
    const bool right_half = x(v) > left + pw / 2;
    s << "<text class=\"lim\" x=\"" << num(x(v) + (right_half ? -3 : 3)) << "\" y=\"" << top + 10 + 11 * k++
      << "\" text-anchor=\"" << (right_half ? "end" : "start") << "\">" << name << " " << fmt(v, 3)
      << "</text>";
  }
  for (const auto& [v, name] : off_scale) {
    const bool beyond = v > hi;
    s << "<text class=\"lim limit-off\" x=\"" << num(beyond ? W - right - 2 : left + 2) << "\" y=\""
      << top + 10 + 11 * k++ << "\" text-anchor=\"" << (beyond ? "end" : "start") << "\">"
      << (beyond ? "" : "&larr; ") << name << " " << fmt(v, 3) << " (off scale)" << (beyond ? " &rarr;" : "")
      << "<title>requirement " << name << ": " << fmt(v) << ", beyond the values drawn</title></text>";
  }
  s << "<text x=\"" << left << "\" y=\"" << H - 6 << "\" class=\"tick\">" << values.size() << " ok"
    << (censored > 0 ? ", " + std::to_string(censored) + " failed (beyond every value, not drawn)"
                     : std::string())
    << "; grey: median" << (limits.empty() ? "" : ", red: requirement limit") << "</text>";
  s << "</svg>";
  return s.str();
}

/// The PRCC of a headline's most influential coordinates as horizontal bars in [-1, 1].
std::string prcc_svg(const Headline& h, const Sensitivity& sens) {
  const int shown_n = std::min<int>(8, static_cast<int>(sens.ranking.size()));
  const double W = 420, row = 18, top = 24, label = 110, value_col = 44, H = top + row * shown_n + 20;
  const double half = (W - label - value_col - 8) / 2, mid = label + half;
  std::ostringstream s;
  s << "<svg class=\"figure\" data-metric=\"" << h.name << "\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" role=\"img\"><title>" << h.name
    << ": partial rank correlation coefficients</title><text x=\"4\" y=\"16\" class=\"ft\">" << h.name
    << ": PRCC</text>";
  s << "<line class=\"axis\" x1=\"" << mid << "\" y1=\"" << top - 4 << "\" x2=\"" << mid << "\" y2=\""
    << top + row * shown_n << "\"/>";
  for (int k = 0; k < shown_n; ++k) {
    const int c = sens.ranking[static_cast<size_t>(k)];
    const auto at =
        static_cast<size_t>(std::find(sens.coords.begin(), sens.coords.end(), c) - sens.coords.begin());
    const double p = sens.prcc[at];
    const double yk = top + row * k;
    s << "<text x=\"" << label - 6 << "\" y=\"" << yk + 12 << "\" text-anchor=\"end\" class=\"tick\">"
      << coordinate_name(c) << "</text>";
    if (std::isfinite(p)) {
      const double w = std::abs(p) * half;
      s << "<rect class=\"" << (p >= 0 ? "pos" : "neg") << "\" x=\"" << num(p >= 0 ? mid : mid - w)
        << "\" y=\"" << yk + 2 << "\" width=\"" << num(std::max(w, 0.5)) << "\" height=\"" << row - 5
        << "\"><title>" << coordinate_name(c) << ": PRCC " << fmt(p, 3) << ", Spearman "
        << fmt(sens.spearman[at], 3) << "</title></rect>";
    }
    s << "<text x=\"" << W - 4 << "\" y=\"" << yk + 12 << "\" text-anchor=\"end\" class=\"tick\">"
      << fmt(p, 2) << "</text>";
  }
  s << "<text x=\"" << label << "\" y=\"" << H - 4
    << "\" class=\"tick\" text-anchor=\"middle\">-1</text><text x=\"" << mid << "\" y=\"" << H - 4
    << "\" class=\"tick\" text-anchor=\"middle\">0</text><text x=\"" << mid + half << "\" y=\"" << H - 4
    << "\" class=\"tick\" text-anchor=\"middle\">+1</text></svg>";
  return s.str();
}

/// Time series against t as inline SVG: one polyline per series (at most ~600 points each),
/// horizontal reference lines (a bound, a limit) dashed.
std::string line_chart_svg(const std::string& id, const std::string& title, const Eigen::VectorXd& t,
                           const std::vector<std::pair<std::string, std::vector<double>>>& series,
                           const std::vector<std::pair<double, std::string>>& hlines) {
  const double W = 420, H = 236, left = 52, right = 10, top = 26, bottom = 44;
  const char* colours[] = {"#4c78a8", "#f58518", "#54a24b", "#e45756", "#72b7b2", "#b279a2"};
  std::ostringstream s;
  s << "<svg class=\"figure\" data-metric=\"" << id << "\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" role=\"img\"><title>" << html_escape(title)
    << "</title><text x=\"" << left << "\" y=\"16\" class=\"ft\">" << html_escape(title) << "</text>";
  const auto n = static_cast<size_t>(t.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& [name, v] : series)
    for (const double x : v)
      if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  // A reference line within the series' range again beyond it is drawn on the scale; one farther
  // away is named at the edge it lies beyond, so that the series stay readable.
  const double span = std::max(hi - lo, std::abs(hi) * 1e-3);
  std::vector<std::pair<double, std::string>> on_scale, off_scale;
  for (const auto& [v, name] : hlines) {
    if (!std::isfinite(v)) continue;
    if (std::isfinite(lo) && v >= lo - span && v <= hi + span)
      on_scale.emplace_back(v, name);
    else
      off_scale.emplace_back(v, name);
  }
  for (const auto& [v, name] : on_scale)
    lo = std::min(lo, v), hi = std::max(hi, v);
  if (n < 2 || !std::isfinite(lo)) {
    s << "<text x=\"" << W / 2 << "\" y=\"" << H / 2
      << "\" text-anchor=\"middle\">no time series</text></svg>";
    return s.str();
  }
  if (hi <= lo) hi = lo + 1.0;
  const double pad = 0.04 * (hi - lo);
  lo -= pad, hi += pad;
  const double pw = W - left - right, ph = H - top - bottom, t0 = t[0],
               t1 = t[static_cast<Eigen::Index>(n - 1)];
  const auto x = [&](double v) { return left + (v - t0) / (t1 - t0) * pw; };
  const auto y = [&](double v) { return top + ph - (v - lo) / (hi - lo) * ph; };
  s << "<line class=\"axis\" x1=\"" << left << "\" y1=\"" << top + ph << "\" x2=\"" << W - right << "\" y2=\""
    << top + ph << "\"/><line class=\"axis\" x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left
    << "\" y2=\"" << top + ph << "\"/>";
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4.0, tv = t0 + (t1 - t0) * k / 4.0;
    s << "<text x=\"" << left - 4 << "\" y=\"" << num(y(v) + 3) << "\" text-anchor=\"end\" class=\"tick\">"
      << fmt(v, 3) << "</text><text x=\"" << num(x(tv)) << "\" y=\"" << top + ph + 13
      << "\" text-anchor=\"middle\" class=\"tick\">" << fmt(tv, 3) << "</text>";
  }
  s << "<text x=\"" << W - right << "\" y=\"" << top + ph + 26
    << "\" text-anchor=\"end\" class=\"tick\">t [s]</text>";
  for (const auto& [v, name] : on_scale) {
    s << "<line class=\"limit\" x1=\"" << left << "\" y1=\"" << num(y(v)) << "\" x2=\"" << W - right
      << "\" y2=\"" << num(y(v)) << "\"><title>" << html_escape(name) << " " << fmt(v) << "</title></line>";
    s << "<text class=\"lim\" x=\"" << W - right - 2 << "\" y=\"" << num(y(v) - 3)
      << "\" text-anchor=\"end\">" << html_escape(name) << " " << fmt(v, 3) << "</text>";
  }
  int k_off = 0;
  for (size_t k = 0; k < off_scale.size(); ++k) {
    // A symmetric pair (+-b, one name) is one label "name +-b".
    const auto& [v, name] = off_scale[k];
    const bool pair =
        k + 1 < off_scale.size() && off_scale[k + 1].first == -v && off_scale[k + 1].second == name;
    s << "<text class=\"lim limit-off\" x=\"" << W - right - 2 << "\" y=\"" << top + 10 + 11 * k_off++
      << "\" text-anchor=\"end\">" << html_escape(name) << " "
      << (pair ? "&plusmn;" + fmt(std::abs(v), 3) : fmt(v, 3)) << " (off scale)</text>";
    if (pair) ++k;
  }
  const size_t stride = std::max<size_t>(1, n / 600);
  double legend_x = left + 6;
  for (size_t k = 0; k < series.size(); ++k) {
    const std::vector<double>& v = series[k].second;
    s << "<polyline class=\"series\" fill=\"none\" stroke=\"" << colours[k % 6]
      << "\" stroke-width=\"1.4\" points=\"";
    for (size_t i = 0; i < n; i += stride)
      if (std::isfinite(v[i])) s << num(x(t[static_cast<Eigen::Index>(i)])) << "," << num(y(v[i])) << " ";
    s << "\"><title>" << html_escape(series[k].first) << "</title></polyline>";
    s << "<text x=\"" << num(legend_x) << "\" y=\"" << H - 4
      << "\" class=\"tick\" style=\"fill:" << colours[k % 6] << "\">&#9644; " << html_escape(series[k].first)
      << "</text>";
    legend_x += 16 + 5.6 * static_cast<double>(series[k].first.size());
  }
  s << "</svg>";
  return s.str();
}

/// The trajectories of a replayed sample: the tracking errors with the boundary-layer bound, the
/// actuator torques, the required friction with the study's mu limit.
std::string replay_figures(const RobustnessReport& r, const SimulationResult& res) {
  std::string out;
  const Eigen::Index n = res.t.size();
  const double scale[3] = {1e6, 1e6, 1e3};
  const char* unit[3] = {"µm", "µm", "mrad"};
  for (int c = 0; c < 3; ++c) {
    std::vector<double> e(static_cast<size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i)
      e[static_cast<size_t>(i)] = scale[c] * res.e(i, c);
    const double b = scale[c] * r.boundary_layer_bound[c];
    out += line_chart_svg(std::string("e_") + kCoordNames[static_cast<size_t>(c)],
                          std::string("tracking error e of ") + kCoordNames[static_cast<size_t>(c)] + " [" +
                              unit[c] + "]",
                          res.t, {{kCoordNames[static_cast<size_t>(c)], e}},
                          {{b, "boundary-layer bound"}, {-b, "boundary-layer bound"}}) +
           "\n";
  }
  std::vector<std::pair<std::string, std::vector<double>>> tau;
  for (int j = 1; j < kNumActuators; ++j) {
    std::vector<double> v(static_cast<size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i)
      v[static_cast<size_t>(i)] = res.tau(i, j);
    tau.emplace_back(kActuatorNames[static_cast<size_t>(j)], std::move(v));
  }
  out += line_chart_svg("tau", "actuator torques [N m]", res.t, tau, {}) + "\n";
  std::vector<double> mu(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i)
    mu[static_cast<size_t>(i)] = res.mu_required[i];
  out += line_chart_svg("mu", "required friction coefficient [1]", res.t, {{"mu_required", mu}},
                        {{r.mu_limit, "mu limit"}}) +
         "\n";
  return out;
}

/// The sampled coordinates of a point that are not zero, as "m_1 = 0.12, l_3 = -0.04".
std::string point_text(const std::array<double, kNumSampled>& v) {
  std::string out;
  for (int c = 0; c < kNumSampled; ++c) {
    if (v[static_cast<size_t>(c)] == 0.0) continue;
    out += (out.empty() ? "" : ", ") + std::string(coordinate_name(c)) + " = " +
           fmt(v[static_cast<size_t>(c)], 3);
  }
  return out.empty() ? "the nominal point" : out;
}

const char* kStyle = R"(body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;
max-width:1100px;padding:0 1.2em 3em;color:#1b1f24;line-height:1.45}
h1{font-size:1.6em;margin:.8em 0 .3em}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #d0d7de}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}th,td{border:1px solid #d0d7de;padding:3px 7px;
text-align:left;vertical-align:top}th{background:#f3f5f7}td.n{text-align:right;font-variant-numeric:tabular-nums}
code{background:#f3f5f7;padding:0 3px;border-radius:3px;font-size:.92em}
.verdict{padding:.8em 1.1em;border-radius:6px;font-size:1.15em;margin:1em 0}
.pass{background:#dafbe1;border:2px solid #1a7f37}.fail{background:#ffebe9;border:2px solid #cf222e}
.inconclusive{background:#fff8c5;border:2px solid #9a6700}.none{background:#f3f5f7;border:2px solid #8c959f}
.figs{display:flex;flex-wrap:wrap;gap:10px}svg.figure{border:1px solid #d0d7de;border-radius:4px;background:#fff}
svg .bar{fill:#4c78a8}svg .axis{stroke:#57606a;stroke-width:1}svg .median{stroke:#8c959f;stroke-width:1.5}
svg .limit{stroke:#cf222e;stroke-width:2;stroke-dasharray:5 3}svg .lim{fill:#cf222e;font-size:10px;paint-order:stroke;stroke:#fff;stroke-width:3px}
svg .pos{fill:#d95f02}svg .capped{fill:#c8ccd0}svg .neg{fill:#1b9e77}svg text{font-size:11px;fill:#1b1f24}svg .ft{font-weight:600;font-size:12px}
svg .tick{font-size:10px;fill:#57606a}footer{margin-top:2em;color:#57606a;font-size:.85em}
tr:target{background:#fff8c5})";

/// The shifts of one metric of a comparison (q50, q90, q99 with their intervals) about zero.
std::string shifts_svg(const std::string& name, const nlohmann::ordered_json& m) {
  const Headline* h = nullptr;
  for (const Headline& k : kHeadlines)
    if (name == k.name) h = &k;
  const double scale = h != nullptr ? h->display_scale : 1.0;
  const std::string units = h != nullptr ? h->display_units : m.value("units", std::string("1"));
  const double W = 300, row = 22, top = 26, left = 40, right = 12, H = top + 3 * row + 22;
  std::vector<std::array<double, 3>> q; // shift, lo, hi
  double extent = 0.0;
  const auto number = [](const nlohmann::ordered_json& v) {
    return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
  };
  for (const auto& shift : m["quantile_shifts"]) {
    q.push_back(
        {scale * number(shift["shift"]), scale * number(shift["ci"][0]), scale * number(shift["ci"][1])});
    for (const double v : q.back())
      if (std::isfinite(v)) extent = std::max(extent, std::abs(v));
  }
  if (extent == 0.0) extent = 1.0;
  extent *= 1.1;
  const double pw = W - left - right;
  const auto x = [&](double v) { return left + (v + extent) / (2 * extent) * pw; };
  const std::string verdict = m.value("verdict", std::string(""));
  std::ostringstream s;
  s << "<svg class=\"figure\" data-metric=\"" << html_escape(name) << "\" width=\"" << W << "\" height=\""
    << H << "\" viewBox=\"0 0 " << W << " " << H << "\" role=\"img\"><title>" << html_escape(name)
    << ": quantile shifts, candidate - baseline</title><text x=\"4\" y=\"16\" class=\"ft\">"
    << html_escape(name) << " [" << html_escape(units) << "]: " << html_escape(verdict) << "</text>";
  s << "<line class=\"axis\" x1=\"" << num(x(0)) << "\" y1=\"" << top - 4 << "\" x2=\"" << num(x(0))
    << "\" y2=\"" << top + 3 * row << "\"/>";
  const char* labels[] = {"q50", "q90", "q99"};
  for (size_t k = 0; k < q.size() && k < 3; ++k) {
    const double yk = top + row * static_cast<double>(k) + row / 2;
    s << "<text x=\"" << left - 6 << "\" y=\"" << yk + 4 << "\" text-anchor=\"end\" class=\"tick\">"
      << labels[k] << "</text>";
    if (std::isfinite(q[k][1]) && std::isfinite(q[k][2]))
      s << "<rect class=\""
        << (q[k][1] > 0   ? "pos"
            : q[k][2] < 0 ? "neg"
                          : "bar")
        << "\" x=\"" << num(x(q[k][1])) << "\" y=\"" << yk - 4 << "\" width=\""
        << num(std::max(1.0, x(q[k][2]) - x(q[k][1]))) << "\" height=\"8\"><title>" << labels[k] << " shift "
        << fmt(q[k][0]) << " [" << fmt(q[k][1]) << ", " << fmt(q[k][2]) << "] " << html_escape(units)
        << "</title></rect>";
    if (std::isfinite(q[k][0]))
      s << "<line class=\"median\" x1=\"" << num(x(q[k][0])) << "\" y1=\"" << yk - 7 << "\" x2=\""
        << num(x(q[k][0])) << "\" y2=\"" << yk + 7 << "\"/>";
  }
  s << "<text x=\"" << left << "\" y=\"" << H - 4 << "\" class=\"tick\">" << fmt(-extent, 3)
    << "</text><text x=\"" << num(x(0)) << "\" y=\"" << H - 4 << "\" text-anchor=\"middle\" class=\"tick\">0 "
    << "(better &larr; &rarr; worse)</text><text x=\"" << W - right << "\" y=\"" << H - 4
    << "\" text-anchor=\"end\" class=\"tick\">" << fmt(extent, 3) << "</text></svg>";
  return s.str();
}

double jnum(const nlohmann::ordered_json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>()
                                                                : std::numeric_limits<double>::quiet_NaN();
}

/// The yield against the box scale k of one margin axis: each level's yield with its interval,
/// the target, k*_prob and k*_det.
std::string yield_svg(const std::string& axis, const nlohmann::ordered_json& a, double target) {
  std::vector<std::array<double, 4>> pts; // k, yield, lo, hi
  for (const auto& L : a["probabilistic"]["levels"]) {
    if (!L.contains("interval") || !L["interval"].is_array() || L["interval"].size() != 2) continue;
    const auto& ci = L["interval"];
    pts.push_back({jnum(L, "k"), jnum(L, "yield"), ci[0].is_number() ? ci[0].get<double>() : 0.0,
                   ci[1].is_number() ? ci[1].get<double>() : 1.0});
  }
  std::sort(pts.begin(), pts.end());
  const double W = 420, H = 240, left = 44, right = 12, top = 26, bottom = 40;
  std::ostringstream s;
  s << "<svg class=\"figure\" data-metric=\"yield_" << html_escape(axis) << "\" width=\"" << W
    << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H
    << "\" role=\"img\"><title>yield against k, " << html_escape(axis) << " axis</title><text x=\"" << left
    << "\" y=\"16\" class=\"ft\">yield P(every requirement met) against k: " << html_escape(axis)
    << "</text>";
  double kmax = 0.0;
  for (const auto& p : pts)
    if (std::isfinite(p[0])) kmax = std::max(kmax, p[0]);
  const nlohmann::ordered_json det = a.value("deterministic", nlohmann::ordered_json::object());
  const double kdet = jnum(det, "k_star"), kprob = jnum(a["probabilistic"], "k_star");
  for (const double k : {kdet, kprob})
    if (std::isfinite(k)) kmax = std::max(kmax, k);
  if (pts.empty() || kmax <= 0.0) {
    s << "<text x=\"" << W / 2 << "\" y=\"" << H / 2 << "\" text-anchor=\"middle\">no level</text></svg>";
    return s.str();
  }
  // The initial-state axis spans decades (k = 1: 1 mm, 1 mrad, ...): a log scale, as plot_margin.py.
  double kmin = kmax;
  for (const auto& p : pts)
    if (std::isfinite(p[0]) && p[0] > 0.0) kmin = std::min(kmin, p[0]);
  for (const double k : {kdet, kprob})
    if (std::isfinite(k) && k > 0.0) kmin = std::min(kmin, k);
  const bool logx = axis == "initial_state" && kmin > 0.0 && kmax / kmin > 20.0;
  kmax *= 1.05;
  const double k0 = logx ? kmin / 1.3 : 0.0;
  const double pw = W - left - right, ph = H - top - bottom;
  const auto x = [&](double k) {
    return logx ? left + std::log(std::max(k, k0) / k0) / std::log(kmax / k0) * pw : left + k / kmax * pw;
  };
  const auto y = [&](double v) { return top + ph - v * ph; };
  s << "<line class=\"axis\" x1=\"" << left << "\" y1=\"" << top + ph << "\" x2=\"" << W - right << "\" y2=\""
    << top + ph << "\"/><line class=\"axis\" x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left
    << "\" y2=\"" << top + ph << "\"/>";
  for (int t = 0; t <= 4; ++t) {
    const double kt = logx ? k0 * std::pow(kmax / k0, t / 4.0) : kmax * t / 4;
    s << "<text x=\"" << num(x(kt)) << "\" y=\"" << top + ph + 13
      << "\" text-anchor=\"middle\" class=\"tick\">" << fmt(kt, 3) << "</text><text x=\"" << left - 4
      << "\" y=\"" << num(y(t / 4.0) + 3) << "\" text-anchor=\"end\" class=\"tick\">" << fmt(t / 4.0, 2)
      << "</text>";
  }
  s << "<text x=\"" << W - right << "\" y=\"" << H - 4 << "\" text-anchor=\"end\" class=\"tick\">box scale k"
    << (logx ? " (log)" : "") << "</text>";
  if (std::isfinite(target))
    s << "<line class=\"limit\" x1=\"" << left << "\" y1=\"" << num(y(target)) << "\" x2=\"" << W - right
      << "\" y2=\"" << num(y(target)) << "\"/><text class=\"lim\" x=\"" << left + 4 << "\" y=\""
      << num(y(target) + 12) << "\">target " << fmt(target) << "</text>";
  for (const auto& p : pts)
    s << "<line class=\"median\" x1=\"" << num(x(p[0])) << "\" y1=\"" << num(y(p[2])) << "\" x2=\""
      << num(x(p[0])) << "\" y2=\"" << num(y(p[3])) << "\"/><rect class=\"bar\" x=\"" << num(x(p[0]) - 2.5)
      << "\" y=\"" << num(y(p[1]) - 2.5) << "\" width=\"5\" height=\"5\"><title>k = " << fmt(p[0])
      << ": yield " << fmt(p[1]) << " [" << fmt(p[2]) << ", " << fmt(p[3]) << "]</title></rect>";
  int row = 0;
  for (const auto& [k, name, colour] :
       {std::tuple{kprob, "k*_prob", "#d95f02"}, std::tuple{kdet, "k*_det", "#1b9e77"}}) {
    if (!std::isfinite(k)) continue;
    s << "<line x1=\"" << num(x(k)) << "\" y1=\"" << top << "\" x2=\"" << num(x(k)) << "\" y2=\"" << top + ph
      << "\" style=\"stroke:" << colour << ";stroke-width:1.5;stroke-dasharray:2 2\"/><text x=\""
      << num(x(k) + 3) << "\" y=\"" << top + ph - 30 - 12 * row++ << "\" class=\"tick\">" << name << " = "
      << fmt(k, 3) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

/// The one-at-a-time margins as a tornado: each item's margin down and up [%], the tightest on
/// top, the requirement it breaks beside the bar (grey: no failure up to the cap).
std::string tornado_svg(const nlohmann::ordered_json& rows) {
  struct Item {
    std::string name;
    double down = std::numeric_limits<double>::quiet_NaN(), up = std::numeric_limits<double>::quiet_NaN();
    std::string down_breaks, up_breaks;
    bool down_capped = false, up_capped = false;
  };
  std::vector<Item> items;
  double extent = 0.0;
  for (const auto& r : rows) {
    const std::string name = r.value("item", std::string("?"));
    auto it = std::find_if(items.begin(), items.end(), [&](const Item& i) { return i.name == name; });
    if (it == items.end()) {
      items.emplace_back();
      items.back().name = name;
      it = items.end() - 1;
    }
    const double v = 100.0 * jnum(r, "margin");
    const std::string breaks =
        r.contains("breaks") && r["breaks"].is_string() ? r["breaks"].get<std::string>() : "";
    const bool capped = r.contains("capped") && r["capped"].is_boolean() && r["capped"].get<bool>();
    if (jnum(r, "direction") > 0)
      it->up = v, it->up_breaks = breaks, it->up_capped = capped;
    else
      it->down = v, it->down_breaks = breaks, it->down_capped = capped;
    if (std::isfinite(v)) extent = std::max(extent, std::abs(v));
  }
  const auto tight = [](const Item& i) {
    const double a = std::isfinite(i.down) ? std::abs(i.down) : 1e300,
                 b = std::isfinite(i.up) ? std::abs(i.up) : 1e300;
    return std::min(a, b);
  };
  std::stable_sort(items.begin(), items.end(),
                   [&](const Item& a, const Item& b) { return tight(a) < tight(b); });
  const double W = 860, row = 16, top = 26, label = 130, n = static_cast<double>(items.size());
  const double H = top + row * n + 12, half = (W - label - 220) / 2, mid = label + 110 + half;
  if (extent == 0.0) extent = 1.0;
  std::ostringstream s;
  s << "<svg class=\"figure\" data-metric=\"tornado\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H
    << "\" role=\"img\"><title>one-at-a-time margins</title><text x=\"4\" y=\"16\" class=\"ft\">"
    << "one-at-a-time margins: the relative error of the parameter alone before a requirement breaks "
       "[%]</text>";
  s << "<line class=\"axis\" x1=\"" << mid << "\" y1=\"" << top - 4 << "\" x2=\"" << mid << "\" y2=\""
    << top + row * n << "\"/>";
  for (size_t k = 0; k < items.size(); ++k) {
    const Item& it = items[k];
    const double yk = top + row * static_cast<double>(k);
    // "I3 (inertia)", "l (length, all links)": I and l look alike in most fonts (plot_margin.py's labels).
    const char g = it.name.empty() ? '?' : it.name[0];
    const char* word = g == 'm'   ? "mass"
                       : g == 'I' ? "inertia"
                       : g == 'l' ? "length"
                       : g == 'd' ? "CoM offset"
                                  : "";
    std::string shown_name = it.name;
    if (*word != '\0') {
      const size_t all = it.name.find(" (all links)");
      shown_name = all != std::string::npos ? it.name.substr(0, all) + " (" + word + ", all links)"
                                            : it.name + " (" + word + ")";
    }
    s << "<text x=\"" << label << "\" y=\"" << yk + 11 << "\" text-anchor=\"end\" class=\"tick\">"
      << html_escape(shown_name) << "</text>";
    for (const auto& [v, breaks, capped] : {std::tuple{it.down, it.down_breaks, it.down_capped},
                                            std::tuple{it.up, it.up_breaks, it.up_capped}}) {
      if (!std::isfinite(v)) continue;
      const double w = std::abs(v) / extent * half;
      const std::string what = capped ? std::string(" (cap)") : " " + html_escape(breaks);
      s << "<rect class=\"" << (capped ? "capped" : "pos") << "\" x=\"" << num(v >= 0 ? mid : mid - w)
        << "\" y=\"" << yk + 2 << "\" width=\"" << num(std::max(w, 0.5)) << "\" height=\"" << row - 4
        << "\"><title>" << html_escape(it.name) << " " << fmt(v, 3) << " %" << what
        << "</title></rect><text x=\"" << num(v >= 0 ? mid + w + 3 : mid - w - 3) << "\" y=\"" << yk + 11
        << "\" text-anchor=\"" << (v >= 0 ? "start" : "end") << "\" class=\"tick\">" << fmt(v, 3) << " %"
        << what << "</text>";
    }
  }
  s << "</svg>";
  return s.str();
}

/// The margin result's section: its headline, k* per axis, the yield curves and the tornado.
std::string margin_section(const nlohmann::ordered_json& m) {
  std::ostringstream h;
  h << "<h2>Robustness margins</h2>\n<p><code>bipedmc margin</code> of <code>"
    << html_escape(m.value("study", std::string("")))
    << "</code>: " << html_escape(m.value("headline", std::string("")))
    << ".</p>\n<table id=\"margins\"><tr><th>axis</th><th>k* deterministic (worst case "
       "found)</th><th>binding "
       "requirement</th><th>k* probabilistic (yield target)</th></tr>\n";
  for (const char* axis : {"parameters", "initial_state"}) {
    if (!m.contains(axis) || !m[axis].is_object()) continue;
    const auto& a = m[axis];
    const nlohmann::ordered_json det = a.value("deterministic", nlohmann::ordered_json::object());
    const nlohmann::ordered_json prob = a.value("probabilistic", nlohmann::ordered_json::object());
    const bool binding = det.contains("binding_requirement") && det["binding_requirement"].is_string();
    h << "<tr><td>" << axis << "</td><td class=\"n\">" << fmt(jnum(det, "k_star")) << "</td><td>"
      << (binding ? html_escape(det["binding_requirement"].get<std::string>()) : std::string("-"))
      << "</td><td class=\"n\">" << fmt(jnum(prob, "k_star")) << "</td></tr>\n";
  }
  h << "</table>\n<div class=\"figs\" id=\"margin_figures\">\n";
  for (const char* axis : {"parameters", "initial_state"})
    if (m.contains(axis) && m[axis].is_object() && m[axis].contains("probabilistic") &&
        m[axis]["probabilistic"].is_object() && m[axis]["probabilistic"].contains("levels") &&
        m[axis]["probabilistic"]["levels"].is_array() && !m[axis]["probabilistic"]["levels"].empty())
      h << yield_svg(axis, m[axis], jnum(m, "yield_target")) << "\n";
  if (m.contains("one_at_a_time") && m["one_at_a_time"].is_array() && !m["one_at_a_time"].empty())
    h << tornado_svg(m["one_at_a_time"]) << "\n";
  h << "</div>\n";
  return h.str();
}

} // namespace

bool is_margin_json(const nlohmann::ordered_json& j) {
  return j.is_object() && j.contains("headline") && j.contains("parameters") && j.contains("one_at_a_time");
}

std::string compare_html(const nlohmann::ordered_json& c) {
  const std::string verdict = c.value("verdict", std::string("n/a"));
  const std::string banner = verdict == "regressed" ? "fail" : verdict == "improved" ? "pass" : "none";
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>Campaign "
       "comparison</title>\n"
    << "<style>" << kStyle << "</style>\n</head>\n<body>\n";
  h << "<div id=\"verdict\" class=\"verdict " << banner << "\"><b>Verdict: " << html_escape(verdict)
    << "</b> &mdash; " << html_escape(c.value("statement", std::string(""))) << "</div>\n";
  h << "<section id=\"comparison\">" << markdown_section(compare_markdown(c)) << "</section>\n";
  h << "<h2>Quantile shifts</h2>\n<p>Candidate - baseline per metric, positive = worse: the bar is the "
       "interval, "
       "the tick the shift (orange: entirely worse, green: entirely better).</p>\n<div class=\"figs\" "
       "id=\"shifts\">\n";
  for (const auto& [name, m] : c["metrics"].items())
    if (m.contains("quantile_shifts")) h << shifts_svg(name, m) << "\n";
  h << "</div>\n<footer>Written by bipedmc " << kBuildVersion << " (commit " << html_escape(build_commit())
    << ", instruction set " << kBuildIsa
    << ").  One file: no script, no network access.</footer>\n</body>\n</html>\n";
  return h.str();
}

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
    case '&': out += "&amp;"; break;
    case '<': out += "&lt;"; break;
    case '>': out += "&gt;"; break;
    case '"': out += "&quot;"; break;
    case '\'': out += "&#39;"; break;
    default: out += c;
    }
  }
  return out;
}

long worst_sample_to_replay(const RobustnessReport& r, std::string& why) {
  if (!r.first_failures.empty()) {
    const FailedSample& f = r.first_failures.front();
    why = std::string("the first sample that failed (") + to_string(f.status) + ")";
    return f.index;
  }
  std::vector<std::pair<long, int>> count; // sample, headlines it is the worst of
  for (const HeadlineSummary& m : r.metrics) {
    if (m.n == 0 || m.worst_sample.index < 0 || !m.headline->compared) continue;
    auto it = std::find_if(count.begin(), count.end(),
                           [&](const auto& c) { return c.first == m.worst_sample.index; });
    if (it == count.end())
      count.emplace_back(m.worst_sample.index, 1);
    else
      ++it->second;
  }
  if (count.empty()) return -1;
  const auto best = std::min_element(count.begin(), count.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  why = "the worst sample of " + std::to_string(best->second) + " of the compared headline metrics";
  return best->first;
}

std::string report_html(const RobustnessReport& r, const CampaignData& d, const std::string& campaign_arg,
                        const HtmlReplay& replay, const nlohmann::ordered_json* margin) {
  Points points{campaign_arg.empty() ? r.file : campaign_arg, {}};
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<title>Robustness report: " << html_escape(r.study_name) << "</title>\n<style>" << kStyle
    << "</style>\n</head>\n<body>\n";
  h << "<h1>Robustness report: " << html_escape(r.study_name) << "</h1>\n";
  h << "<p>Campaign <code>" << html_escape(r.file) << "</code>: " << r.samples << " samples ("
    << html_escape(r.design) << " design, seed " << html_escape(r.seed) << ", " << html_escape(r.mode) << ", "
    << html_escape(r.side) << " box), " << r.done << " done: " << r.complete_trajectories << " ended ok, "
    << r.closed_loop_failure_rate.k << " failed in closed loop, " << r.design_failure_rate.k
    << " had no controller (design).</p>\n";

  // The verdict banner.
  const RequirementResults& q = r.requirements;
  if (!q.list.empty() && q.has_target) {
    const YieldVerdict& v = q.verdict;
    h << "<div id=\"verdict\" class=\"verdict " << to_string(v.verdict)
      << "\"><b>Verdict: " << to_string(v.verdict) << "</b> &mdash; required P(every requirement met) &ge; "
      << fmt(v.target) << " at " << fmt(100.0 * v.level) << " % confidence; observed " << v.k << " of " << v.n
      << " samples, yield " << fmt(v.estimate) << ", Clopper-Pearson interval [" << fmt(v.lo) << ", "
      << fmt(v.hi) << "]";
    if (v.verdict == Verdict::kInconclusive && v.more_samples > 0)
      h << "; about " << v.more_samples << " more samples at this yield would decide it";
    h << ".</div>\n";
  } else {
    h << "<div id=\"verdict\" class=\"verdict none\"><b>No verdict</b>: the study states "
      << (q.list.empty() ? "no <code>[requirements]</code>" : "requirements but no yield target")
      << ", so the report describes the campaign without judging it.</div>\n";
  }
  if (!r.missing_metrics.empty())
    h << "<p>Metrics not in this file (written by an older bipedmc): " << html_escape(r.missing_metrics)
      << ".</p>\n";
  h << "<section id=\"tested\">" << markdown_section(what_was_tested_markdown(r)) << "</section>\n";

  if (!q.list.empty()) {
    const long with_controller = q.done - q.design_failures;
    const auto yield = [](long k, long n) {
      return n > 0 ? fmt(static_cast<double>(k) / static_cast<double>(n)) : std::string("n/a");
    };
    h << "<h2>Requirements</h2>\n<table "
         "id=\"requirements\"><tr><th>requirement</th><th>condition</th><th>met</th>"
         "<th>yield</th></tr>\n";
    if (q.design_failures > 0)
      h << "<tr><td>design</td><td>the offline design of (20)-(21) gives a controller</td><td class=\"n\">"
        << with_controller << "/" << q.done << "</td><td class=\"n\">" << yield(with_controller, q.done)
        << "</td></tr>\n";
    for (size_t k = 0; k < q.list.size(); ++k)
      h << "<tr><td>" << html_escape(q.list[k].name) << "</td><td>" << html_escape(q.list[k].condition)
        << "</td><td class=\"n\">" << q.met[k] << "/" << with_controller << "</td><td class=\"n\">"
        << yield(q.met[k], with_controller) << "</td></tr>\n";
    h << "<tr><td>all</td><td>every requirement</td><td class=\"n\">" << q.all_met << "/" << q.done
      << "</td><td class=\"n\">" << yield(q.all_met, q.done) << "</td></tr>\n</table>\n";
  }

  // Outcomes and rates.
  const auto rate = [](const RateEstimate& e) {
    return fmt(e.estimate) + " (" + std::to_string(e.k) + "/" + std::to_string(e.n) + ", " +
           fmt(100 * e.level) + " % Clopper-Pearson [" + fmt(e.lo) + ", " + fmt(e.hi) + "])";
  };
  h << "<h2>Outcomes</h2>\n<table id=\"outcomes\"><tr><th>status</th><th>class</th><th>samples</th></tr>\n";
  for (int c = 0; c < kNumSimStatus; ++c) {
    const auto st = static_cast<SimStatus>(c);
    h << "<tr><td>" << to_string(st) << "</td><td>" << failure_class(st) << "</td><td class=\"n\">"
      << r.status[static_cast<size_t>(c)] << "</td></tr>\n";
  }
  h << "</table>\n<ul><li>failure rate " << rate(r.failure_rate) << "</li><li>design (no controller) "
    << rate(r.design_failure_rate) << "</li><li>closed loop, of the samples with a controller "
    << rate(r.closed_loop_failure_rate) << "</li><li>fraction needing &mu; &gt; " << fmt(r.mu_limit) << ": "
    << rate(r.mu_exceedance_rate) << "</li><li>probabilistic worst case: with confidence "
    << fmt(1.0 - r.delta) << ", a new parameter set " << (r.worst_case_n == r.done ? "" : "that ends ok ")
    << "exceeds the sampled worst case with probability at most " << fmt(r.epsilon)
    << " (n = " << r.worst_case_n << "; " << html_escape(r.valid_for_design) << ")</li></ul>\n";

  // The headline tables: the bad tail of each metric with its intervals, units and definitions.
  h << "<h2>Headline metrics</h2>\n";
  for (const bool larger_is_worse : {true, false}) {
    h << "<p>" << (larger_is_worse ? "Larger is worse:" : "Low is bad (the bad tail is the low quantiles):")
      << "</p>\n<table class=\"headline\" id=\"headline_" << (larger_is_worse ? "larger" : "lower")
      << "\"><tr><th>metric</th><th>unit</th><th>worst</th><th>sample</th>"
      << (larger_is_worse ? "<th>median [CI]</th><th>q90 [CI]</th><th>q99 [CI]</th>"
                          : "<th>median [CI]</th><th>q10 [CI]</th><th>q1 [CI]</th>")
      << "<th>definition</th></tr>\n";
    for (const HeadlineSummary& m : r.metrics) {
      if (m.n == 0 || m.headline->larger_is_worse != larger_is_worse) continue;
      const Headline& hl = *m.headline;
      h << "<tr><td>" << hl.name << "</td><td>" << html_escape(hl.display_units) << "</td><td class=\"n\">";
      if (m.censored == 0)
        h << shown(hl, m.worst);
      else
        h << "failed (" << m.censored << ")"
          << (m.worst_completed_sample.index >= 0 ? "; ok: " + shown(hl, m.worst_completed) : std::string());
      h << "</td><td class=\"n\">" << points.sample(m.worst_sample.index, "worst " + std::string(hl.name))
        << "</td>";
      for (const QuantileRow& qr : m.quantiles)
        h << "<td class=\"n\">" << report_text::quantile_cell(m, qr, report_text::kHtml) << "</td>";
      h << "<td>" << html_escape(hl.definition) << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<p>Intervals: distribution-free order-statistic intervals at 95 %; + a one-sided bound, * an "
       "interval "
       "that reaches neither side at the level.  A sample that failed in closed loop is censored: it ranks "
       "beyond every value of the samples that ended ok (\"&gt; v\" / \"&lt; v\").</p>\n";

  // The distributions, with the requirement limits.
  h << "<h2>Distributions</h2>\n<p>Histograms of the headline metrics over the samples that ended ok (30 "
       "bins), "
       "in the units of the tables.</p>\n<div class=\"figs\" id=\"distributions\">\n";
  for (const HeadlineSummary& m : r.metrics) {
    if (m.n == 0) continue;
    const Headline& hl = *m.headline;
    std::vector<double> values;
    for (const long i : d.ok_rows) {
      const double v = headline_value(hl, d.row(hl.metric, i));
      if (!std::isnan(v)) values.push_back(hl.display_scale * v);
    }
    const double median = m.quantiles.empty() ? std::numeric_limits<double>::quiet_NaN()
                                              : hl.display_scale * m.quantiles[0].value;
    h << histogram_svg(hl, values, m.censored, median, limits_on(hl, q)) << "\n";
  }
  h << "</div>\n";

  // The replayed worst sample's trajectories.
  if (replay.result != nullptr) {
    h << "<h2>The worst sample's trajectories</h2>\n<p>Sample "
      << points.sample(replay.sample, "trajectories shown") << ", " << html_escape(replay.why)
      << ", replayed (status " << to_string(replay.result->status)
      << "): the tracking errors with the boundary-layer bound "
         "&plusmn;2&epsilon;<sub>i</sub>/(e&Lambda;<sub>i</sub>), "
         "the actuator torques and the required friction with the study's &mu; limit.</p>\n<div "
         "class=\"figs\" "
         "id=\"trajectories\">\n"
      << replay_figures(r, *replay.result) << "</div>\n";
  }

  // The sensitivity ranking.
  h << "<h2>Sensitivity</h2>\n<p>Partial rank correlation (PRCC) of each headline metric with the box's "
       "coordinates, the 8 largest |PRCC| (hover a bar for its Spearman coefficient).  Sobol' and Morris "
       "indices "
       "are not part of a campaign file: <code>bipedmc sensitivity STUDY</code> computes them.</p>\n<div "
       "class=\"figs\" id=\"sensitivity\">\n";
  bool any_sensitivity = false;
  for (size_t k = 0; k < r.sensitivity.size(); ++k) {
    const Sensitivity& s = r.sensitivity[k];
    if (!s.computed || s.constant || s.ranking.empty()) continue;
    any_sensitivity = true;
    h << prcc_svg(kHeadlines[k], s) << "\n";
  }
  h << "</div>\n";
  if (!any_sensitivity) h << "<p>No rank correlation: too few samples with a value.</p>\n";

  // The Lyapunov conditions.
  const LyapunovSummary& ly = r.lyapunov;
  h << "<h2>Lyapunov conditions (20)&ndash;(21) along the trajectories</h2>\n<table id=\"lyapunov\">"
    << "<tr><td>samples with realized &nu;<sub>i</sub> &lt; 1 for all i (20)</td><td class=\"n\">"
    << ly.nu_below_one << " of " << ly.n
    << "</td></tr><tr><td>samples with &alpha; margin &ge; 1 for all i (21)</td><td class=\"n\">"
    << ly.alpha_margin_at_least_one << " of " << ly.n << "</td></tr>";
  for (const HeadlineSummary& m : r.metrics) {
    const std::string name = m.headline->name;
    if (name != "nu_realized" && name != "alpha_margin") continue;
    h << "<tr><td>worst " << name << "</td><td class=\"n\">" << fmt(m.worst_completed) << " ("
      << points.sample(m.worst_completed_sample.index, "worst ok " + name) << ")</td></tr>";
  }
  h << "<tr><td>realized K_min (min diagonal of C &#264;<sup>-</sup>)</td><td class=\"n\">"
    << fmt(ly.k_min_realized) << " (design " << fmt(ly.k_min_design)
    << ")</td></tr><tr><td>samples where the margin held but |s| left "
    << "the boundary layer</td><td class=\"n\">" << ly.margin_held_but_left_layer.size() << "</td></tr>";
  if (ly.failed > 0)
    h << "<tr><td>failed in closed loop (counted as not holding)</td><td class=\"n\">" << ly.failed
      << "</td></tr>";
  h << "</table>\n";

  // The worst-case search: the corners and the optimum of each objective, with the point.
  if (r.search_section == SearchSection::kStored) {
    h << "<h2>Worst-case search</h2>\n<p>" << r.search.corners.size() << " structured corners, then "
      << html_escape(r.search.method) << " from the worst samples and corners of each objective.</p>\n"
      << "<table id=\"search\"><tr><th>objective</th><th>sampled max</th><th>worst corner</th><th>after the "
         "search</th><th>status</th><th>evaluations</th><th>the worst point's parameters (relative "
         "errors)</th>"
         "<th>replay</th></tr>\n";
    for (const WorstCaseObjective& o : r.search.objectives) {
      const int evals = run_evaluations(o);
      const WorstCaseRun* best = best_run(o);
      std::string corner = "not evaluated";
      if (o.corner_best >= 0 && static_cast<size_t>(o.corner_best) < r.search.corners.size())
        corner = fmt(o.corner_max) + " (" + r.search.corners[static_cast<size_t>(o.corner_best)].label + ")";
      h << "<tr><td>" << html_escape(o.name) << "</td><td class=\"n\">" << fmt(o.sampled_max)
        << (o.sampled_failures > 0 ? " (" + std::to_string(o.sampled_failures) + " failed)" : std::string())
        << "</td><td>" << html_escape(corner) << "</td><td class=\"n\">" << fmt(o.searched_max) << "</td><td>"
        << (best == nullptr       ? "n/a"
            : r.search.has_status ? to_string(best->best_metrics.status)
                                  : "not stored")
        << "</td><td class=\"n\">" << evals << "</td><td>"
        << (best == nullptr ? std::string("n/a") : html_escape(point_text(best->best))) << "</td><td>"
        << points.worst(o.name, "worst point of " + o.name) << "</td></tr>\n";
    }
    h << "</table>\n";
    if (!r.search.corners.empty()) {
      h << "<details><summary>The " << r.search.corners.size() << " structured corners</summary>\n<table "
        << "id=\"corners\"><tr><th>corner</th><th>status</th><th>its parameters (relative "
           "errors)</th></tr>\n";
      for (const WorstCaseCorner& c : r.search.corners)
        h << "<tr><td>" << html_escape(c.label) << "</td><td>" << to_string(c.metrics.status)
          << (c.message.empty() ? std::string() : ": " + html_escape(c.message)) << "</td><td>"
          << html_escape(point_text(c.point)) << "</td></tr>\n";
      h << "</table></details>\n";
    }
  } else {
    h << "<h2>Worst-case search</h2>\n<p>"
      << (r.search_section == SearchSection::kNotStored
              ? "Not in the campaign file: <code>bipedmc search " + html_escape(r.file) + "</code> runs it."
              : std::string("Left out (--no-search)."))
      << "</p>\n";
  }

  if (margin != nullptr) h << margin_section(*margin);

  // The implementation factors, when the campaign varies them.
  if (!d.factor_ids.empty()) {
    h << "<h2>Implementation factors</h2>\n<table "
         "id=\"factors\"><tr><th>factor</th><th>unit</th><th>range</th>"
         "<th>min drawn</th><th>max drawn</th></tr>\n";
    const size_t F = d.factor_ids.size();
    for (size_t f = 0; f < F; ++f) {
      const int id = d.factor_ids[f];
      const FactorRange& fr = r.study.uncertainty.factors.range[static_cast<size_t>(id)];
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (long i = 0; i < d.rows(); ++i) {
        const double v = d.factors[static_cast<size_t>(i) * F + f];
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      }
      h << "<tr><td>" << kFactorInfo[static_cast<size_t>(id)].name << "</td><td>"
        << html_escape(kFactorInfo[static_cast<size_t>(id)].unit) << "</td><td>[" << fmt(fr.lo) << ", "
        << fmt(fr.hi) << "]</td><td class=\"n\">" << fmt(lo) << "</td><td class=\"n\">" << fmt(hi)
        << "</td></tr>\n";
    }
    h << "</table>\n";
  }

  if (!r.first_failures.empty()) {
    h << "<h2>First failed samples</h2>\n<table "
         "id=\"failures\"><tr><th>sample</th><th>status</th><th>reason</th></tr>\n";
    for (const FailedSample& f : r.first_failures)
      h << "<tr><td>" << points.sample(f.index, "failed (" + std::string(to_string(f.status)) + ")")
        << "</td><td>" << to_string(f.status) << "</td><td>" << html_escape(f.message) << "</td></tr>\n";
    h << "</table>\n";
  }

  // Every point the page shows, with the command that replays it.
  h << "<h2>Traceable points</h2>\n<p>Each sample or point above links here: the command replays it bit for "
       "bit "
       "(its full time series in an HDF5 file, <code>--out FILE</code>).</p>\n<table "
       "id=\"points\"><tr><th>#</th>"
       "<th>shown as</th><th>replay command</th></tr>\n";
  for (size_t k = 0; k < points.rows.size(); ++k)
    h << "<tr id=\"p" << k + 1 << "\"><td>" << k + 1 << "</td><td>" << html_escape(points.rows[k].first)
      << "</td><td><code>" << html_escape(points.rows[k].second) << "</code></td></tr>\n";
  h << "</table>\n";
  h << "<footer>Written by bipedmc " << kBuildVersion << " (commit " << html_escape(build_commit())
    << ", instruction set " << kBuildIsa << ") from the campaign file alone; study hash "
    << html_escape(r.study_hash) << ".  One file: no script, no network access.</footer>\n</body>\n</html>\n";
  return h.str();
}

} // namespace bipedmc
