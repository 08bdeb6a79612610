// Google Benchmark for the core, one binary and one run: the CARE solver against SLICOT SB02MD
// (the reference Fortran solver, Schur method; linked into this benchmark only) on the
// quadrotor's 6 x 3 problem, on random stabilizable systems and on the ungraded CAREX examples
// (residuals side by side; example 20, n = 421, also timed), one classic and one modified SDRE
// step (and the clock reads that time a step in the loop) and one plant RK4 step.
// Run: build/bench/sdre_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (Release build). Targets (issue 12): 6x3 cold solve no slower than SB02MD; n = 100 at most
// 3 x SB02MD; classic step <= 3 us, modified <= 0.1 us, ratio >= 30. The large solves report
// their relative residual as the counter "residual".

#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "common/control/sdre.h"
#include "common/math/care.h"
#include "common/model/attitude_sdc.h"
#include "common/model/quadrotor.h"
#include "tests/unit/carex_examples.h"

// SLICOT SB02MD (Fortran 77): Riccati equation by the Schur vectors method. The trailing
// arguments are the lengths of the five CHARACTER*1 arguments (gfortran convention).
extern "C" void sb02md_(const char* dico, const char* hinv, const char* uplo, const char* scal,
                        const char* sort, const int* n, double* a, const int* lda, double* g,
                        const int* ldg, double* q, const int* ldq, double* rcond, double* wr,
                        double* wi, double* s, const int* lds, double* u, const int* ldu,
                        int* iwork, double* dwork, const int* ldwork, int* bwork, int* info,
                        std::size_t, std::size_t, std::size_t, std::size_t, std::size_t);

namespace {

using quad::model::State;

/// One SB02MD solve of A'X + XA - X B R^-1 B' X + Q = 0, including G = B R^-1 B' (formed by
/// Cholesky, as solveCare does). Workspace allocated by the caller once.
struct Sb02md {
  explicit Sb02md(int size)
      : n(size), a(size, size), g(size, size), x(size, size), s(2 * size, 2 * size),
        u(2 * size, 2 * size), wr(2 * size), wi(2 * size),
        iwork(2 * size), bwork(2 * size),
        dwork(static_cast<std::size_t>(std::max(2, 6 * size) * 8)) {}
  Eigen::MatrixXd solve(const Eigen::MatrixXd& a_in, const Eigen::MatrixXd& b,
                        const Eigen::MatrixXd& q, const Eigen::MatrixXd& r) {
    a = a_in;
    g = b * r.llt().solve(b.transpose());
    x = q;
    const int ld = n, ld2 = 2 * n, ldwork = static_cast<int>(dwork.size());
    double rcond = 0.0;
    info = 0;
    sb02md_("C", "D", "U", "G", "S", &n, a.data(), &ld, g.data(), &ld, x.data(), &ld, &rcond,
            wr.data(), wi.data(), s.data(), &ld2, u.data(), &ld2, iwork.data(), dwork.data(),
            &ldwork, bwork.data(), &info, 1, 1, 1, 1, 1);
    if (info != 0) std::fprintf(stderr, "SB02MD info = %d\n", info);
    return x;
  }
  int n;
  int info = 0;  ///< INFO of the last call (0: success)
  Eigen::MatrixXd a, g, x, s, u;
  Eigen::VectorXd wr, wi;
  std::vector<int> iwork, bwork;
  std::vector<double> dwork;
};

double relativeResidual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                        const Eigen::MatrixXd& q, const Eigen::MatrixXd& r,
                        const Eigen::MatrixXd& x) {
  const Eigen::MatrixXd lin = a.transpose() * x + x * a;
  const Eigen::MatrixXd quad = x * b * r.llt().solve(b.transpose()) * x;
  return (lin - quad + q).norm() / (q.norm() + lin.norm() + quad.norm());
}

/// The quadrotor's 6 x 3 problem at a mid-flight state; weights 0: Q = 100 I, R = I;
/// 1: Q = I, R = 100 I.
struct QuadProblem {
  Eigen::Matrix<double, 6, 6> a, q;
  Eigen::Matrix<double, 6, 3> b;
  Eigen::Matrix3d r;
};
QuadProblem quadProblem(int weights);

/// A random system: A, B with N(0, 1) entries (A has unstable modes; (A, B) is controllable
/// with probability one), m = n / 4 inputs, Q = C'C with C n/2 x n random, R = I.
struct RandomProblem {
  Eigen::MatrixXd a, b, q, r;
};
RandomProblem randomProblem(int n) {
  std::mt19937 rng(static_cast<unsigned>(n));
  std::normal_distribution<double> gauss;
  auto rnd = [&](Eigen::Index r, Eigen::Index c) {
    return Eigen::MatrixXd(Eigen::MatrixXd::NullaryExpr(r, c, [&] { return gauss(rng); }));
  };
  RandomProblem p;
  p.a = rnd(n, n);
  p.b = rnd(n, std::max(1, n / 4));
  const Eigen::MatrixXd c = rnd(std::max(1, n / 2), n);
  p.q = c.transpose() * c;
  p.r = Eigen::MatrixXd::Identity(p.b.cols(), p.b.cols());
  return p;
}

