// No heap allocation in the closed-loop right-hand side or the controller: the global
// operator new/delete of this executable are replaced by counting versions, and every
// evaluation the integrator makes (ClosedLoop::rhs) and its parts (controller, reduced
// dynamics, inverse kinematics, joint velocity, KKT solve) must leave the count unchanged.
//
// What is counted: every call of any global operator new / new[] (plain, aligned, nothrow)
// on the calling thread.  Raw std::malloc calls are not seen (Eigen's dynamic-size storage
// goes through std::malloc, not operator new); the code under test uses fixed-size Eigen
// types only.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "control/sliding_mode_controller.hpp"
#include "io/study_file.hpp"
#include "model/constrained_dynamics.hpp"
#include "model/kinematics.hpp"
#include "sim/biped_recorder.hpp"
#include "sim/closed_loop.hpp"
#include "sim/integrate_on_grid.hpp"
#include "sim/simulate.hpp"

// ---------------------------------------------------------------------------------------
// Counting global allocation functions (all replaceable C++17 overloads).
namespace {

// Constant-initialised, so reading it from operator new never needs a TLS guard.
thread_local std::uint64_t t_allocations = 0;

void* counted_malloc(std::size_t size) noexcept {
  ++t_allocations;
  return std::malloc(size == 0 ? 1 : size);
}

void* counted_aligned_alloc(std::size_t size, std::align_val_t al) noexcept {
  ++t_allocations;
  auto alignment = static_cast<std::size_t>(al);
  if (alignment < sizeof(void*)) alignment = sizeof(void*);
  // std::aligned_alloc wants the size to be a multiple of the alignment.
  const std::size_t rounded = ((size == 0 ? 1 : size) + alignment - 1) / alignment * alignment;
  return std::aligned_alloc(alignment, rounded);
}

/// The throwing forms: retry through the new-handler, then throw std::bad_alloc.
template <class Alloc> void* allocate_or_throw(Alloc alloc) {
  for (;;) {
    if (void* p = alloc()) return p;
    std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

} // namespace

void* operator new(std::size_t size) {
  return allocate_or_throw([size] { return counted_malloc(size); });
}
void* operator new[](std::size_t size) {
  return allocate_or_throw([size] { return counted_malloc(size); });
}
void* operator new(std::size_t size, std::align_val_t al) {
  return allocate_or_throw([size, al] { return counted_aligned_alloc(size, al); });
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return allocate_or_throw([size, al] { return counted_aligned_alloc(size, al); });
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return operator new(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return operator new[](size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return operator new(size, al);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  try {
    return operator new[](size, al);
  } catch (...) {
    return nullptr;
  }
}

void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}

// ---------------------------------------------------------------------------------------
namespace bipedmc {
namespace {

std::uint64_t allocations() {
  return t_allocations;
}

/// Keeps the optimiser from proving a value (or an allocation) unused.
template <class T> void keep(const T& value) {
  asm volatile("" : : "r"(&value) : "memory");
}

/// Counts allocations over `n` calls of `f(k)`, k = 0..n-1.  Nothing in here allocates
/// itself: the result is plain integers, checked by the caller outside the counted region.
struct AllocationCount {
  std::uint64_t total = 0;
  int calls_allocating = 0;
  int first_allocating = -1; ///< index of the first call that allocated, -1 if none
};
template <class F> AllocationCount count_allocations(int n, F&& f) {
  AllocationCount c;
  for (int k = 0; k < n; ++k) {
    const std::uint64_t before = allocations();
    f(k);
    const std::uint64_t delta = allocations() - before;
    if (delta != 0) {
      c.total += delta;
      ++c.calls_allocating;
      if (c.first_allocating < 0) c.first_allocating = k;
    }
  }
  return c;
}

#define EXPECT_NO_ALLOCATION(count, n, what)                                                                 \
  EXPECT_EQ((count).total, 0u) << what << ": " << (count).total << " allocation(s) in "                      \
                               << (count).calls_allocating << " of " << (n)                                  \
                               << " evaluations, first at evaluation " << (count).first_allocating

TEST(AllocationCounter, CountsEveryForm) {
  struct alignas(64) OverAligned {
    double x[8];
  };
  std::uint64_t before = allocations();
  {
    std::vector<double> v(100, 1.0);
    keep(v.data());
  }
  EXPECT_GE(allocations() - before, 1u) << "std::vector";

  before = allocations();
  {
    std::string s(200, 'x'); // beyond any small-string buffer
    keep(s.data());
  }
  EXPECT_GE(allocations() - before, 1u) << "std::string";

  before = allocations();
  auto* a = new OverAligned;
  keep(a);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % 64, 0u);
  delete a;
  auto* b = new OverAligned[3];
  keep(b);
  delete[] b;
  auto* c = new (std::nothrow) double[7];
  keep(c);
  delete[] c;
  auto* d = new (std::nothrow) OverAligned;
  keep(d);
  delete d;
  EXPECT_EQ(allocations() - before, 4u) << "aligned / array / nothrow forms";

  // Library code (here: reading a study file) goes through the same replaced operator new.
  before = allocations();
  const StudyConfig study = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/nominal.toml");
  keep(study);
  EXPECT_GE(allocations() - before, 1u) << "load_study";

  // And the helper used below sees an allocation inside a loop body.
  const AllocationCount count = count_allocations(10, [](int k) {
    if (k == 3) {
      std::vector<int> v(k + 1);
      keep(v.data());
    }
  });
  EXPECT_EQ(count.total, 1u);
  EXPECT_EQ(count.calls_allocating, 1);
  EXPECT_EQ(count.first_allocating, 3);
}

// ---------------------------------------------------------------------------------------
class NoAllocation : public ::testing::TestWithParam<const char*> {
protected:
  static constexpr int kEvaluations = 1000;

  void SetUp() override {
    // "<study>" or "<study>_<distribution>": the null-space torque distributions too.
    const std::string param = GetParam();
    const auto split = param.find('_');
    study_ = load_study(std::string(BIPEDMC_SOURCE_DIR) + "/studies/" + param.substr(0, split) + ".toml");
    if (split != std::string::npos) {
      const std::string d = param.substr(split + 1);
      study_.controller.distribution =
          d == "friction" ? TorqueDistribution::kFrictionOptimal : TorqueDistribution::kMinActuatorTorque;
    }
    setup_ = std::make_unique<SimulationSetup>(
        make_setup(study_, study_.perturbation.mode, study_.perturbation.errors));
    controller_ = std::make_unique<SlidingModeController>(setup_->estimate, setup_->controller);
    loop_ = std::make_unique<ClosedLoop>(setup_->plant, *controller_, setup_->reference);
    workspace_ = std::make_unique<LoopWorkspace>();

    // States along the reference over the whole DSP, with a small integral of e and a small
    // offset so that the controller's switching term is active.  Built outside any counted region.
    const double duration = setup_->reference.duration();
    for (int k = 0; k < kEvaluations; ++k) {
      const double t = duration * k / (kEvaluations - 1);
      const ReferencePoint ref = setup_->reference.at(t);
      const double w = 1e-4 * std::sin(0.37 * k);
      State x;
      for (int i = 0; i < kNumCoords; ++i) {
        x[kStateP + i] = ref.p[i] + w;
        x[kStatePdot + i] = ref.p_dot[i] - 10.0 * w;
        x[kStateEint + i] = 0.1 * w;
      }
      times_.push_back(t);
      states_.push_back(x);

      ControllerInput in;
      in.p = Eigen::Map<const Vec3>(x.data() + kStateP);
      in.p_dot = Eigen::Map<const Vec3>(x.data() + kStatePdot);
      in.e_int = Eigen::Map<const Vec3>(x.data() + kStateEint);
      in.ref = ref;
      const InverseKinematics ik = inverse_kinematics(setup_->plant.params, in.p);
      ASSERT_EQ(ik.status, KinematicStatus::kOk) << "t = " << t;
      in.theta = ik.theta;
      in.theta_dot = joint_velocity(task_jacobian(setup_->plant.params, in.theta),
                                    constraint_jacobian(setup_->plant.params, in.theta), in.p_dot);
      inputs_.push_back(in);
      torques_.push_back(Vec5::Constant(std::cos(0.11 * k)));
    }
  }

  StudyConfig study_;
  std::unique_ptr<SimulationSetup> setup_;
  std::unique_ptr<SlidingModeController> controller_;
  std::unique_ptr<ClosedLoop> loop_;
  std::unique_ptr<LoopWorkspace> workspace_;
  std::vector<double> times_;
  std::vector<State> states_;
  std::vector<ControllerInput, Eigen::aligned_allocator<ControllerInput>> inputs_;
  std::vector<Vec5, Eigen::aligned_allocator<Vec5>> torques_;
};

TEST_P(NoAllocation, ClosedLoopRhs) {
  State dxdt{};
  // One warm-up call: first-use initialisation (none expected) would otherwise be blamed on rhs.
  loop_->rhs(states_[0], dxdt, times_[0], *workspace_);
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    loop_->rhs(states_[k], dxdt, times_[k], *workspace_);
    keep(dxdt);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "ClosedLoop::rhs");
  for (double v : dxdt)
    EXPECT_TRUE(std::isfinite(v));
}

TEST_P(NoAllocation, ClosedLoopEvaluate) {
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    loop_->evaluate(states_[k], times_[k], *workspace_);
    keep(workspace_->snap);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "ClosedLoop::evaluate");
}

TEST_P(NoAllocation, SlidingModeControllerCompute) {
  ControllerWorkspace ws;
  ControllerOutput out;
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    controller_->compute(inputs_[k], ws, out);
    keep(out);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "SlidingModeController::compute");
  EXPECT_TRUE(out.T.allFinite());
}

TEST_P(NoAllocation, EvaluateReducedDynamics) {
  ReducedDynamics rd;
  for (const BipedModel* model : {&setup_->plant, &setup_->estimate}) {
    const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
      evaluate_reduced_dynamics(*model, inputs_[k].theta, inputs_[k].theta_dot, rd);
      keep(rd);
    });
    EXPECT_NO_ALLOCATION(count, kEvaluations, "evaluate_reduced_dynamics");
  }
  // The small helpers on top of it.
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    const Vec3 p_ddot = reduced_acceleration(rd, inputs_[k].p_dot, torques_[k]);
    const Vec2 lambda = constraint_force(rd, inputs_[k].p_dot, torques_[k]);
    const Vec5 theta_ddot = joint_acceleration(rd, inputs_[k].theta_dot, p_ddot);
    keep(lambda);
    keep(theta_ddot);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "reduced_acceleration / constraint_force / joint_acceleration");
}

