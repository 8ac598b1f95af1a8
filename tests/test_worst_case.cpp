// The worst case of the box: the structured corners (exact vertices, always evaluated, in the
// stored search), and the NLopt global-then-local optimiser on test functions with a known
// maximum.
#include <cmath>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" // helpers of the other campaign tests
#include "campaign_test_util.hpp"
#pragma GCC diagnostic pop

#include "campaign/campaign_data.hpp"
#include "campaign/sample_evaluation.hpp"
#include "campaign/worst_case_phase.hpp"
#include "campaign/worst_case_search.hpp"

namespace bipedmc {
namespace {

TEST(StructuredCorners, AreTheVerticesOfTheBoxByGroup) {
  UncertaintyConfig box;
  box.side = BoundSide::kSymmetric;
  box.bound.m = Vec5::Constant(0.4);
  box.bound.I = Vec5::Constant(0.3);
  box.bound.l = Vec5::Constant(0.1);
  box.bound.d = Vec5::Zero(); // inactive: stays +0
  const auto upper = structured_corner(box, 15), lower = structured_corner(box, 0);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(upper[static_cast<size_t>(k)], 0.4);
    EXPECT_EQ(lower[static_cast<size_t>(k)], -0.4);
    EXPECT_EQ(upper[static_cast<size_t>(5 + k)], 0.3);
    EXPECT_EQ(lower[static_cast<size_t>(10 + k)], -0.1);
    EXPECT_EQ(upper[static_cast<size_t>(15 + k)], 0.0);
    EXPECT_FALSE(std::signbit(lower[static_cast<size_t>(15 + k)]));
  }
  for (int c = kNumSampledParams; c < kNumSampled; ++c)
    EXPECT_EQ(upper[static_cast<size_t>(c)], 0.0);
  // Corner 0b0101: m and l up, I and d down.
  const auto mixed = structured_corner(box, 5);
  EXPECT_EQ(mixed[0], 0.4);
  EXPECT_EQ(mixed[5], -0.3);
  EXPECT_EQ(mixed[10], 0.1);
  EXPECT_EQ(corner_label(5), "m+ I- l+ d-");
  box.side = BoundSide::kOneSided; // the paper's phi_hat = (1 + E) phi: lower bound 0
  EXPECT_EQ(structured_corner(box, 0)[0], 0.0);
  EXPECT_EQ(structured_corner(box, 15)[5], 0.3);
}

TEST(NloptMaximise, FindsTheKnownMaximumInsideTheBox) {
  // A concave quadratic in 20 dimensions with its maximum 3 at a, strictly inside the box
  // [-0.4, 0.4]^20, from a start on a vertex.
  const int n = 20;
  std::vector<double> a(n), lo(n, -0.4), hi(n, 0.4), x0(n, 0.4);
  for (int k = 0; k < n; ++k)
    a[static_cast<size_t>(k)] = 0.3 * std::sin(1.0 + k);
  const auto f = [&](const std::vector<double>& x) {
    double s = 0.0;
    for (int k = 0; k < n; ++k)
      s += (1.0 + 0.1 * k) * (x[static_cast<size_t>(k)] - a[static_cast<size_t>(k)]) *
           (x[static_cast<size_t>(k)] - a[static_cast<size_t>(k)]);
    return 3.0 - s;
  };
  double best = -std::numeric_limits<double>::infinity();
  int evaluations = 0;
  const std::vector<double> x = nlopt_maximise(f, lo, hi, x0, 400, best, evaluations);
  EXPECT_LE(evaluations, 400);
  EXPECT_NEAR(best, 3.0, 1e-6);
  for (int k = 0; k < n; ++k)
    EXPECT_NEAR(x[static_cast<size_t>(k)], a[static_cast<size_t>(k)], 1e-3) << k;
  EXPECT_EQ(f(x), best);
}

TEST(NloptMaximise, TheGlobalPhaseFindsTheHigherOfTwoPeaks) {
  // Two bumps in 2 dimensions: a local one at the start (height 1) and the global one
  // (height 2) far from it; a local method from the start alone stays on the first.
  const auto bump = [](double x, double y, double cx, double cy) {
    return std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / 0.02);
  };
  const auto f = [&](const std::vector<double>& x) {
    return bump(x[0], x[1], -0.3, -0.3) + 2.0 * bump(x[0], x[1], 0.25, 0.3);
  };
  double best = f({-0.3, -0.3});
  int evaluations = 0;
  const std::vector<double> x =
      nlopt_maximise(f, {-0.4, -0.4}, {0.4, 0.4}, {-0.3, -0.3}, 200, best, evaluations);
  EXPECT_NEAR(best, 2.0, 1e-4);
  EXPECT_NEAR(x[0], 0.25, 1e-2);
  EXPECT_NEAR(x[1], 0.3, 1e-2);
  // The budget is a hard limit, and the incumbent is kept when nothing beats it.
  double start = 5.0;
  const std::vector<double> kept =
      nlopt_maximise(f, {-0.4, -0.4}, {0.4, 0.4}, {0.1, 0.1}, 30, start, evaluations);
  EXPECT_EQ(evaluations, 30);
  EXPECT_EQ(start, 5.0);
  EXPECT_EQ(kept, (std::vector<double>{0.1, 0.1}));
}

