// QP dump: a recorded run replays to the same solutions, and the format round-trips the data exactly.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>

#include "qp_checks.hpp"
#include "random_qp.hpp"
#include "solver/qp.hpp"
#include "solver/qp_recorder.hpp"

namespace ev4wd::qp {
namespace {

std::string temp_path(const char* name) {
  return ::testing::TempDir() + name;
}

TEST(QpRecorder, ReplayOfADumpedRunReproducesTheSolutions) {
  const std::string path = temp_path("ev4wd_qp_dump_replay.txt");
  std::remove(path.c_str());
  constexpr int kSteps = 40;
  constexpr Eigen::Index kN = 12;
  constexpr Eigen::Index kM = 30;
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p = testing::random_qp(rng, kN, kM);
  p.lb(0) = p.ub(0) = 0.25;  // an equality bound, and +-inf bounds are in the random data
  std::vector<Eigen::VectorXd> solutions;
  std::vector<Problem> problems;
  {
    QpRecorder recorder(path);
    ASSERT_TRUE(recorder.ok());
    Solver solver;
    ASSERT_EQ(solver.setup(kN, kM), Error::kOk);
    solver.set_recorder(&recorder);
    for (int step = 0; step < kSteps; ++step) {
      for (Eigen::Index k = 0; k < kN; ++k) p.f(k) += 0.3 * g(rng);
      const WarmStart warm = step % 3 == 0 ? WarmStart{} : solver.warm_start_from_last();
      ASSERT_EQ(solver.solve(p, warm), Error::kOk);
      solutions.push_back(solver.solution().x);
      problems.push_back(p);
    }
    EXPECT_EQ(recorder.records_written(), kSteps);
  }
  QpReader reader(path);
  ASSERT_TRUE(reader.ok()) << reader.error();
  QpRecord rec;
  int count = 0;
  while (reader.next(&rec)) {
    ASSERT_LT(count, kSteps);
    const auto uc = static_cast<std::size_t>(count);
    EXPECT_EQ(rec.problem.h, problems[uc].h);  // %.17g round-trips doubles exactly
    EXPECT_EQ(rec.problem.f, problems[uc].f);
    EXPECT_EQ(rec.problem.a, problems[uc].a);
    EXPECT_EQ(rec.problem.lb, problems[uc].lb);
    EXPECT_EQ(rec.problem.ub, problems[uc].ub);
    EXPECT_EQ(rec.problem.l, problems[uc].l);
    EXPECT_EQ(rec.problem.u, problems[uc].u);
    EXPECT_EQ(rec.solution.x, solutions[uc]);
    EXPECT_EQ(rec.has_warm_x, count % 3 != 0);
    Solver replay;
    ASSERT_EQ(replay.setup(rec.problem.h.rows(), rec.problem.a.rows()), Error::kOk);
    ASSERT_EQ(replay.solve(rec.problem, rec.warm_start()), Error::kOk);
    EXPECT_EQ(replay.info().status, rec.status);
    EXPECT_EQ(replay.info().iterations, rec.iterations);
    EXPECT_EQ(replay.solution().x, rec.solution.x);  // same data, same warm start: bit-identical
    EXPECT_EQ(replay.info().objective, rec.objective);
    ++count;
  }
  EXPECT_TRUE(reader.error().empty()) << reader.error();
  EXPECT_EQ(count, kSteps);
  std::remove(path.c_str());
}

TEST(QpRecorder, InfeasibleStatusIsRecorded) {
  const std::string path = temp_path("ev4wd_qp_dump_infeasible.txt");
  std::remove(path.c_str());
  Problem p = Problem::zeros(2, 1);
  p.a << 1.0, 1.0;
  p.l << 3.0;
  p.ub << 1.0, 1.0;
  {
    QpRecorder recorder(path);
    Solver solver;
    ASSERT_TRUE(testing::sets_up_and_solves(solver, p));
    ASSERT_TRUE(recorder.record(p, WarmStart{}, solver.solution(), solver.info()));
  }
  QpReader reader(path);
  QpRecord rec;
  ASSERT_TRUE(reader.next(&rec)) << reader.error();
  EXPECT_EQ(rec.status, Status::kInfeasible);
  EXPECT_EQ(rec.problem.u(0), kInf);
  EXPECT_EQ(rec.problem.lb(0), -kInf);
  EXPECT_FALSE(reader.next(&rec));
  EXPECT_TRUE(reader.error().empty());
  std::remove(path.c_str());
}

TEST(QpRecorder, MalformedFileIsReportedNotCrashed) {
  const std::string path = temp_path("ev4wd_qp_dump_bad.txt");
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("qp n 2 m 0\nH\n1 0 0 1\nf 1 oops\n", f);
  std::fclose(f);
  QpReader reader(path);
  QpRecord rec;
  EXPECT_FALSE(reader.next(&rec));
  EXPECT_FALSE(reader.error().empty());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace ev4wd::qp
