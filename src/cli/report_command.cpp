// bipedmc report FILE [--no-search] [--threads K] [--html [OUT]]: robustness report of a
// campaign, printed and written as FILE-stem.report.json and .report.md beside the file, and with
// --html as one self-contained HTML page (OUT, or FILE-stem.report.html beside the file).  Reads
// only: the worst-case search is the one stored by the campaign (--no-search leaves it out of the
// report; --threads is accepted for compatibility and unused); --html replays one sample, the
// worst, for the page's trajectory figures (app/html_report.hpp).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "app/html_report.hpp"
#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/atomic_file.hpp"
#include "io/study_file.hpp"
#include "report/report_html.hpp"
#include "report/report_json.hpp"
#include "report/report_markdown.hpp"
#include "report/robustness_report.hpp"

namespace bipedmc::cli {

namespace {

struct ReportArgs {
  std::string file;
  bool no_search = false;
  int threads = 0;
  bool html = false;     ///< --html given
  std::string html_path; ///< its value ("" : beside FILE)
  std::string margin;    ///< --margin: the JSON of `bipedmc margin` drawn on the page
};

int run(const ReportArgs& args) {
  RobustnessReport report;
  CampaignData data;
  try {
    ReportOptions options;
    options.search = !args.no_search;
    options.threads = args.threads;
    // Streamed column by column from the header alone; the HTML page still reads every row
    // (its histograms and the replay of the worst sample take them from memory).
    data = args.html ? load_campaign(args.file) : load_campaign_header(args.file);
    report = analyze(data, options);
  } catch (const StudyError& e) {
    std::cerr << "bipedmc: " << args.file << ": the stored study does not parse: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "bipedmc: cannot report on " << args.file << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  const std::filesystem::path path(args.file);
  const std::filesystem::path base = path.parent_path() / path.stem();
  const std::string json_path = base.string() + ".report.json", md_path = base.string() + ".report.md";
  const std::string md = report_markdown(report);
  std::vector<std::pair<std::string, std::string>> files = {{json_path, report_json(report).dump(2) + "\n"},
                                                            {md_path, md}};
  nlohmann::ordered_json margin;
  if (!args.margin.empty()) {
    std::ifstream in(args.margin);
    margin = nlohmann::ordered_json::parse(in, nullptr, false);
    if (!in.is_open() || margin.is_discarded() || !is_margin_json(margin)) {
      std::cerr
          << "bipedmc: " << args.margin
          << ": not the JSON of bipedmc margin (it needs the keys headline, parameters, one_at_a_time)\n";
      return kExitBadInput;
    }
  }
  if (args.html) {
    std::string warning; // the worst sample's replay failed: a page without its trajectories
    files.emplace_back(
        args.html_path.empty() ? base.string() + ".report.html" : args.html_path,
        html_report(report, data, args.file, &warning, args.margin.empty() ? nullptr : &margin));
    if (!warning.empty()) std::cerr << "bipedmc: " << args.file << ": " << warning << "\n";
  }
  for (const auto& [file, text] : files) {
    try {
      write_text_file_atomically(file, text, true);
    } catch (...) {
      return report_error(); // OutputError: "cannot write <file>: <reason>", 3
    }
  }
  std::cout << md << "\nwrote " << json_path << " and " << md_path;
  if (args.html) std::cout << " and " << files.back().first;
  std::cout << "\n";
  // A verdict decides the status of a complete campaign: 0 pass, 1 fail, 4 inconclusive.
  if (report.done == report.samples && report.requirements.has_target && !report.requirements.list.empty())
    return verdict_exit_status(report.requirements.verdict.verdict);
  return report.done == report.samples ? kExitOk : kExitRunFailed;
}

} // namespace

std::function<int()> add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub =
      app.add_subcommand("report", "Robustness report of a campaign file (Markdown and JSON beside it)");
  sub->add_option("file", args->file, "Campaign file")->required();
  sub->add_flag("--no-search", args->no_search, "Leave the stored worst-case search out of the report");
  add_integer_option(sub, "--threads,-j", args->threads, 0, kMaxThreads,
                     "Unused: the report runs no simulation (the search is stored by the campaign)");
  sub->add_option("--html", args->html_path,
                  "Also write the report as one self-contained HTML page (default: FILE-stem.report.html)")
      ->expected(0, 1);
  sub->add_option(
         "--margin", args->margin,
         "With --html: the JSON of bipedmc margin (--json FILE) drawn on the page: yield against k, tornado")
      ->needs("--html");
  return [args, sub] {
    args->html = sub->count("--html") > 0;
    return run(*args);
  };
}

} // namespace bipedmc::cli