TEST_P(NoAllocation, InverseKinematics) {
  const BipedParams& params = setup_->plant.params;
  int failures = 0;
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    const InverseKinematics ik = inverse_kinematics(params, inputs_[k].p);
    failures += ik.status != KinematicStatus::kOk;
    keep(ik);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "inverse_kinematics");
  EXPECT_EQ(failures, 0);
}

TEST_P(NoAllocation, JointVelocity) {
  const BipedParams& params = setup_->plant.params;
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    const Mat35 R = task_jacobian(params, inputs_[k].theta);
    const Mat25 J = constraint_jacobian(params, inputs_[k].theta);
    const Vec5 theta_dot = joint_velocity(R, J, inputs_[k].p_dot);
    keep(theta_dot);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "joint_velocity");
}

TEST_P(NoAllocation, SolveKkt) {
  const AllocationCount count = count_allocations(kEvaluations, [&](int k) {
    const KktSolution sol = solve_kkt(setup_->plant, inputs_[k].theta, inputs_[k].theta_dot, torques_[k]);
    keep(sol);
  });
  EXPECT_NO_ALLOCATION(count, kEvaluations, "solve_kkt");
}

TEST_P(NoAllocation, IntegrateOnGridWithBipedRecorder) {
  // The generic driver's loop with the closed loop as system and the recording into the
  // preallocated series as observer: allocation-free for the explicit steppers (Rosenbrock 4
  // works on heap-allocated ublas vectors and is left out).
  const ReferencePoint r0 = setup_->reference.at(0.0);
  State x0{};
  for (int i = 0; i < kNumCoords; ++i) {
    x0[kStateP + i] = r0.p[i] + 1e-4;
    x0[kStatePdot + i] = r0.p_dot[i];
  }
  const ode::Grid grid{51, study_.integrator.dt_output};
  const auto system = [&](const State& x, State& dxdt, double t) { loop_->rhs(x, dxdt, t, *workspace_); };
  for (ode::Stepper stepper :
       {ode::Stepper::kDopri5, ode::Stepper::kCashKarp, ode::Stepper::kFehlberg78, ode::Stepper::kRk4}) {
    const ode::StepperSettings settings{stepper, study_.integrator.abs_tol, study_.integrator.rel_tol,
                                        study_.integrator.dt_fixed, study_.integrator.max_steps};
    SimulationResult r;
    BipedRecorder recorder(*loop_, *workspace_, r, grid.n);
    ode::Stats stats;
    ode::integrate_on_grid(system, x0, settings, grid, recorder, stats); // warm-up
    const AllocationCount count = count_allocations(
        1, [&](int) { ode::integrate_on_grid(system, x0, settings, grid, recorder, stats); });
    EXPECT_NO_ALLOCATION(count, 1, "integrate_on_grid, stepper " << static_cast<int>(stepper));
    EXPECT_EQ(recorder.rows(), grid.n);
  }
}

INSTANTIATE_TEST_SUITE_P(Studies, NoAllocation,
                         ::testing::Values("nominal", "paper", "paper_friction", "paper_torque"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return std::string(info.param);
                         });

} // namespace
} // namespace bipedmc
