#include "app/html_report.hpp"

#include <exception>

#include "app/replay.hpp"
#include "campaign/campaign_data.hpp"
#include "report/report_html.hpp"

namespace bipedmc {

std::string html_report(const RobustnessReport& r, const CampaignData& d, const std::string& campaign_arg,
                        std::string* warning, const nlohmann::ordered_json* margin) {
  HtmlReplay shown;
  Replay replay;
  shown.sample = worst_sample_to_replay(r, shown.why);
  if (shown.sample >= 0) {
    try {
      replay = replay_point(d, ReplayRequest{shown.sample, ""});
      shown.result = &replay.result;
    } catch (const std::exception& e) {
      if (warning != nullptr)
        *warning = "sample " + std::to_string(shown.sample) + " not replayed (" + e.what() +
                   "): the page has no trajectory figure";
    }
  }
  return report_html(r, d, campaign_arg, shown, margin);
}

} // namespace bipedmc
