// Micro-benchmarks of the rigid-body dynamics: our RNEA, its analytic derivatives, forward dynamics
// and mass matrix (dynamics/rnea.h, dynamics/rnea_derivatives.h) against the KDL solvers on the
// same URDF (ChainIdSolver_RNE, ChainDynParam::JntToMass, ChainFdSolver_RNE), for each shipped
// robot (ur5e, pendulum, scara). Each iteration is one call on the next of 64 seeded random states
// (q in [-pi, pi], v in [-2, 2], a in [-5, 5]; u = tau(q, v, a) for forward dynamics), converted to
// KDL arrays beforehand so that no conversion is timed. Note that our Rnea also evaluates joint
// friction (f_v v + f_c tanh(v / eps)), which KDL does not model.
//
// clang-format off
//   cmake --build build -j2 --target dynamics_benchmark
//   ./build/experiments/benchmarks/dynamics_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// clang-format on
#include <benchmark/benchmark.h>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <random>
#include <string>
#include <type_traits>
#include <vector>
#if __has_include(<kdl/chainfdsolver_recursive_newton_euler.hpp>)
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#define ECOTRAJ_HAVE_KDL_FD 1
#endif

#include "ecotraj/dynamics/rnea.h"
#include "ecotraj/dynamics/rnea_batch.h"
#include "ecotraj/dynamics/rnea_derivatives.h"
#include "ecotraj/dynamics/robot_loader.h"

namespace ecotraj::dynamics {
namespace {

constexpr int kStates = 64;
constexpr unsigned kSeed = 20240611;

/// A loaded robot and kStates random states, as Eigen vectors (ours) and KDL arrays (KDL).
struct Setup {
  explicit Setup(const char* name) : robot(LoadRobot(name)) {
    const Model& model = robot.model;
    Data data(model);
    std::mt19937 rng(kSeed);
    auto uniform = [&](double bound) {
      std::uniform_real_distribution<double> dist(-bound, bound);
      Eigen::VectorXd x(model.nv());
      for (int i = 0; i < model.nv(); ++i) x(i) = dist(rng);
      return x;
    };
    for (int k = 0; k < kStates; ++k) {
      q.push_back(uniform(EIGEN_PI));
      v.push_back(uniform(2.0));
      a.push_back(uniform(5.0));
      u.push_back(Rnea(model, data, q[k], v[k], a[k]));
      kq.push_back(ToKdl(q[k]));
      kv.push_back(ToKdl(v[k]));
      ka.push_back(ToKdl(a[k]));
      ku.push_back(ToKdl(u[k]));
    }
  }

  static KDL::JntArray ToKdl(const Eigen::VectorXd& x) {
    KDL::JntArray out(x.size());
    out.data = x;
    return out;
  }

  int nv() const { return robot.model.nv(); }
  KDL::Vector Gravity() const {
    const Eigen::Vector3d& g = robot.model.gravity;
    return KDL::Vector(g.x(), g.y(), g.z());
  }
  KDL::Wrenches NoWrenches() const {
    return KDL::Wrenches(robot.kdl_chain->getNrOfSegments(), KDL::Wrench::Zero());
  }

