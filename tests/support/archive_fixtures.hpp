// Test support shared by tests/archive/: a temporary folder, hand-built frames
// and series rows with awkward values, and bit-for-bit comparisons. Header-only, GoogleTest.
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "archive/archive.hpp"

namespace granular::archive::testing {

inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A fresh folder under the system's temporary folder, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string name =
        info ? std::string(info->test_suite_name()) + "_" + info->name() : std::string("archive");
    dir_ = std::filesystem::temp_directory_path() /
           ("granular_" + name + "_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path operator/(const std::string& name) const { return dir_ / name; }
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

inline std::uint64_t bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}

// ::testing::AssertionResult so that a failure names the field and the grain or contact.
inline ::testing::AssertionResult same_frames(const Frame& a, const Frame& b) {
  auto fail = [](const std::string& what) { return ::testing::AssertionFailure() << what; };
  if (a.step != b.step) return fail("step");
  const std::pair<const char*, std::pair<double, double>> scalars[] = {
      {"time", {a.time, b.time}},
      {"strain", {a.strain, b.strain}},
      {"period_origin", {a.period_origin, b.period_origin}},
      {"period_length", {a.period_length, b.period_length}},
      {"bottom_level", {a.bottom_level, b.bottom_level}},
      {"top_level", {a.top_level, b.top_level}}};
  for (const auto& [name, v] : scalars)
    if (bits(v.first) != bits(v.second)) return fail(name) << ": " << v.first << " vs " << v.second;
  if (a.grains() != b.grains()) return fail("grain count ") << a.grains() << " vs " << b.grains();
  if (a.angle.size() != b.angle.size() || a.diameter.size() != b.diameter.size() ||
      a.lambda.size() != b.lambda.size() || a.velocity.size() != b.velocity.size() ||
      a.angular_velocity.size() != b.angular_velocity.size() || a.glued.size() != b.glued.size())
    return fail("per-grain vector sizes differ");
  for (std::size_t i = 0; i < a.grains(); ++i) {
    const std::string g = " of grain " + std::to_string(i);
    if (bits(a.position[i].x()) != bits(b.position[i].x()) ||
        bits(a.position[i].y()) != bits(b.position[i].y()))
      return fail("position" + g);
    if (bits(a.velocity[i].x()) != bits(b.velocity[i].x()) ||
        bits(a.velocity[i].y()) != bits(b.velocity[i].y()))
      return fail("velocity" + g);
    if (bits(a.angle[i]) != bits(b.angle[i])) return fail("angle" + g);
    if (bits(a.diameter[i]) != bits(b.diameter[i])) return fail("diameter" + g);
    if (bits(a.lambda[i]) != bits(b.lambda[i])) return fail("lambda" + g);
    if (bits(a.angular_velocity[i]) != bits(b.angular_velocity[i]))
      return fail("angular_velocity" + g);
    if (a.glued[i] != b.glued[i]) return fail("glued" + g);
  }
  if (a.contacts.size() != b.contacts.size())
    return fail("contact count ") << a.contacts.size() << " vs " << b.contacts.size();
  for (std::size_t k = 0; k < a.contacts.size(); ++k) {
    const FrameContact& x = a.contacts[k];
    const FrameContact& y = b.contacts[k];
    const std::string c = " of contact " + std::to_string(k);
    if (x.a != y.a || x.b != y.b || x.feature != y.feature) return fail("a, b or feature" + c);
    const std::pair<const char*, std::pair<Vec2, Vec2>> vecs[] = {{"point", {x.point, y.point}},
                                                                  {"normal", {x.normal, y.normal}},
                                                                  {"branch", {x.branch, y.branch}}};
    for (const auto& [name, v] : vecs)
      if (bits(v.first.x()) != bits(v.second.x()) || bits(v.first.y()) != bits(v.second.y()))
        return fail(name + c);
    if (bits(x.gap) != bits(y.gap)) return fail("gap" + c);
    if (bits(x.fn) != bits(y.fn)) return fail("fn" + c);
    if (bits(x.ft) != bits(y.ft)) return fail("ft" + c);
  }
  return ::testing::AssertionSuccess();
}

inline ::testing::AssertionResult same_rows(const SeriesRow& a, const SeriesRow& b) {
  if (a.step != b.step) return ::testing::AssertionFailure() << "step";
  if (a.nlgs_iterations != b.nlgs_iterations)
    return ::testing::AssertionFailure() << "nlgs_iterations";
  const std::pair<const char*, std::pair<double, double>> v[] = {
      {"strain", {a.strain, b.strain}},
      {"time", {a.time, b.time}},
      {"solid_fraction", {a.solid_fraction, b.solid_fraction}},
      {"sxx", {a.sxx, b.sxx}},
      {"syy", {a.syy, b.syy}},
      {"sxy", {a.sxy, b.sxy}},
      {"p", {a.p, b.p}},
      {"q", {a.q, b.q}},
      {"q_over_p", {a.q_over_p, b.q_over_p}},
      {"coordination", {a.coordination, b.coordination}},
      {"floating_fraction", {a.floating_fraction, b.floating_fraction}},
      {"wall_normal", {a.wall_normal, b.wall_normal}},
      {"wall_shear", {a.wall_shear, b.wall_shear}},
      {"nlgs_residual", {a.nlgs_residual, b.nlgs_residual}},
      {"max_penetration", {a.max_penetration, b.max_penetration}},
      {"kinetic_energy", {a.kinetic_energy, b.kinetic_energy}}};
  for (const auto& [name, x] : v)
    if (bits(x.first) != bits(x.second))
      return ::testing::AssertionFailure() << name << ": " << x.first << " vs " << x.second;
  return ::testing::AssertionSuccess();
}

// Four grains (a disk and three elongated; two glued), with values that only an exact store
// keeps: thirds, a negative zero, a subnormal. Contacts: `contacts` of the sequence grain-grain
// (0,1), a two-point pair (1,2) features 0 and 1, bottom wall (0), top wall (3).
inline Frame hand_frame(std::int64_t step, std::size_t contacts) {
  Frame f;
  f.step = step;
  f.time = 0.002 * double(step) + 1.0 / 3.0;
  f.strain = 1e-3 * double(step);
  f.period_origin = -0.0;
  f.period_length = 4.0 + 1.0 / 7.0;
  f.bottom_level = -1.0 / 3.0;
  f.top_level = 3.5 + 1e-3 * double(step);
  const double s = 1e-4 * double(step);
  f.position = {Vec2(0.5 + s, 0.25), Vec2(1.5, 1.0 / 3.0 + s), Vec2(2.5 - s, 1.0),
                Vec2(3.5, 3.0 + s)};
  f.angle = {0.0, 0.1 + s, -2.0 / 3.0, 3.0};
  f.diameter = {1.25, 0.75, 2.0, 0.5};
  f.lambda = {1.0, 2.5, 1.0 + 1.0 / 3.0, 4.0};
  f.velocity = {Vec2(1e-3, -0.0), Vec2(5e-324, 2.0), Vec2(-s, s), Vec2(0.125, 0.0)};
  f.angular_velocity = {0.0, -1.0 / 9.0, s, 2.0};
  f.glued = {-1, 0, 0, 1};
  std::vector<FrameContact> all(5);
  all[0].a = 0;
  all[0].b = 1;
  all[1].a = 1;
  all[1].b = 2;
  all[1].feature = 0;
  all[2].a = 1;
  all[2].b = 2;
  all[2].feature = 1;
  all[3].a = 0;
  all[3].b = kBottomWall;
  all[4].a = 3;
  all[4].b = kTopWall;
  for (std::size_t k = 0; k < all.size(); ++k) {
    FrameContact& c = all[k];
    const double x = double(k) + s;
    c.point = Vec2(x / 3.0, 0.1 * x);
    c.normal = Vec2(0.6, -0.8);
    c.gap = -1e-5 * (x + 1.0);
    c.fn = 1.0 / (x + 3.0);
    c.ft = -0.4 * c.fn;
    c.branch = Vec2(x / 7.0, -x / 11.0);
  }
  all.resize(std::min(contacts, all.size()));
  f.contacts = all;
  return f;
}

inline SeriesRow hand_row(std::int64_t step) {
  SeriesRow r;
  const double x = double(step);
  r.step = step;
  r.strain = x / 3e3;
  r.time = x * 2e-3;
  r.solid_fraction = 0.8 + x / 1e6;
  r.sxx = 1.0 / (x + 3.0);
  r.syy = -0.0;
  r.sxy = 5e-324;
  r.p = 1.0 + 1.0 / 3.0;
  r.q = 0.25 + x;
  r.q_over_p = r.q / r.p;
  r.coordination = 3.9;
  r.floating_fraction = 0.1;
  r.wall_normal = 1.01;
  r.wall_shear = 0.3;
  r.nlgs_iterations = int(step % 1000) + 7;
  r.nlgs_residual = 1.66e-4;
  r.max_penetration = 1e-3 / 7.0;
  r.kinetic_energy = 1e-9 * x;
  r.balance_yy = -1.0 / (x + 7.0);
  r.balance_xy = 1e-3 * x;
  r.unbalanced_mean = 0.05 + x / 1e5;
  r.unbalanced_max = 1.5;
  r.capped_fraction = 0.0;
  return r;
}

inline ArchiveHeader hand_header() {
  ArchiveHeader h;
  h.software_version = "0.1.0-test";
  h.study_json = R"json({"name":"étude λ(d)","sizeSpans":[0,0.5]})json";
  h.run_name = "study-A_S0.5_seed3";
  h.params_hash = std::string(64, 'a');
  h.params_text = std::string(100000, 'x') + "\nend";  // beyond any attribute size limit
  h.particles = 4;
  h.size_span = 0.5;
  h.seed = 18446744073709551615ull;  // the largest seed: the type must be unsigned 64-bit
  h.shape_case = "CUSTOM";
  return h;
}

// The output and exit status of a shell command.
struct Command {
  std::string output;
  int status = -1;
};
inline Command run_command(const std::string& cmd) {
  Command c;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return c;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0)
    c.output.append(buf, n);
  c.status = pclose(p);
  return c;
}

// The message of the ArchiveError `f` must throw ("" and a test failure when none).
template <class F>
std::string archive_error(F&& f) {
  try {
    f();
  } catch (const ArchiveError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an ArchiveError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no ArchiveError thrown";
  return "";
}

}  // namespace granular::archive::testing