TEST(NloptMaximise, WithoutTheGlobalPhaseTheLocalSearchStaysOnThePeakOfItsStart) {
  // The two bumps above: BOBYQA alone from the lower peak climbs it and never sees the other
  // (the other starts of an objective); the first call is the start itself, where DIRECT-L's
  // first is the centre of the box.
  const auto bump = [](double x, double y, double cx, double cy) {
    return std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / 0.02);
  };
  std::vector<std::vector<double>> calls;
  const auto f = [&](const std::vector<double>& x) {
    calls.push_back(x);
    return bump(x[0], x[1], -0.3, -0.3) + 2.0 * bump(x[0], x[1], 0.25, 0.3);
  };
  const std::vector<double> start = {-0.25, -0.28};
  double best = -std::numeric_limits<double>::infinity();
  int evaluations = 0;
  const std::vector<double> local = nlopt_maximise(
      f, {-0.4, -0.4}, {0.4, 0.4}, start, 200, best, evaluations, [] { return false; }, false);
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.front(), start);
  EXPECT_NEAR(best, 1.0, 1e-6);
  EXPECT_NEAR(local[0], -0.3, 1e-3);
  EXPECT_NEAR(local[1], -0.3, 1e-3);
  calls.clear();
  best = -std::numeric_limits<double>::infinity();
  nlopt_maximise(f, {-0.4, -0.4}, {0.4, 0.4}, start, 200, best, evaluations);
  EXPECT_EQ(calls.front(), (std::vector<double>{0.0, 0.0}));
  EXPECT_NEAR(best, 2.0, 1e-4);
}

class WorstCaseCorners : public CampaignTest {};

TEST_F(WorstCaseCorners, ACornerThatIsTheKnownWorstIsInTheStoredWorstCase) {
  // Only the torso mass is uncertain, m3 in [0, 0.4] overestimated: the peak torque grows with
  // it, so the upper vertex is the worst point of the box (checked here against the samples).
  std::string text = paper_text();
  text = with_key(text, "uncertainty", "m", "[0, 0, 0.4, 0, 0]");
  text = with_key(text, "uncertainty", "I", "0");
  text = with_key(text, "uncertainty", "l", "0");
  text = with_key(text, "uncertainty", "d", "0");
  text = with_key(text, "campaign", "worst_case_starts", "0"); // corners only, no search runs
  const std::string out = path("torso.h5");
  const Outcome o =
      run({"campaign", study_file("torso_mass", text), "--samples", "6", "--quiet", "--out", out});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  const CampaignData d = load_campaign(out);
  ASSERT_TRUE(d.worst_case.has_value());
  const WorstCaseSearch& s = *d.worst_case;
  ASSERT_EQ(s.corners.size(), 16u);
  // Corner 15 (all up) has m3 = 0.4 and is simulated exactly as a sample with those values.
  EXPECT_EQ(s.corners[15].point[2], 0.4);
  std::string message;
  const SampleMetrics direct = evaluate_sample(d.study, s.corners[15].point, message);
  const WorstCaseObjective* peak = nullptr;
  for (const WorstCaseObjective& obj : s.objectives)
    if (obj.name == "peak_tau") peak = &obj;
  ASSERT_NE(peak, nullptr);
  double direct_peak = 0.0;
  for (int j = 0; j < kNumActuators; ++j)
    direct_peak = std::max(direct_peak, direct.at(kPeakTau, j));
  EXPECT_EQ(peak->corner_max, direct_peak);
  EXPECT_GE(peak->corner_max, peak->sampled_max) << "the vertex is the worst point of this box";
  EXPECT_EQ(peak->searched_max, peak->corner_max);
  EXPECT_EQ(s.corners[peak->corner_best].point[2], 0.4);
}