  Robot robot;
  std::vector<Eigen::VectorXd> q, v, a, u;
  std::vector<KDL::JntArray> kq, kv, ka, ku;
};

/// Runs `call(k)` on state k = 0, 1, ..., kStates - 1, 0, ... Each call returns a KDL error code
/// (>= 0 on success) or a result to keep alive; a KDL failure on state 0 skips the benchmark.
template <typename Call>
void Loop(benchmark::State& state, const char* name, Call&& call) {
  state.SetLabel(name);
  if constexpr (std::is_same_v<decltype(call(0)), int>) {
    if (call(0) < 0) return state.SkipWithError("KDL solver returned an error");
  }
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(call(k));
    benchmark::ClobberMemory();
    k = (k + 1) % kStates;
  }
}

/// Times `call(setup, data, k)` (one of our dynamics functions on state k, returning a result to
/// keep alive) on the states of robot `name`; with `friction` false every actuator is the
/// default one (no friction: rigid-body torques only).
template <typename Call>
void LoopOurs(benchmark::State& state, const char* name, Call call, bool friction = true) {
  Setup s(name);
  if (!friction) {
    for (Actuator& act : s.robot.model.actuators) act = Actuator{};
  }
  Data data(s.robot.model);
  Loop(
      state, name, [&](int k) -> auto& { return call(s, data, k); });
}

constexpr auto kRnea = [](const Setup& s, Data& data, int k) -> auto& {
  return Rnea(s.robot.model, data, s.q[k], s.v[k], s.a[k]);
};

void BM_Rnea(benchmark::State& state, const char* name) { LoopOurs(state, name, kRnea); }

// The same computation as KDL's RNE: rigid-body torques only (friction switched off).
// RneaBatch over all kStates states in one call; time per state (items per second).
void BM_RneaBatch(benchmark::State& state, const char* name) {
  Setup s(name);
  const Model& model = s.robot.model;
  const int n = model.nv();
  Eigen::MatrixXd q(n, kStates), v(n, kStates), a(n, kStates), tau(n, kStates),
      friction(n, kStates);
  for (int k = 0; k < kStates; ++k) {
    q.col(k) = s.q[k];
    v.col(k) = s.v[k];
    a.col(k) = s.a[k];
  }
  const RneaBatch batch(model);
  Data data(model);
  state.SetLabel(std::string(name) + (batch.vectorized() ? "" : " (fallback)"));
  for (auto _ : state) {
    batch.Compute(kStates, q.data(), v.data(), a.data(), n, tau.data(), friction.data(), n, &data);
    benchmark::DoNotOptimize(tau.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kStates);
}

void BM_RneaRigidBody(benchmark::State& state, const char* name) {
  LoopOurs(state, name, kRnea, /*friction=*/false);
}

void BM_RneaDerivatives(benchmark::State& state, const char* name) {
  LoopOurs(
      state, name, [](const Setup& s, Data& data, int k) -> auto& {
        ComputeRneaDerivatives(s.robot.model, data, s.q[k], s.v[k], s.a[k]);
        return data.dtau_dq;
      });
}

void BM_ForwardDynamics(benchmark::State& state, const char* name) {
  LoopOurs(
      state, name, [](const Setup& s, Data& data, int k) -> auto& {
        return ForwardDynamics(s.robot.model, data, s.q[k], s.v[k], s.u[k]);
      });
}

void BM_MassMatrix(benchmark::State& state, const char* name) {
  LoopOurs(
      state, name, [](const Setup& s, Data& data, int k) -> auto& {
        return ComputeMassMatrix(s.robot.model, data, s.q[k]);
      });
}

/// Times Solver::CartToJnt(q, v, x, no external wrenches, out) on the states of robot `name`:
/// KDL's RNE with x = a, its forward dynamics with x = u.
template <typename Solver>
void LoopKdlCartToJnt(benchmark::State& state, const char* name,
                      const std::vector<KDL::JntArray> Setup::*x) {
  const Setup s(name);
  Solver solver(*s.robot.kdl_chain, s.Gravity());
  const KDL::Wrenches no_wrenches = s.NoWrenches();
  KDL::JntArray out(s.nv());
  const auto call = [&](int k) {
    return solver.CartToJnt(s.kq[k], s.kv[k], (s.*x)[k], no_wrenches, out);
  };
  Loop(state, name, call);
}

void BM_KdlRne(benchmark::State& state, const char* name) {
  LoopKdlCartToJnt<KDL::ChainIdSolver_RNE>(state, name, &Setup::ka);
}

void BM_KdlDynParamMass(benchmark::State& state, const char* name) {
  const Setup s(name);
  KDL::ChainDynParam solver(*s.robot.kdl_chain, s.Gravity());
  KDL::JntSpaceInertiaMatrix mass(s.nv());
  const auto call = [&](int k) { return solver.JntToMass(s.kq[k], mass); };
  Loop(state, name, call);
}

#ifdef ECOTRAJ_HAVE_KDL_FD
void BM_KdlForwardDynamics(benchmark::State& state, const char* name) {
  LoopKdlCartToJnt<KDL::ChainFdSolver_RNE>(state, name, &Setup::ku);
}
#endif

#define ECOTRAJ_BENCHMARK_ROBOTS(fn)           \
  BENCHMARK_CAPTURE(fn, ur5e, "ur5e");         \
  BENCHMARK_CAPTURE(fn, pendulum, "pendulum"); \
  BENCHMARK_CAPTURE(fn, scara, "scara")

ECOTRAJ_BENCHMARK_ROBOTS(BM_Rnea);
ECOTRAJ_BENCHMARK_ROBOTS(BM_RneaBatch);
ECOTRAJ_BENCHMARK_ROBOTS(BM_RneaRigidBody);
ECOTRAJ_BENCHMARK_ROBOTS(BM_RneaDerivatives);
ECOTRAJ_BENCHMARK_ROBOTS(BM_ForwardDynamics);
ECOTRAJ_BENCHMARK_ROBOTS(BM_MassMatrix);
ECOTRAJ_BENCHMARK_ROBOTS(BM_KdlRne);
ECOTRAJ_BENCHMARK_ROBOTS(BM_KdlDynParamMass);
#ifdef ECOTRAJ_HAVE_KDL_FD
ECOTRAJ_BENCHMARK_ROBOTS(BM_KdlForwardDynamics);
#endif

}  // namespace
}  // namespace ecotraj::dynamics

BENCHMARK_MAIN();
