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
using testing::contains;
using testing::hand_frame;
using testing::hand_header;
using testing::hand_row;
using testing::TempDir;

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

// Replaces a dataset by one of doubles of the given shape (zeros).
void replace(const std::filesystem::path& path, const char* dataset, std::vector<hsize_t> dims) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Ldelete(f, dataset, H5P_DEFAULT), 0);
  const hid_t space = dims.empty() ? H5Screate(H5S_SCALAR)
                                   : H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t d =
      H5Dcreate2(f, dataset, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  H5Dclose(d);
  H5Sclose(space);
  H5Fclose(f);
}

// Found by fuzz/archive_reader_fuzz: a per-grain dataset of rows wider than the frame's grains
// was read whole into a buffer of one row per grain (a heap overflow).
TEST(ArchiveVerify, ADatasetOfAnotherShapeIsRefusedNotReadPastItsBuffer) {
  TempDir dir;
  const auto path = write(dir, hand_header(), true, true);
  replace(path, "/particles/grains/angle/value", {2, 4, 3});
  std::string msg = archive_error([&] { verify(path); });
  EXPECT_TRUE(contains(msg,
                       "'/particles/grains/angle/value' has 12 values per row where 4 are "
                       "expected"))
      << msg;
  TempDir points_dir;
  const auto points = write(points_dir, hand_header(), true, true);
  replace(points, "/contacts/point", {8});
  msg = archive_error([&] { verify(points); });
  EXPECT_TRUE(contains(msg, "has 1 values per row where 2 are expected")) << msg;
  TempDir scalar_dir;
  const auto scalar = write(scalar_dir, hand_header(), true, true);
  replace(scalar, "/particles/grains/diameter", {});
  msg = archive_error([&] { verify(scalar); });
  EXPECT_TRUE(contains(msg, "is a scalar where a table is expected")) << msg;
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