TEST_F(WorstCaseCorners, EachObjectiveStartsFromItsBestSamplesAndCornersRankedTogether) {
  // The search streams the samples and keeps each objective's best few; the starts must be
  // those of ranking every complete sample and corner at once (largest first, samples before
  // corners and each in index order for ties), recomputed here from the whole file.
  std::string text = paper_text();
  // 20 starts: more than the 16 corners, so that samples are among them.
  text = with_key(text, "campaign", "worst_case_starts", "20");
  text = with_key(text, "campaign", "worst_case_evaluations", "1");
  const std::string out = path("starts.h5");
  const Outcome o = run({"campaign", study_file("starts", text), "--samples", "30", "--quiet", "--out", out});
  ASSERT_EQ(o.exit_code, 0) << o.all();
  const CampaignData d = load_campaign(out);
  ASSERT_TRUE(d.worst_case.has_value());
  const WorstCaseSearch& s = *d.worst_case;
  ASSERT_EQ(s.starts, 20);
  const std::vector<SearchObjectiveInfo> objectives = search_objectives(d.study);
  ASSERT_EQ(s.objectives.size(), objectives.size());
  bool a_sample_start = false, a_later_start = false;
  for (size_t k = 0; k < objectives.size(); ++k) {
    SCOPED_TRACE(objectives[k].name);
    struct Ranked {
      double value;
      long sample;
      int corner;
    };
    std::vector<Ranked> all;
    double sampled_max = std::numeric_limits<double>::quiet_NaN();
    ASSERT_TRUE(d.failed_rows.empty()) << "the ranking below is that of samples that ended ok";
    for (long i : d.ok_rows) {
      const double v = objectives[k].f(d.sample_metrics(i));
      if (!std::isfinite(v)) continue;
      all.push_back({v, i, -1});
      sampled_max = std::isnan(sampled_max) ? v : std::max(sampled_max, v);
    }
    for (int c = 0; c < static_cast<int>(s.corners.size()); ++c) {
      const double v = objectives[k].f(s.corners[static_cast<size_t>(c)].metrics);
      if (std::isfinite(v)) all.push_back({v, -1, c});
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const Ranked& a, const Ranked& b) { return a.value > b.value; });
    const WorstCaseObjective& obj = s.objectives[k];
    EXPECT_EQ(obj.sampled_max, sampled_max);
    ASSERT_EQ(obj.runs.size(), std::min<size_t>(20, all.size()));
    for (size_t q = 0; q < obj.runs.size(); ++q) {
      EXPECT_EQ(obj.runs[q].start_sample, all[q].sample) << "start " << q;
      EXPECT_EQ(obj.runs[q].start_corner, all[q].corner) << "start " << q;
      EXPECT_EQ(obj.runs[q].start_value, all[q].value) << "start " << q;
      a_sample_start = a_sample_start || all[q].sample >= 0;
      a_later_start = a_later_start || all[q].sample > 0;
    }
  }
  EXPECT_TRUE(a_sample_start && a_later_start) << "no sample among the starts: the ranking was not tested";
}

} // namespace
} // namespace bipedmc
