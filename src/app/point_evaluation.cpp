#include "app/point_evaluation.hpp"

#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "exec/parallel_for_samples.hpp"
#include "sim/sensor.hpp"

namespace bipedmc {

std::vector<PointResult> evaluate_points(const CampaignStudy& study, long n,
                                         const std::function<Point(long)>& point, int threads,
                                         Progress* progress) {
  std::vector<PointResult> out(static_cast<size_t>(n));
  parallel_for_samples(n, LoopSchedule{threads, 1}, [&](long i) {
    const Point p = point(i);
    PointResult& r = out[static_cast<size_t>(i)];
    r.metrics = evaluate_sample(study, study.uncertainty, p.values, p.factors, r.message, nullptr,
                                SensingStream{study.campaign.seed, p.stream});
    if (progress) progress->tick(r.metrics.status != SimStatus::kOk);
  });
  return out;
}

} // namespace bipedmc