/// A mid-flight state of the paper's run (large rates) so that A2(x) is far from zero.
State midFlight() {
  State x = quad::model::paperInitialState();
  x(7) = -1.2;
  x(9) = -2.0;
  x(11) = -1.5;
  return x;
}

quad::control::SdreWeights weights() {
  quad::control::SdreWeights w;
  w.q *= 100.0;
  return w;
}

QuadProblem quadProblem(int weights) {
  const quad::model::QuadrotorParams p;
  const quad::model::AttitudeSdc sdc(p);
  QuadProblem prob;
  prob.a = sdc.a(quad::model::AttitudeSdc::attitude(midFlight()));
  prob.b = sdc.b();
  prob.q = (weights == 0 ? 100.0 : 1.0) * Eigen::Matrix<double, 6, 6>::Identity();
  prob.r = (weights == 0 ? 1.0 : 100.0) * Eigen::Matrix3d::Identity();
  return prob;
}

// Cold solves of the 6 x 3 problem, Arg = weights (0: Q = 100 I, R = I; 1: Q = I, R = 100 I).
void BM_CareSolve6x3(benchmark::State& state) {
  const QuadProblem pr = quadProblem(static_cast<int>(state.range(0)));
  const quad::math::CareSolver<6, 3> solver;
  for (auto _ : state) {
    auto r = solver.solve(pr.a, pr.b, pr.q, pr.r);
    benchmark::DoNotOptimize(r.x);
  }
}
BENCHMARK(BM_CareSolve6x3)->Arg(0)->Arg(1);

void BM_CareSolveDynamic6x3(benchmark::State& state) {
  const QuadProblem pr = quadProblem(static_cast<int>(state.range(0)));
  const Eigen::MatrixXd a = pr.a, b = pr.b, q = pr.q, r = pr.r;
  for (auto _ : state) {
    auto res = quad::math::solveCare(a, b, q, r);
    benchmark::DoNotOptimize(res.x);
  }
}
BENCHMARK(BM_CareSolveDynamic6x3)->Arg(0)->Arg(1);

