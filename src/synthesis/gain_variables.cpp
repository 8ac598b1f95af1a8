#include "synthesis/gain_variables.hpp"

#include <cmath>

#include "io/study_file.hpp"
#include "model/biped_params.hpp"

namespace bipedmc::synthesis {

namespace {

struct VectorSpec {
  GainVector vector;
  const char* name;
  const ScaleRange SynthesisConfig::*range;
  int size;
};

const VectorSpec kVectors[] = {
    {GainVector::kLambda, "Lambda", &SynthesisConfig::lambda_scale, kNumCoords},
    {GainVector::kSigma, "sigma", &SynthesisConfig::sigma_scale, kNumCoords},
    {GainVector::kEta, "eta", &SynthesisConfig::eta_scale, 5},
    {GainVector::kEpsilon, "epsilon", &SynthesisConfig::epsilon_scale, kNumCoords},
    {GainVector::kAlpha, "alpha", &SynthesisConfig::alpha_scale, kNumCoords},
    {GainVector::kAlphaSafety, "alpha_safety", &SynthesisConfig::alpha_safety_scale, 1},
    {GainVector::kKMin, "k_min", &SynthesisConfig::k_min_scale, 1},
};

/// The study's value of coordinate i of vector v, by reference.
double& gain(ControllerConfig& c, GainVector v, int i) {
  switch (v) {
  case GainVector::kLambda: return c.Lambda[i];
  case GainVector::kSigma: return c.sigma[i];
  case GainVector::kEta: return c.eta[i];
  case GainVector::kEpsilon: return c.epsilon[i];
  case GainVector::kAlpha: return c.alpha[i];
  case GainVector::kAlphaSafety: return c.alpha_safety;
  case GainVector::kKMin:
  case GainVector::kVelocityFilter: break; // not a controller gain: apply_variables
  }
  return c.k_min;
}

std::string coordinate_name(const VectorSpec& s, int i) {
  if (s.size == 1) return s.name;
  if (s.vector == GainVector::kEta) return std::string(s.name) + "_" + std::to_string(i + 1);
  return std::string(s.name) + "_" + kCoordNames[static_cast<size_t>(i)];
}

} // namespace

std::vector<GainVariable> gain_variables(const ControllerConfig& base, const SynthesisConfig& c) {
  std::vector<GainVariable> out;
  ControllerConfig b = base;
  for (const VectorSpec& s : kVectors) {
    const ScaleRange& r = c.*(s.range);
    if (!r.varied()) continue;
    for (int i = 0; i < s.size; ++i) {
      const double g = gain(b, s.vector, i);
      if (!(g > 0.0)) continue;
      out.push_back(GainVariable{s.vector, i, coordinate_name(s, i), g, std::log(r.lo), std::log(r.hi)});
    }
  }
  if (c.velocity_filter_lo > 0.0 && c.velocity_filter_lo < c.velocity_filter_hi)
    out.push_back(GainVariable{GainVector::kVelocityFilter, 0, "velocity_filter", c.velocity_filter_lo, 0.0,
                               std::log(c.velocity_filter_hi / c.velocity_filter_lo)});
  return out;
}

CampaignStudy apply_variables(const CampaignStudy& study, const std::vector<GainVariable>& vars,
                              const std::vector<double>& y) {
  CampaignStudy s = study;
  s.controller = apply_gains(study.controller, vars, y);
  for (size_t k = 0; k < vars.size(); ++k)
    if (vars[k].vector == GainVector::kVelocityFilter)
      s.implementation.velocity_filter = vars[k].base * std::exp(y[k]);
  return s;
}

ControllerConfig apply_gains(const ControllerConfig& base, const std::vector<GainVariable>& vars,
                             const std::vector<double>& y) {
  ControllerConfig c = base;
  for (size_t k = 0; k < vars.size(); ++k)
    if (vars[k].vector != GainVector::kVelocityFilter)
      gain(c, vars[k].vector, vars[k].index) = vars[k].base * std::exp(y[k]);
  return c;
}

double gain_change(const std::vector<double>& y) {
  double s = 0.0;
  for (double v : y)
    s += v * v;
  return s;
}

void validate_gain_variables(const CampaignStudy& study, const SynthesisConfig& c, const std::string& file) {
  const ControllerConfig& base = study.controller;
  const bool filter_varied = c.velocity_filter_lo != c.velocity_filter_hi;
  if (filter_varied && c.velocity_filter_lo <= 0.0)
    throw StudyError(file, "synthesis.velocity_filter",
                     "its lower end must be > 0 s (the filter is varied in log space), got 0");
  if (filter_varied && study.implementation.velocity != SensedVelocity::kDifference)
    throw StudyError(file, "synthesis.velocity_filter",
                     "filters the differenced velocity: needs implementation.velocity = \"difference\"");
  const auto fixed_at_one = [](const ScaleRange& r) { return r.lo == 1.0 && r.hi == 1.0; };
  if (base.alpha_from_epsilon && !fixed_at_one(c.alpha_scale))
    throw StudyError(file, "synthesis.alpha_scale",
                     "alpha comes from (21) (controller.alpha_from_epsilon = true): vary epsilon with "
                     "synthesis.epsilon_scale instead");
  if (!base.alpha_from_epsilon && !fixed_at_one(c.epsilon_scale))
    throw StudyError(
        file, "synthesis.epsilon_scale",
        "epsilon only sets alpha through (21), which needs controller.alpha_from_epsilon = true; "
        "vary alpha with synthesis.alpha_scale instead");
  if (!base.alpha_from_epsilon && !fixed_at_one(c.alpha_safety_scale))
    throw StudyError(file, "synthesis.alpha_safety_scale",
                     "alpha_safety applies to (21), which needs controller.alpha_from_epsilon = true");
  if (base.alpha_safety * c.alpha_safety_scale.lo <= 1.0)
    throw StudyError(
        file, "synthesis.alpha_safety_scale",
        "its lower end gives alpha_safety = " + std::to_string(base.alpha_safety * c.alpha_safety_scale.lo) +
            " <= 1; (21) needs alpha_safety > 1");
  if (base.k_min * c.k_min_scale.hi >= 2.0)
    throw StudyError(file, "synthesis.k_min_scale",
                     "its upper end gives k_min = " + std::to_string(base.k_min * c.k_min_scale.hi) +
                         " >= 2, outside (0, 2)");
  if (gain_variables(base, c).empty())
    throw StudyError(
        file, "synthesis",
        "no gain is varied: give at least one of lambda_scale, sigma_scale, eta_scale, epsilon_scale, "
        "alpha_scale, alpha_safety_scale, k_min_scale, velocity_filter as [lo, hi] with lo < hi");
}

} // namespace bipedmc::synthesis
