// parse_canonical_run_text and canonical_run_params: the canonical text of a run reads back as
// the same run, bit for bit; any other text (a changed value, a missing, extra or reordered
// line, a value not in its canonical spelling, a wrong hash) is refused naming what is wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <utility>

#include "study/sha256.hpp"
#include "study/study_runs.hpp"

namespace granular {
namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

void expect_same(const RunParams& a, const RunParams& b) {
  EXPECT_EQ(a.shape_case, b.shape_case);
  EXPECT_TRUE(same_bits(a.size_span, b.size_span));
  EXPECT_TRUE(same_bits(a.lambda_min, b.lambda_min));
  EXPECT_TRUE(same_bits(a.lambda_max, b.lambda_max));
  ASSERT_EQ(a.custom_lambda.size(), b.custom_lambda.size());
  for (std::size_t i = 0; i < a.custom_lambda.size(); ++i) {
    EXPECT_TRUE(same_bits(a.custom_lambda[i].first, b.custom_lambda[i].first));
    EXPECT_TRUE(same_bits(a.custom_lambda[i].second, b.custom_lambda[i].second));
  }
  ASSERT_EQ(a.psd.size(), b.psd.size());
  for (std::size_t i = 0; i < a.psd.size(); ++i) {
    EXPECT_TRUE(same_bits(a.psd[i].first, b.psd[i].first));
    EXPECT_TRUE(same_bits(a.psd[i].second, b.psd[i].second));
  }
  EXPECT_EQ(a.particles, b.particles);
  EXPECT_EQ(a.seed, b.seed);
  for (auto m : {&RunParams::friction, &RunParams::wall_friction, &RunParams::inertial_number,
                 &RunParams::pressure, &RunParams::target_strain, &RunParams::time_step,
                 &RunParams::tolerance, &RunParams::theta, &RunParams::output_every_strain,
                 &RunParams::checkpoint_every_strain})
    EXPECT_TRUE(same_bits(a.*m, b.*m));
  EXPECT_EQ(a.max_iterations, b.max_iterations);
  EXPECT_EQ(a.solver_method, b.solver_method);
}

TEST(CanonicalText, RandomRunsReadBackBitForBit) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    RunParams p;
    p.shape_case = k % 3 == 0 ? ShapeCase::A : k % 3 == 1 ? ShapeCase::B : ShapeCase::Custom;
    p.size_span = 0.95 * u(rng);
    p.lambda_min = 1.0 + u(rng);
    p.lambda_max = p.lambda_min + 8.0 * u(rng);
    if (p.shape_case == ShapeCase::Custom)
      for (int i = 0; i < k % 5 + 1; ++i)
        p.custom_lambda.emplace_back(u(rng), 1.0 + 9.0 * u(rng));
    if (k % 4 == 1)
      for (int i = 0; i < k % 6 + 2; ++i)
        p.psd.emplace_back(u(rng), u(rng));
    p.particles = 1 + int(rng() % 100000);
    p.seed = rng();
    p.friction = u(rng);
    p.wall_friction = u(rng);
    p.inertial_number = std::pow(10.0, -4.0 * u(rng));
    p.pressure = 1e3 * u(rng);
    p.target_strain = 10.0 * u(rng);
    p.time_step = 1e-2 * u(rng);
    p.tolerance = 1e-6 + u(rng);
    p.max_iterations = 1 + int(rng() % 100000);
    p.theta = 0.5 + 0.5 * u(rng);
    p.solver_method = k % 2 == 0 ? ContactSolver::Nlgs : ContactSolver::Anderson;
    p.output_every_strain = u(rng);
    p.checkpoint_every_strain = u(rng);
    const std::string text = canonical_run_text(p);
    const RunParams back = parse_canonical_run_text(text);
    expect_same(back, p);
    EXPECT_EQ(canonical_run_text(back), text);
    expect_same(canonical_run_params(text, canonical_run_hash(p)), p);
  }
}

TEST(CanonicalText, SpecialValuesReadBack) {
  RunParams p;
  p.friction = std::numeric_limits<double>::infinity();
  p.pressure = -std::numeric_limits<double>::infinity();
  p.theta = std::numeric_limits<double>::quiet_NaN();
  p.size_span = -0.0;  // written as 0
  p.seed = std::numeric_limits<std::uint64_t>::max();
  const RunParams back = parse_canonical_run_text(canonical_run_text(p));
  EXPECT_EQ(back.friction, p.friction);
  EXPECT_EQ(back.pressure, p.pressure);
  EXPECT_TRUE(std::isnan(back.theta));
  EXPECT_TRUE(same_bits(back.size_span, 0.0));
  EXPECT_EQ(back.seed, p.seed);
}

std::string refusal(const std::string& text) {
  try {
    parse_canonical_run_text(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(CanonicalText, OtherTextsAreRefusedNamingTheFault) {
  RunParams p;
  p.custom_lambda = {{0.0, 1.0}, {1.0, 3.0}};
  const std::string t = canonical_run_text(p);
  EXPECT_NE(refusal(replaced(t, "granular-run/2", "granular-run/1")).find("format line"),
            std::string::npos);
  EXPECT_NE(refusal(replaced(t, "shape_case=A", "shape_case=C")).find("shape_case \"C\""),
            std::string::npos);
  EXPECT_NE(refusal(replaced(t, "particles=1000\n", "")).find("expected particles="),
            std::string::npos);
  EXPECT_NE(refusal(replaced(t, "pressure=1\n", "pressure=1\npressure=1\n")).find("line 13"),
            std::string::npos);
  EXPECT_NE(refusal(replaced(t, "friction=0.4", "friction=x")).find("friction \"x\" is not a"),
            std::string::npos);
  EXPECT_NE(refusal(replaced(t, "seed=1", "seed=-1")).find("seed \"-1\""), std::string::npos);
  EXPECT_NE(refusal(replaced(t, "0:1,1:3", "0:1,1")).find("not u:lambda"), std::string::npos);
  EXPECT_NE(refusal(replaced(t, "0:1,1:3", "0:1,")).find("ends with a comma"), std::string::npos);
  // Numbers that read as the same value but are not the writer's spelling.
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"pressure=1", "pressure=1.0"},
                                 {"theta=0.5", "theta=0.50"},
                                 {"particles=1000", "particles=01000"},
                                 {"size_span=0", "size_span=-0"}})
    EXPECT_NE(refusal(replaced(t, from, to)).find("not in canonical form"), std::string::npos)
        << to;
  EXPECT_NE(refusal(t + "extra=1\n").find("text after the last field"), std::string::npos);
  EXPECT_NE(refusal(replaced(t, "solver_method=anderson", "solver_method=fast"))
                .find("solver_method \"fast\" is not nlgs or anderson"),
            std::string::npos);
  EXPECT_NE(refusal(t.substr(0, t.size() - 1)).find("without a newline"), std::string::npos);
  EXPECT_NE(refusal("").find("without a newline"), std::string::npos);
}

TEST(CanonicalText, ParamsOfALeaseCheckTheHash) {
  RunParams p;
  const std::string text = canonical_run_text(p);
  const std::string hash = sha256_hex(text);
  expect_same(canonical_run_params(text, hash), p);
  const std::string other = replaced(text, "seed=1", "seed=2");
  try {
    canonical_run_params(other, hash);
    FAIL() << "a text with another hash was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(sha256_hex(other)), std::string::npos) << what;
    EXPECT_NE(what.find(hash), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace granular
