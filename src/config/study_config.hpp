// A complete study: the aggregate of every module's configuration.  Each module owns its
// settings (control/controller_config.hpp, reference/reference_config.hpp,
// sim/integrator_config.hpp, uq/uncertainty_config.hpp, campaign/campaign_config.hpp,
// design/design_config.hpp, tune/tune_config.hpp) and describes them next to the struct
// (base/describe.hpp); this header only puts them together, as the sections of a study
// file.  Only config/, io/ and cli/ include it: the other modules take the part they use
// (sim/scenario.hpp, config/campaign_study.hpp).  Units are SI (m, kg, s, N, N m, rad).
#pragma once

#include "base/describe.hpp"
#include "config/campaign_study.hpp"
#include "design/design_config.hpp"
#include "margin/margin_config.hpp"
#include "synthesis/synthesis_config.hpp"
#include "tune/tune_config.hpp"

namespace bipedmc {

/// Everything needed to reproduce a run: the campaign study plus the settings of
/// `bipedmc design` and `bipedmc tune`.
struct StudyConfig : CampaignStudy {
  TuneConfig tune; ///< read by `bipedmc tune` only
  DesignConfig design;
  MarginConfig margin;       ///< read by `bipedmc margin` only
  SynthesisConfig synthesis; ///< read by `bipedmc synthesize` only
};

/// The sections of a study file, in the order of the file (source_path and source_text
/// describe the file, not the study: they are not settings).
template <class Archive> void describe(Archive& a, StudyConfig& s) {
  a.section("study", "the study's identity", [&](auto& t) {
    t.field("name", s.name, {"", "name of the study, stored in every output"});
    t.field("description", s.description, {"", "free text"});
  });
  a.section("robot", "nominal robot; Table 1 of the paper unless overridden",
            [&](auto& t) { describe(t, s.robot); });
  a.section("perturbation", "the one fixed parameter error of `bipedmc simulate`",
            [&](auto& t) { describe(t, s.perturbation); });
  a.section("controller", "gains of the sliding mode controller (14)-(18)",
            [&](auto& t) { describe(t, s.controller); });
  a.section("reference", "DSP reference p_d(t): one quintic per coordinate",
            [&](auto& t) { describe(t, s.reference); });
  a.section("initial", "initial state error of `bipedmc simulate`", [&](auto& t) { describe(t, s.initial); });
  a.section("integrator", "odeint stepper, tolerances, output grid",
            [&](auto& t) { describe(t, s.integrator); });
  a.section(
      "implementation",
      "the controller as it runs on a robot: sampled-data control, actuators, friction (all off: ideal; "
      "src/sim/implementation.md)",
      [&](auto& t) { describe(t, s.implementation); });
  a.section("uncertainty", "the uncertainty box a campaign samples",
            [&](auto& t) { describe(t, s.uncertainty); });
  a.section("implementation_uncertainty",
            "implementation factors a campaign samples beside the uncertainty box (src/campaign/README.md)",
            [&](auto& t) { describe(t, s.uncertainty.factors); });
  a.section("campaign", "Monte Carlo campaign settings", [&](auto& t) { describe(t, s.campaign); });
  a.section("requirements", "what every sample must meet and the yield required (src/requirements/README.md)",
            [&](auto& t) { describe(t, s.requirements); });
  a.section("compare", "equivalence margins of `bipedmc compare` (src/report/compare.hpp)",
            [&](auto& t) { describe(t, s.compare); });
  a.section("tune", "settings of `bipedmc tune` (src/tune/README.md)", [&](auto& t) { describe(t, s.tune); });
  a.section("design", "settings of `bipedmc design` (src/design/README.md)",
            [&](auto& t) { describe(t, s.design); });
  a.section("margin", "settings of `bipedmc margin` (src/margin/README.md)",
            [&](auto& t) { describe(t, s.margin); });
  a.section("synthesis", "settings of `bipedmc synthesize`, robust gain synthesis (src/synthesis/README.md)",
            [&](auto& t) { describe(t, s.synthesis); });
  a.check("integrator.dt_output <= reference.duration", [&s]() -> Problem {
    if (s.integrator.dt_output > s.reference.duration)
      return {"integrator.dt_output",
              "must be <= reference.duration = " + format_number(s.reference.duration) + ", got " +
                  format_number(s.integrator.dt_output)};
    return {};
  });
  a.check("switching = \"sign\" only with the fixed-step stepper or sampled-data control", [&s]() -> Problem {
    // The discontinuous sign(s) makes an error-controlled stepper shrink its step at every
    // crossing of s = 0 (about 10^6 steps per sample, then a failure): a trap, not a result.
    // Under sampled-data control the torque is constant between control instants: the
    // discontinuity is met only at the instants, where the integration restarts anyway.
    if (s.controller.switching == Switching::kSign && s.integrator.stepper != "rk4" &&
        !s.implementation.sampled())
      return {
          "controller.switching",
          "\"sign\" with the error-controlled stepper \"" + s.integrator.stepper +
              "\" chases the discontinuity at s = 0 (about 10^6 steps per sample): use integrator.stepper = "
              "\"rk4\" (fixed step dt_fixed), implementation.control_rate > 0 (sampled-data control) or "
              "switching = \"tanh\""};
    return {};
  });
  a.check("implementation.control_rate: one control period <= reference.duration", [&s]() -> Problem {
    const ImplementationConfig& c = s.implementation;
    if (c.sampled() && c.period() > s.reference.duration)
      return {"implementation.control_rate",
              "gives a control period 1 / " + format_number(c.control_rate) +
                  " s longer than reference.duration = " + format_number(s.reference.duration) + " s"};
    return {};
  });
  a.check("implementation: delay, actuator_lag, rate_limit need control_rate > 0", [&s]() -> Problem {
    const ImplementationConfig& c = s.implementation;
    if (c.sampled()) return {};
    const std::string why = "needs sampled-data control (implementation.control_rate > 0), got ";
    if (c.delay != 0.0) return {"implementation.delay", why + format_number(c.delay)};
    if (c.actuator_lag != 0.0) return {"implementation.actuator_lag", why + format_number(c.actuator_lag)};
    if (c.rate_limit != 0.0) return {"implementation.rate_limit", why + format_number(c.rate_limit)};
    return {};
  });
  a.check("implementation_uncertainty: ranges that vary something the study has", [&s]() -> Problem {
    return implementation_factor_problem(s.uncertainty.factors, s.implementation, s.reference.duration);
  });
  a.check("output rows <= integrator.max_output_rows", [&s]() -> Problem {
    const double rows = output_row_count(s.reference.duration, s.integrator);
    if (rows > static_cast<double>(s.integrator.max_output_rows))
      return {"integrator.dt_output",
              "gives " + format_number(rows) + " output rows over reference.duration = " +
                  format_number(s.reference.duration) + " s, more than integrator.max_output_rows = " +
                  std::to_string(s.integrator.max_output_rows)};
    return {};
  });
}

} // namespace bipedmc
