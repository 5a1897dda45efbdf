// Paired differences of settings from the reference over seeds (bench/seed_ensemble.hpp),
// against numbers worked by hand, and the reading of accuracy_sweep's runs.csv.
#include "bench/seed_ensemble.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace granular::bench {
namespace {

SeedRun run(const std::string& scene, const std::string& setting, bool reference, double qp,
            double nu, double wall) {
  return SeedRun{scene, std::string(1, 'A'), setting, reference, qp, nu, wall, 0.0};
}

TEST(SeedEnsemble, PairedDifferencesByHand) {
  // Three samples whose reference q/p spread by 0.1: the pairing removes that spread.
  const std::vector<SeedRun> runs = {
      run("s1", "ref", true, 0.40, 0.800, 100), run("s1", "cheap", false, 0.41, 0.8010, 10),
      run("s2", "ref", true, 0.50, 0.810, 120), run("s2", "cheap", false, 0.51, 0.8105, 14),
      run("s3", "ref", true, 0.45, 0.805, 110), run("s3", "cheap", false, 0.463, 0.8065, 12),
      // A sample without its reference counts for nothing.
      run("s4", "cheap", false, 0.9, 0.7, 1)};
  const std::vector<PairedDifference> d = paired_differences(runs);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].setting, "cheap");
  EXPECT_EQ(d[0].samples, 3);
  // Differences 0.010, 0.010, 0.013: mean 0.011, sample sd sqrt(0.000006 / 2), SE sd / sqrt 3.
  EXPECT_NEAR(d[0].dqp, 0.011, 1e-12);
  EXPECT_NEAR(d[0].dqp_se, std::sqrt(0.000006 / 2.0) / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(d[0].dnu, 0.0010, 1e-12);  // 0.0010, 0.0005, 0.0015
  EXPECT_NEAR(d[0].wall_s, 12.0, 1e-12);
  EXPECT_NEAR(d[0].reference_wall_s, 110.0, 1e-12);
  EXPECT_FALSE(d[0].certified(0.01, 0.002));  // 0.011 is off by more than 0.01
  EXPECT_TRUE(d[0].certified(0.02, 0.004));
  EXPECT_FALSE(d[0].certified(0.02, 0.001));  // 0.0010 + 2 x 0.00029 above 0.001
}

TEST(SeedEnsemble, RunsThatEndedBeforeTheirWindowsEndAreLeftOutAndCounted) {
  // Full windows hold 300 rows (301 is as complete); a run health end leaves fewer.
  const auto with_rows = [](SeedRun r, int rows) {
    r.rows = rows;
    return r;
  };
  const std::vector<SeedRun> runs = {
      with_rows(run("s1", "ref", true, 0.40, 0.800, 100), 301),
      with_rows(run("s1", "cheap", false, 0.41, 0.801, 10), 300),
      with_rows(run("s2", "ref", true, 0.50, 0.810, 100), 300),
      with_rows(run("s2", "cheap", false, 0.51, 0.811, 10), 300),
      // s3: the reference flew apart at a third of the window: the sample is left out.
      with_rows(run("s3", "ref", true, 0.90, 0.600, 30), 85),
      with_rows(run("s3", "cheap", false, 0.45, 0.805, 10), 300),
      // s4: the setting's run ended early: counted, and the setting is not certified.
      with_rows(run("s4", "ref", true, 0.45, 0.805, 100), 300),
      with_rows(run("s4", "cheap", false, 0.95, 0.600, 3), 120)};
  const std::vector<PairedDifference> d = paired_differences(runs);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].samples, 2);
  EXPECT_EQ(d[0].reference_ended_early, 1);
  EXPECT_EQ(d[0].ended_early, 1);
  EXPECT_NEAR(d[0].dqp, 0.010, 1e-12);  // s1 and s2 alone
  EXPECT_NEAR(d[0].dnu, 0.001, 1e-12);
  EXPECT_FALSE(d[0].certified(1.0, 1.0));
  // Without s4's early end the same differences certify at these wide bounds.
  std::vector<SeedRun> kept(runs.begin(), runs.end() - 1);
  const std::vector<PairedDifference> e = paired_differences(kept);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].ended_early, 0);
  EXPECT_TRUE(e[0].certified(1.0, 1.0));
}

TEST(SeedEnsemble, OneSampleCertifiesNothingAndDuplicatesAreRefused) {
  const std::vector<PairedDifference> one = paired_differences(
      {run("s1", "ref", true, 0.4, 0.8, 100), run("s1", "cheap", false, 0.4, 0.8, 10)});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_FALSE(one[0].certified(1.0, 1.0));
  EXPECT_THROW(paired_differences(
                   {run("s1", "ref", true, 0.4, 0.8, 100), run("s1", "ref", true, 0.4, 0.8, 100)}),
               std::invalid_argument);
  EXPECT_THROW(paired_differences({run("s1", "cheap", false, 0.4, 0.8, 10),
                                   run("s1", "cheap", false, 0.4, 0.8, 10)}),
               std::invalid_argument);
}

TEST(SeedEnsemble, ReadsTheRunsOfTheSweep) {
  const auto file = std::filesystem::temp_directory_path() / "granular-seed-ensemble-runs.csv";
  {
    std::ofstream out(file);
    out << "scene,case,dt,tol,cap,reference,wall_s,steps,iterations_per_step,cap_fraction,"
           "pen_mean,pen_max,qp_mean,qp_std,qp_se,nu_mean,nu_std,nu_se,rows,method\n"
        << "N200-S0.5-I0.01-g0.6-w0.3-seed3,B,0.002,1e-05,10000,1,95.5,300,812.5,0,1e-4,2e-4,"
           "0.4321,0.02,0.01,0.8123,0.002,0.001,60,anderson\n"
        << "N200-S0.5-I0.01-g0.6-w0.3-seed3,B,0.004,0.001,10000,0,9.5,150,80,0,1e-4,2e-4,"
           "0.44,0.02,0.01,0.81,0.002,0.001,60\n";
  }
  const std::vector<SeedRun> runs = read_sweep_runs(file);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].shape_case, "B");
  EXPECT_TRUE(runs[0].reference);
  EXPECT_EQ(runs[0].setting, "anderson, dt 0.002, tol 1e-05, cap 10000");
  EXPECT_DOUBLE_EQ(runs[0].qp, 0.4321);
  EXPECT_DOUBLE_EQ(runs[0].nu, 0.8123);
  EXPECT_DOUBLE_EQ(runs[0].wall_s, 95.5);
  EXPECT_DOUBLE_EQ(runs[0].sweeps_per_step, 812.5);
  EXPECT_EQ(runs[0].rows, 60);
  EXPECT_EQ(runs[1].setting, "nlgs, dt 0.004, tol 0.001, cap 10000");  // before the method column
  {
    std::ofstream out(file, std::ios::app);
    out << "too,few,fields\n";
  }
  try {
    read_sweep_runs(file);
    FAIL() << "a short row was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":4: 3 fields"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace granular::bench