void BM_Sb02md6x3(benchmark::State& state) {
  const QuadProblem pr = quadProblem(static_cast<int>(state.range(0)));
  const Eigen::MatrixXd a = pr.a, b = pr.b, q = pr.q, r = pr.r;
  Sb02md slicot(6);
  Eigen::MatrixXd x;
  for (auto _ : state) {
    x = slicot.solve(a, b, q, r);
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["residual"] = relativeResidual(a, b, q, r, x);
}
BENCHMARK(BM_Sb02md6x3)->Arg(0)->Arg(1);

// Random stabilizable systems, Arg = n.
void BM_CareSolveRandom(benchmark::State& state) {
  const RandomProblem pr = randomProblem(static_cast<int>(state.range(0)));
  Eigen::MatrixXd x;
  for (auto _ : state) {
    x = quad::math::solveCare(pr.a, pr.b, pr.q, pr.r).x;
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["residual"] = relativeResidual(pr.a, pr.b, pr.q, pr.r, x);
}
BENCHMARK(BM_CareSolveRandom)->Arg(20)->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CareSolveRandom)->Arg(200)->Arg(400)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_Sb02mdRandom(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const RandomProblem pr = randomProblem(n);
  Sb02md slicot(n);
  Eigen::MatrixXd x;
  for (auto _ : state) {
    x = slicot.solve(pr.a, pr.b, pr.q, pr.r);
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["residual"] = relativeResidual(pr.a, pr.b, pr.q, pr.r, x);
}
BENCHMARK(BM_Sb02mdRandom)->Arg(20)->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sb02mdRandom)->Arg(200)->Arg(400)->Iterations(1)->Unit(benchmark::kMillisecond);

// CAREX example 20 (n = 421, m = 211; SciPy marks it as a known failure, so it is ungraded):
// the time of one solve by each solver (this solver refuses it: the label says why) and the
// normalised residual of SB02MD's answer.
void BM_CarexExample20(benchmark::State& state) {
  const quad::math::carex::Example e = quad::math::carex::example(20);
  const bool slicot = state.range(0) == 1;
  Sb02md sb(static_cast<int>(e.a.rows()));
  Eigen::MatrixXd x;
  std::string refusal;
  for (auto _ : state) {
    if (slicot) {
      x = sb.solve(e.a, e.b, e.q, e.r);
    } else {
      try {
        x = quad::math::solveCare(e.a, e.b, e.q, e.r).x;
      } catch (const quad::math::RiccatiError& err) {
        refusal = quad::math::toString(err.kind());
      }
    }
    benchmark::DoNotOptimize(x.data());
  }
  if (!refusal.empty()) state.SetLabel("refused: " + refusal);
  if (x.size() > 0) state.counters["residual"] = quad::math::carex::normalisedResidual(e, x);
}
BENCHMARK(BM_CarexExample20)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

// The ungraded CAREX examples (SciPy's known failures 7, 12, 17, 19, 20), Arg = example: SciPy's
// normalised residual ||Res||_F / (||Q||_F + 2 ||A'X||_F + ||X S X||_F) of this solver's answer
// ("ours", absent when it refuses: the label names the cause) and of SB02MD's ("sb02md", with its
// INFO in the label when nonzero), side by side. One solve each; the time is of both together.
void BM_CarexUngraded(benchmark::State& state) {
  const int number = static_cast<int>(state.range(0));
  const quad::math::carex::Example e = quad::math::carex::example(number);
  Sb02md sb(static_cast<int>(e.a.rows()));
  std::string label;
  for (auto _ : state) {
    try {
      const auto ours = quad::math::solveCare(e.a, e.b, e.q, e.r);
      state.counters["ours"] = quad::math::carex::normalisedResidual(e, ours.x);
    } catch (const quad::math::RiccatiError& err) {
      label = std::string("ours refused: ") + quad::math::toString(err.kind());
    }
    const Eigen::MatrixXd x = sb.solve(e.a, e.b, e.q, e.r);
    if (sb.info != 0) label += (label.empty() ? "" : "; ") + std::string("SB02MD info ") +
                               std::to_string(sb.info);
    state.counters["sb02md"] = quad::math::carex::normalisedResidual(e, x);
  }
  if (!label.empty()) state.SetLabel(label);
}
BENCHMARK(BM_CarexUngraded)
    ->Arg(7)->Arg(12)->Arg(17)->Arg(19)->Arg(20)->Iterations(1)->Unit(benchmark::kMillisecond);

/// One step as it runs in a loop: the states come from a recorded closed-loop flight of the
/// same law (1 ms apart), so the classic warm start sees realistic changes. Each pass over the
/// recording starts with reset(), i.e. one cold solve per 2000 steps, as at the start of a run.
template <typename Controller>
void runSteps(benchmark::State& state, Controller& controller, bool timed = false) {
  const quad::model::Quadrotor plant(quad::model::QuadrotorParams{},
                                     quad::model::ActuatorModel::kIdeal);
  std::vector<State> flight;
  State x = midFlight();
  for (int k = 0; k < 2000; ++k) {
    flight.push_back(x);
    x = plant.step(x, plant.actuate(controller.compute(x).u), 1e-3);
  }
  controller.reset();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto out = timed ? controller.computeTimed(flight[k]) : controller.compute(flight[k]);
    benchmark::DoNotOptimize(out.u);
    if (++k == flight.size()) {
      k = 0;
      controller.reset();
    }
  }
}

void BM_ClassicSdreStep(benchmark::State& state) {
  quad::control::ClassicSdre c(quad::model::QuadrotorParams{}, weights(), {});
  runSteps(state, c);
}
BENCHMARK(BM_ClassicSdreStep);

void BM_ModifiedSdreStep(benchmark::State& state) {
  quad::control::ModifiedSdre c(quad::model::QuadrotorParams{}, weights(), {});
  runSteps(state, c);
}
BENCHMARK(BM_ModifiedSdreStep);

// The modified step as the control loop and the offline simulation call it: computeTimed(), i.e.
// plus the two steady-clock reads of ControlDiagnostics::solve_time_s.
void BM_ModifiedSdreStepTimed(benchmark::State& state) {
  quad::control::ModifiedSdre c(quad::model::QuadrotorParams{}, weights(), {});
  runSteps(state, c, /*timed=*/true);
}
BENCHMARK(BM_ModifiedSdreStepTimed);

void BM_PlantRk4Step(benchmark::State& state) {
  const quad::model::Quadrotor plant(quad::model::QuadrotorParams{},
                                     quad::model::ActuatorModel::kRotor);
  State x = midFlight();
  const auto act = plant.actuate(quad::model::Input(5.0, 0.1, -0.1, 0.01));
  for (auto _ : state) {
    x = plant.step(x, act, 1e-6);
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_PlantRk4Step);

}  // namespace

BENCHMARK_MAIN();
