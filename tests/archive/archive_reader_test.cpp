// The run archive's reader: refusals that name the file, the layout as h5dump (the reference
// HDF5 tool) shows it, frame lookup by strain, partial and empty archives.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "archive/archive.hpp"
#include "tests/support/archive_fixtures.hpp"

namespace granular::archive {
namespace {

using testing::archive_error;
using testing::contains;
using testing::hand_frame;
using testing::hand_header;
using testing::hand_row;
using testing::run_command;
using testing::same_frames;
using testing::TempDir;

std::filesystem::path small_archive(const TempDir& dir, bool finish) {
  const auto path = dir / "run.h5";
  Writer w = Writer::create(path, hand_header());
  w.append_frame(hand_frame(10, 5));
  w.append_frame(hand_frame(20, 3));
  w.append_series(hand_row(10));
  w.append_series(hand_row(20));
  if (finish) {
    w.write_results({}, {}, R"({"ok":true})");
    w.finish();
  }
  return path;
}

TEST(ArchiveReader, MissingFileIsNamed) {
  TempDir dir;
  const auto path = dir / "absent.h5";
  std::string msg = archive_error([&] { Reader::open(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "no such file")) << msg;
  msg = archive_error([&] { Writer::open_append(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
}

TEST(ArchiveReader, FileThatIsNotHdf5IsNamed) {
  TempDir dir;
  const auto path = dir / "notes.h5";
  std::ofstream(path) << "step,strain\n1,0.0\n";
  std::string msg = archive_error([&] { Reader::open(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "not an HDF5 file")) << msg;
  msg = archive_error([&] { Writer::open_append(path); });
  EXPECT_TRUE(contains(msg, "not an HDF5 file")) << msg;
}

TEST(ArchiveReader, Hdf5FileOfAnotherKindIsRefused) {
  TempDir dir;
  const auto path = dir / "other.h5";
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Fclose(f);
  const std::string msg = archive_error([&] { Reader::open(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "not a granular archive")) << msg;
}

TEST(ArchiveReader, LaterLayoutVersionIsRefused) {
  TempDir dir;
  const auto path = small_archive(dir, true);
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t a = H5Aopen(f, "granular_archive_version", H5P_DEFAULT);
    ASSERT_GE(a, 0);
    const std::int32_t v = 2;
    EXPECT_GE(H5Awrite(a, H5T_NATIVE_INT32, &v), 0);
    H5Aclose(a);
    H5Fclose(f);
  }
  const std::string msg = archive_error([&] { Reader::open(path); });
  EXPECT_TRUE(contains(msg, "layout version 2")) << msg;
}

TEST(ArchiveReader, MissingDatasetIsNamedWithHdf5sReason) {
  TempDir dir;
  const auto path = small_archive(dir, true);
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    EXPECT_GE(H5Ldelete(f, "/contacts/fn", H5P_DEFAULT), 0);
    H5Fclose(f);
  }
  const std::string msg = archive_error([&] { Reader::open(path); });
  EXPECT_TRUE(contains(msg, path.string())) << msg;
  EXPECT_TRUE(contains(msg, "'/contacts/fn'")) << msg;
  EXPECT_TRUE(contains(msg, "H5Dopen2")) << msg;  // from HDF5's error stack
}

TEST(ArchiveReader, H5dumpShowsTheLayout) {
  const testing::Command which = run_command("command -v h5dump");
  ASSERT_EQ(which.status, 0) << "h5dump is not on PATH: install hdf5-tools (apt-get install "
                                "hdf5-tools); this test checks the archive with it";
  TempDir dir;
  const auto path = small_archive(dir, true);
  const std::string file = "'" + path.string() + "'";

  const testing::Command header = run_command("h5dump -H " + file);
  ASSERT_EQ(header.status, 0) << header.output;
  for (const char* part :
       {"GROUP \"h5md\"", "GROUP \"author\"", "GROUP \"creator\"", "GROUP \"parameters\"",
        "GROUP \"particles\"", "GROUP \"grains\"", "GROUP \"position\"", "GROUP \"box\"",
        "GROUP \"contacts\"", "DATASET \"frame_offset\"", "GROUP \"observables\"",
        "GROUP \"frames\"", "GROUP \"q_over_p\"", "GROUP \"results\"", "ATTRIBUTE \"complete\"",
        "ATTRIBUTE \"boundary\""})
    EXPECT_TRUE(contains(header.output, part)) << part << " missing in\n" << header.output;

  const testing::Command position =
      run_command("h5dump -H -d /particles/grains/position/value " + file);
  ASSERT_EQ(position.status, 0) << position.output;
  EXPECT_TRUE(contains(position.output, "( 2, 4, 2 ) / ( H5S_UNLIMITED, 4, 2 )"))
      << position.output;

  const testing::Command diameter = run_command("h5dump -d /particles/grains/diameter " + file);
  ASSERT_EQ(diameter.status, 0) << diameter.output;
  EXPECT_TRUE(contains(diameter.output, "1.25, 0.75, 2, 0.5")) << diameter.output;

  // Filters as h5dump reports them, and the whole file (strings included) dumps cleanly.
  const testing::Command fn = run_command("h5dump -p -H -d /contacts/fn " + file);
  EXPECT_TRUE(contains(fn.output, "SHUFFLE")) << fn.output;
  EXPECT_TRUE(contains(fn.output, "DEFLATE { LEVEL 4 }")) << fn.output;
  const testing::Command all = run_command("h5dump " + file + " > /dev/null");
  EXPECT_EQ(all.status, 0) << all.output;
}

TEST(ArchiveReader, EverySeriesColumnHasItsDataset) {
  TempDir dir;
  const auto path = small_archive(dir, true);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const std::string& c : series_columns()) {
    // step and time are the shared clock of the observables, linked into every column's group
    const std::string where =
        c == "step" || c == "time" ? "/observables/q_over_p/" + c : "/observables/" + c + "/value";
    const hid_t d = H5Dopen2(f, where.c_str(), H5P_DEFAULT);
    EXPECT_GE(d, 0) << where;
    if (d < 0) continue;
    const hid_t s = H5Dget_space(d);
    EXPECT_EQ(H5Sget_simple_extent_npoints(s), 2) << where;
    H5Sclose(s);
    H5Dclose(d);
  }
  H5Fclose(f);
}

TEST(ArchiveReader, FrameAtStrainPicksTheNearest) {
  TempDir dir;
  const auto path = dir / "run.h5";
  {
    Writer w = Writer::create(path, hand_header());
    for (int k = 0; k < 4; ++k)
      w.append_frame(hand_frame(100 * k, 2));  // strains 0, 0.1, 0.2, 0.3
    w.finish();
  }
  const Reader r = Reader::open(path);
  ASSERT_EQ(r.frame_count(), 4u);
  EXPECT_EQ(r.frame_strain(1), 0.1);
  EXPECT_EQ(r.frame_at_strain(0.14), 1u);
  EXPECT_EQ(r.frame_at_strain(0.16), 2u);
  EXPECT_EQ(r.frame_at_strain(-5.0), 0u);
  EXPECT_EQ(r.frame_at_strain(10.0), 3u);
  EXPECT_EQ(r.frame_at_strain(0.05), 0u);  // a tie goes to the first
  EXPECT_TRUE(same_frames(r.last_frame(), hand_frame(300, 2)));
  std::string msg =
      archive_error([&] { r.frame_at_strain(std::numeric_limits<double>::quiet_NaN()); });
  EXPECT_TRUE(contains(msg, "not a number")) << msg;
  msg = archive_error([&] { r.frame(4); });
  EXPECT_TRUE(contains(msg, "frame 4 requested, the archive has 4")) << msg;
  msg = archive_error([&] { r.frame_step(7); });
  EXPECT_TRUE(contains(msg, "frame 7")) << msg;
}

TEST(ArchiveReader, PartialArchiveIsReadable) {
  TempDir dir;
  const auto path = small_archive(dir, false);  // the writer closed without finish
  const Reader r = Reader::open(path);
  EXPECT_FALSE(r.complete());
  EXPECT_EQ(r.header().run_name, hand_header().run_name);
  ASSERT_EQ(r.frame_count(), 2u);
  EXPECT_TRUE(same_frames(r.frame(1), hand_frame(20, 3)));
  EXPECT_EQ(r.series().size(), 2u);
  EXPECT_FALSE(r.result_json().has_value());
  EXPECT_FALSE(r.steady_state().has_value());
  EXPECT_FALSE(r.compression().has_value());
}

TEST(ArchiveReader, EmptyArchiveHasNoFrames) {
  TempDir dir;
  const auto path = dir / "empty.h5";
  Writer::create(path, hand_header()).finish();
  const Reader r = Reader::open(path);
  EXPECT_TRUE(r.complete());
  EXPECT_EQ(r.frame_count(), 0u);
  EXPECT_EQ(r.grain_count(), 0u);
  EXPECT_TRUE(r.series().empty());
  std::string msg = archive_error([&] { r.last_frame(); });
  EXPECT_TRUE(contains(msg, "no frames")) << msg;
  msg = archive_error([&] { r.frame_at_strain(0.0); });
  EXPECT_TRUE(contains(msg, "no frames")) << msg;
}

TEST(ArchiveReader, DamagedFrameIsRefusedNotReturned) {
  TempDir dir;
  const auto path = small_archive(dir, true);
  {
    // A grain index beyond the grains, written over contact 0 of frame 0.
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t d = H5Dopen2(f, "/contacts/a", H5P_DEFAULT);
    ASSERT_GE(d, 0);
    const hid_t file_space = H5Dget_space(d);
    const hsize_t start = 0, count = 1;
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &start, nullptr, &count, nullptr);
    const hid_t mem = H5Screate_simple(1, &count, nullptr);
    const std::int32_t bad = 99;
    EXPECT_GE(H5Dwrite(d, H5T_NATIVE_INT32, mem, file_space, H5P_DEFAULT, &bad), 0);
    H5Sclose(mem);
    H5Sclose(file_space);
    H5Dclose(d);
    H5Fclose(f);
  }
  const Reader r = Reader::open(path);
  const std::string msg = archive_error([&] { r.frame(0); });
  EXPECT_TRUE(contains(msg, "frame 0 (step 10) is not a valid frame")) << msg;
  EXPECT_TRUE(contains(msg, "grain a = 99")) << msg;
  EXPECT_TRUE(same_frames(r.frame(1), hand_frame(20, 3)));
}

}  // namespace
}  // namespace granular::archive
