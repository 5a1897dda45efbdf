// archive::verify reads a whole archive back and names the first thing that is not a run
// archive's: a damaged frame, steps out of order, a header at odds with its frames, a complete
// archive without results.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <limits>
#include <vector>

#include "archive/verify.hpp"
#include "tests/support/archive_fixtures.hpp"

namespace granular::archive {
namespace {

using testing::archive_error;
using testing::hand_frame;
using testing::hand_header;
using testing::hand_row;
using testing::TempDir;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::filesystem::path write(const TempDir& dir, const ArchiveHeader& header, bool results,
                            bool finish) {
  const auto path = dir / "run.h5";
  Writer w = Writer::create(path, header);
  w.append_frame(hand_frame(10, 5));
  w.append_frame(hand_frame(20, 3));
  w.append_series(hand_row(10));
  w.append_series(hand_row(20));
  w.append_series(hand_row(30));
  if (results) {
    SteadyState s;
    s.rows = 3;
    s.q_over_p = {0.4, 0.01};
    w.write_results(s, {}, R"({"ok":true})");
  }
  if (finish) w.finish();
  return path;
}

// Overwrites element `index` (row-major) of a dataset of doubles or int64s.
template <class T>
void poke(const std::filesystem::path& path, const char* dataset, std::size_t index, T value) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const hid_t space = H5Dget_space(d);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  H5Sclose(space);
  ASSERT_LT(index, n);
  const hid_t type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  std::vector<T> all(n);
  ASSERT_GE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data()), 0);
  all[index] = value;
  ASSERT_GE(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data()), 0);
  H5Dclose(d);
  H5Fclose(f);
}

TEST(ArchiveVerify, ASoundArchiveIsSummarised) {
  TempDir dir;
  const ArchiveSummary s = verify(write(dir, hand_header(), true, true));
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.frames, 2u);
  EXPECT_EQ(s.grains, 4u);
  EXPECT_EQ(s.rows, 3u);
  ASSERT_TRUE(s.steady.has_value());
  EXPECT_EQ(s.steady->rows, 3);
  EXPECT_EQ(s.steady->q_over_p.mean, 0.4);
  EXPECT_EQ(s.header.params_hash, hand_header().params_hash);

  TempDir partial_dir;
  const ArchiveSummary partial = verify(write(partial_dir, hand_header(), false, false));
  EXPECT_FALSE(partial.complete);
  EXPECT_FALSE(partial.steady.has_value());
}

TEST(ArchiveVerify, AHeaderAtOddsWithItselfOrItsFramesIsRefused) {
  ArchiveHeader h = hand_header();
  h.params_hash = "ABC";
  TempDir a;
  EXPECT_TRUE(contains(archive_error([&] { verify(write(a, h, true, true)); }),
                       "params_hash \"ABC\" is not 64 lowercase hex digits"));
  h = hand_header();
  h.particles = 5;
  TempDir b;
  EXPECT_TRUE(contains(archive_error([&] { verify(write(b, h, true, true)); }),
                       "the frames hold 4 grains, the header says 5"));
}

TEST(ArchiveVerify, ADamagedFrameIsNamed) {
  TempDir dir;
  const auto path = write(dir, hand_header(), true, true);
  // Frame 1, grain 2: its angle [F, N] becomes NaN.
  poke(path, "/particles/grains/angle/value", 4 + 2, std::numeric_limits<double>::quiet_NaN());
  const std::string msg = archive_error([&] { verify(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "frame 1 (step 20) is not a valid frame")) << msg;
}

TEST(ArchiveVerify, StepsOutOfOrderAreNamed) {
  TempDir frames_dir;
  const auto frames = write(frames_dir, hand_header(), true, true);
  poke<std::int64_t>(frames, "/particles/grains/box/edges/step", 1, 5);
  EXPECT_TRUE(contains(archive_error([&] { verify(frames); }),
                       "frame 1 is at step 5, before the previous frame's 10"));
  TempDir rows_dir;
  const auto rows = write(rows_dir, hand_header(), true, true);
  poke<std::int64_t>(rows, "/observables/strain/step", 2, 15);
  EXPECT_TRUE(contains(archive_error([&] { verify(rows); }),
                       "series row 2 is at step 15, before the previous row's 20"));
}

TEST(ArchiveVerify, ACompleteArchiveWithoutResultsIsRefused) {
  TempDir dir;
  const auto path = write(dir, hand_header(), false, true);
  EXPECT_TRUE(contains(archive_error([&] { verify(path); }),
                       "complete, but without /results/steady_state"));
}

}  // namespace
}  // namespace granular::archive
