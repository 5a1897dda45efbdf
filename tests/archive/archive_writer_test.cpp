// The run archive's writer: frames, series and results come back bit for bit, a resumed run
// continues its archive without duplicates, inconsistent frames are refused by name, a killed
// writer's leftovers are dropped, and large frames are stored compressed.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <thread>

#include "archive/archive.hpp"
#include "engine/world.hpp"
#include "protocol/capture_frame.hpp"
#include "protocol/simple_shear.hpp"
#include "tests/support/archive_fixtures.hpp"

namespace granular::archive {
namespace {

using testing::archive_error;
using testing::hand_frame;
using testing::hand_header;
using testing::hand_row;
using testing::same_frames;
using testing::same_rows;
using testing::TempDir;

TEST(ArchiveWriter, HandBuiltFramesRoundTripBitForBit) {
  TempDir dir;
  const auto path = dir / "run.h5";
  // Contact counts 5, 0, 3: frame_offset must keep each frame's own rows.
  const std::vector<Frame> frames = {hand_frame(100, 5), hand_frame(200, 0), hand_frame(300, 3)};
  std::vector<SeriesRow> rows;
  for (std::int64_t s : {100, 150, 200, 250, 300})
    rows.push_back(hand_row(s));
  SteadyState steady;
  steady.from_strain = 0.24;
  steady.rows = 17;
  steady.solid_fraction = {0.81, 1.0 / 3e3};
  steady.q_over_p = {0.3, 0.01};
  steady.p = {1.0, -0.0};
  steady.coordination = {3.7, 0.2};
  steady.floating_fraction = {0.12, 5e-324};
  CompressionReport comp;
  comp.steps = 12345;
  comp.reached = true;
  comp.solid_fraction = 0.8 + 1.0 / 3e4;
  comp.p = 1.001;
  comp.sxx_over_syy = 0.99;
  comp.period = 4.0 + 1.0 / 7.0;
  comp.height = 3.5;
  const std::string result = R"({"runs":[{"q_over_p":0.3}]})";
  {
    Writer w = Writer::create(path, hand_header());
    for (const Frame& f : frames)
      w.append_frame(f);
    w.append_series(rows[0]);
    w.append_series(std::span(rows).subspan(1));  // a batch
    EXPECT_EQ(w.frame_count(), 3u);
    EXPECT_EQ(w.series_count(), 5u);
    w.write_results(steady, comp, result);
    w.finish();
  }
  const Reader r = Reader::open(path);
  EXPECT_TRUE(r.complete());
  const ArchiveHeader h = hand_header();
  EXPECT_EQ(r.header().software_version, h.software_version);
  EXPECT_EQ(r.header().study_json, h.study_json);
  EXPECT_EQ(r.header().run_name, h.run_name);
  EXPECT_EQ(r.header().params_hash, h.params_hash);
  EXPECT_EQ(r.header().params_text, h.params_text);
  EXPECT_EQ(r.header().particles, h.particles);
  EXPECT_EQ(r.header().size_span, h.size_span);
  EXPECT_EQ(r.header().seed, h.seed);
  EXPECT_EQ(r.header().shape_case, h.shape_case);

  ASSERT_EQ(r.frame_count(), 3u);
  EXPECT_EQ(r.grain_count(), 4u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(r.frame_step(k), frames[k].step);
    EXPECT_EQ(r.frame_strain(k), frames[k].strain);
    EXPECT_EQ(r.frame_time(k), frames[k].time);
    const Frame back = r.frame(k);
    EXPECT_EQ(back.contacts.size(), frames[k].contacts.size()) << "frame " << k;
    EXPECT_TRUE(same_frames(back, frames[k])) << "frame " << k;
  }
  EXPECT_TRUE(same_frames(r.last_frame(), frames.back()));

  const std::vector<SeriesRow> series = r.series();
  ASSERT_EQ(series.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k)
    EXPECT_TRUE(same_rows(series[k], rows[k])) << "row " << k;

  ASSERT_TRUE(r.result_json().has_value());
  EXPECT_EQ(*r.result_json(), result);
  const std::optional<SteadyState> s = r.steady_state();
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->from_strain, steady.from_strain);
  EXPECT_EQ(s->rows, steady.rows);
  EXPECT_EQ(s->solid_fraction.std, steady.solid_fraction.std);
  EXPECT_EQ(s->q_over_p.mean, steady.q_over_p.mean);
  EXPECT_EQ(testing::bits(s->p.std), testing::bits(-0.0));
  EXPECT_EQ(s->coordination.mean, steady.coordination.mean);
  EXPECT_EQ(s->floating_fraction.std, steady.floating_fraction.std);
  const std::optional<CompressionReport> c = r.compression();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->steps, comp.steps);
  EXPECT_EQ(c->reached, comp.reached);
  EXPECT_EQ(c->solid_fraction, comp.solid_fraction);
  EXPECT_EQ(c->p, comp.p);
  EXPECT_EQ(c->sxx_over_syy, comp.sxx_over_syy);
  EXPECT_EQ(c->period, comp.period);
  EXPECT_EQ(c->height, comp.height);
}

TEST(ArchiveWriter, SimpleShearFramesRoundTripBitForBit) {
  RunParams p;
  p.shape_case = ShapeCase::A;
  p.particles = 60;
  p.size_span = 0.5;
  p.lambda_max = 3.0;
  p.inertial_number = 2e-2;
  p.target_strain = 0.02;
  p.output_every_strain = 0.004;
  p.seed = 5;
  SimpleShear run(p);
  run.compress(200);

  std::vector<Frame> frames;
  std::vector<SeriesRow> rows = run.series();  // the row the shear phase starts with
  std::vector<ContactRecord> records;
  auto capture = [&](std::int64_t step) {
    run.world().contact_records(records);
    frames.push_back(capture_frame(run.world(), records, step, run.strain()));
  };
  capture(run.world().stats().steps);
  ShearObserver obs;
  obs.on_row = [&](const SeriesRow& row) {
    rows.push_back(row);
    capture(row.step);
  };
  ASSERT_TRUE(run.shear(obs));
  ASSERT_GE(frames.size(), 4u);

  // The sample really has what the archive must keep: glued grains of both walls, contacts
  // with both walls (right after compression, before the grains touching them are glued),
  // two-point contacts, and contact counts that change from frame to frame.
  int glued_bottom = 0, glued_top = 0, bottom = 0, top = 0, second_points = 0;
  for (std::int8_t g : frames.back().glued) {
    glued_bottom += g < 0;
    glued_top += g > 0;
  }
  std::set<std::size_t> counts;
  for (const Frame& f : frames) {
    counts.insert(f.contacts.size());
    for (const FrameContact& c : f.contacts) {
      bottom += c.b == kBottomWall;
      top += c.b == kTopWall;
      second_points += c.feature == 1;
    }
  }
  EXPECT_GT(glued_bottom, 0);
  EXPECT_GT(glued_top, 0);
  EXPECT_GT(bottom, 0);
  EXPECT_GT(top, 0);
  EXPECT_GT(second_points, 0);
  EXPECT_GT(counts.size(), 2u);

  TempDir dir;
  const auto path = dir / "shear.h5";
  {
    ArchiveHeader h = hand_header();
    h.particles = p.particles;
    Writer w = Writer::create(path, h);
    for (const Frame& f : frames)
      w.append_frame(f);
    w.append_series(rows);
    w.finish();
  }
  const Reader r = Reader::open(path);
  ASSERT_EQ(r.frame_count(), frames.size());
  EXPECT_EQ(r.grain_count(), 60u);
  for (std::size_t k = 0; k < frames.size(); ++k)
    EXPECT_TRUE(same_frames(r.frame(k), frames[k])) << "frame " << k;
  const std::vector<SeriesRow> back = r.series();
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k)
    EXPECT_TRUE(same_rows(back[k], rows[k])) << "row " << k;
}

TEST(ArchiveWriter, ResumedRunDropsWhatCameAfterItsCheckpoint) {
  TempDir dir;
  const auto path = dir / "run.h5";
  const Frame f1 = hand_frame(10, 5), f2 = hand_frame(20, 2), f3 = hand_frame(30, 4);
  {
    Writer w = Writer::create(path, hand_header());
    w.append_frame(f1);
    w.append_series(hand_row(10));
    w.append_series(hand_row(15));
    w.append_frame(f2);
    w.append_series(hand_row(20));
    w.append_series(hand_row(25));
    w.append_frame(f3);
    w.append_series(hand_row(30));
    // Closed without finish: the worker was killed.
  }
  {
    const Reader r = Reader::open(path);
    EXPECT_FALSE(r.complete());
    EXPECT_EQ(r.frame_count(), 3u);
    EXPECT_EQ(r.series().size(), 5u);
  }
  const Frame f4 = hand_frame(25, 1);
  {
    Writer w = Writer::open_append(path);
    EXPECT_EQ(w.frame_count(), 3u);
    w.truncate_after(20);  // the checkpoint the run resumes from
    EXPECT_EQ(w.frame_count(), 2u);
    EXPECT_EQ(w.series_count(), 3u);
    w.append_frame(f4);
    w.append_series(hand_row(25));
    w.finish();
  }
  const Reader r = Reader::open(path);
  EXPECT_TRUE(r.complete());
  ASSERT_EQ(r.frame_count(), 3u);
  EXPECT_TRUE(same_frames(r.frame(0), f1));
  EXPECT_TRUE(same_frames(r.frame(1), f2));
  EXPECT_TRUE(same_frames(r.frame(2), f4));
  EXPECT_EQ(r.frame(2).contacts.size(), 1u);
  const std::vector<SeriesRow> s = r.series();
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].step, 10);
  EXPECT_EQ(s[1].step, 15);
  EXPECT_EQ(s[2].step, 20);
  EXPECT_TRUE(same_rows(s[3], hand_row(25)));
}

TEST(ArchiveWriter, ResumingAFinishedArchiveClearsCompleteAndResults) {
  TempDir dir;
  const auto path = dir / "run.h5";
  {
    Writer w = Writer::create(path, hand_header());
    w.append_frame(hand_frame(1, 5));
    w.write_results({}, {}, "{}");
    w.finish();
  }
  ASSERT_TRUE(Reader::open(path).complete());
  ASSERT_TRUE(Reader::open(path).result_json().has_value());
  {
    Writer w = Writer::open_append(path);
    w.append_frame(hand_frame(2, 1));
  }
  {
    const Reader r = Reader::open(path);
    EXPECT_FALSE(r.complete());
    EXPECT_FALSE(r.result_json().has_value());
    EXPECT_FALSE(r.steady_state().has_value());
    EXPECT_EQ(r.frame_count(), 2u);
  }
  Writer w = Writer::open_append(path);
  w.finish();
  EXPECT_TRUE(Reader::open(path).complete());
}

// An archive written before the solve-check columns of the series existed: read, they are
// NaN; reopened to append, they are created, NaN for the rows before.
TEST(ArchiveWriter, SeriesColumnsAddedLaterReadAsNanAndAreCreatedOnAppend) {
  TempDir dir;
  const auto path = dir / "run.h5";
  const std::vector<std::string> later = {"balance_yy", "balance_xy", "unbalanced_mean",
                                          "unbalanced_max", "capped_fraction"};
  {
    Writer w = Writer::create(path, hand_header());
    w.append_frame(hand_frame(1, 5));
    w.append_series(std::vector<SeriesRow>{hand_row(10), hand_row(20)});
  }
  {  // the archive as an earlier version wrote it
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    for (const std::string& c : later) {
      const std::string group = "/observables/" + c;
      ASSERT_GE(H5Ldelete(f, group.c_str(), H5P_DEFAULT), 0) << group;
    }
    H5Fclose(f);
  }
  {
    const std::vector<SeriesRow> rows = Reader::open(path).series();
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[1].kinetic_energy, hand_row(20).kinetic_energy);
    EXPECT_TRUE(std::isnan(rows[0].balance_yy));
    EXPECT_TRUE(std::isnan(rows[1].capped_fraction));
  }
  {
    Writer w = Writer::open_append(path);
    w.append_series(hand_row(30));
  }
  const std::vector<SeriesRow> rows = Reader::open(path).series();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_TRUE(std::isnan(rows[0].balance_xy));
  EXPECT_TRUE(std::isnan(rows[1].unbalanced_mean));
  EXPECT_EQ(rows[2].balance_yy, hand_row(30).balance_yy);
  EXPECT_EQ(rows[2].unbalanced_max, hand_row(30).unbalanced_max);
  EXPECT_EQ(rows[2].step, 30);
}

TEST(ArchiveWriter, RefusesAnotherGrainCountByName) {
  TempDir dir;
  Writer w = Writer::create(dir / "run.h5", hand_header());
  w.append_frame(hand_frame(1, 5));
  Frame more = hand_frame(2, 5);
  more.position.push_back(Vec2(3.9, 2.0));
  more.angle.push_back(0.0);
  more.diameter.push_back(1.0);
  more.lambda.push_back(1.0);
  more.velocity.push_back(Vec2::Zero());
  more.angular_velocity.push_back(0.0);
  more.glued.push_back(0);
  const std::string msg = archive_error([&] { w.append_frame(more); });
  EXPECT_NE(msg.find("run.h5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("step 2 has 5 grains"), std::string::npos) << msg;
  EXPECT_NE(msg.find("have 4"), std::string::npos) << msg;
  EXPECT_EQ(w.frame_count(), 1u);
}

TEST(ArchiveWriter, RefusesChangedStaticDataByName) {
  TempDir dir;
  const auto path = dir / "run.h5";
  {
    Writer w = Writer::create(path, hand_header());
    w.append_frame(hand_frame(1, 5));
    Frame f = hand_frame(2, 5);
    f.diameter[2] = std::nextafter(f.diameter[2], 3.0);  // one bit off
    std::string msg = archive_error([&] { w.append_frame(f); });
    EXPECT_NE(msg.find("diameter of grain 2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("static"), std::string::npos) << msg;
    f = hand_frame(2, 5);
    f.lambda[3] = 4.5;
    msg = archive_error([&] { w.append_frame(f); });
    EXPECT_NE(msg.find("lambda of grain 3"), std::string::npos) << msg;
    // Nothing of the refused frames was written; the next good frame goes on.
    EXPECT_EQ(w.frame_count(), 1u);
    w.append_frame(hand_frame(3, 2));
    w.finish();
  }
  const Reader r = Reader::open(path);
  ASSERT_EQ(r.frame_count(), 2u);
  EXPECT_TRUE(same_frames(r.frame(1), hand_frame(3, 2)));
}

TEST(ArchiveWriter, RefusesDecreasingStepsAndInvalidFrames) {
  TempDir dir;
  Writer w = Writer::create(dir / "run.h5", hand_header());
  w.append_frame(hand_frame(10, 5));
  std::string msg = archive_error([&] { w.append_frame(hand_frame(9, 5)); });
  EXPECT_NE(msg.find("step 9 comes after a frame at step 10"), std::string::npos) << msg;
  w.append_frame(hand_frame(10, 5));  // the same step again is fine (not decreasing)

  w.append_series(hand_row(5));
  msg = archive_error([&] { w.append_series(std::vector{hand_row(6), hand_row(4)}); });
  EXPECT_NE(msg.find("step 4 comes after one at step 6"), std::string::npos) << msg;
  EXPECT_EQ(w.series_count(), 1u);  // the batch was refused whole

  Frame bad = hand_frame(11, 5);
  bad.glued[1] = 3;
  msg = archive_error([&] { w.append_frame(bad); });
  EXPECT_NE(msg.find("glued 3 of grain 1"), std::string::npos) << msg;
  bad = hand_frame(11, 5);
  bad.contacts[0].b = 7;
  msg = archive_error([&] { w.append_frame(bad); });
  EXPECT_NE(msg.find("b = 7 of contact 0"), std::string::npos) << msg;
  EXPECT_EQ(w.frame_count(), 2u);
}

TEST(ArchiveWriter, FinishedOrMovedFromWriterRefusesWrites) {
  TempDir dir;
  Writer w = Writer::create(dir / "run.h5", hand_header());
  Writer moved = std::move(w);
  std::string msg = archive_error([&] { w.append_frame(hand_frame(1, 1)); });  // NOLINT
  EXPECT_NE(msg.find("moved from"), std::string::npos) << msg;
  moved.finish();
  msg = archive_error([&] { moved.append_frame(hand_frame(1, 1)); });
  EXPECT_NE(msg.find("finished"), std::string::npos) << msg;
  msg = archive_error([&] { moved.finish(); });
  EXPECT_NE(msg.find("finished"), std::string::npos) << msg;
}

TEST(ArchiveWriter, CreateReplacesAnExistingFileAndNamesAMissingFolder) {
  TempDir dir;
  const auto path = dir / "run.h5";
  {
    Writer w = Writer::create(path, hand_header());
    w.append_frame(hand_frame(1, 5));
    w.finish();
  }
  Writer::create(path, hand_header()).finish();
  EXPECT_EQ(Reader::open(path).frame_count(), 0u);

  const auto nowhere = dir / "no-such-folder" / "run.h5";
  const std::string msg = archive_error([&] { Writer::create(nowhere, hand_header()); });
  EXPECT_NE(msg.find(nowhere.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot create the file: H5Fcreate"), std::string::npos) << msg;
  EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;
}

// A writer killed in the middle of an append leaves some datasets a row longer than others:
// made here by hand with the C API. Readers ignore the excess, open_append cuts it.
TEST(ArchiveWriter, KilledWritersLeftoversAreDropped) {
  TempDir dir;
  const auto path = dir / "run.h5";
  {
    Writer w = Writer::create(path, hand_header());
    w.append_frame(hand_frame(1, 5));
    w.append_frame(hand_frame(2, 3));
  }
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    for (const char* name : {"/contacts/a", "/contacts/fn", "/particles/grains/position/value"}) {
      const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
      ASSERT_GE(d, 0) << name;
      const hid_t s = H5Dget_space(d);
      hsize_t dims[3] = {0, 0, 0};
      H5Sget_simple_extent_dims(s, dims, nullptr);
      dims[0] += 4;
      EXPECT_GE(H5Dset_extent(d, dims), 0) << name;
      H5Sclose(s);
      H5Dclose(d);
    }
    H5Fclose(f);
  }
  {
    const Reader r = Reader::open(path);
    EXPECT_EQ(r.frame_count(), 2u);
    EXPECT_TRUE(same_frames(r.frame(1), hand_frame(2, 3)));
  }
  {
    Writer w = Writer::open_append(path);
    EXPECT_EQ(w.frame_count(), 2u);
    w.append_frame(hand_frame(3, 4));
    w.finish();
  }
  const Reader r = Reader::open(path);
  ASSERT_EQ(r.frame_count(), 3u);
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(same_frames(r.frame(k), hand_frame(k + 1, k == 0 ? 5 : k == 1 ? 3 : 4)));
}

TEST(ArchiveWriter, TwoThreadsWriteTwoArchives) {
  TempDir dir;
  auto work = [&](const std::string& name, std::int64_t base) {
    Writer w = Writer::create(dir / name, hand_header());
    for (std::int64_t k = 0; k < 40; ++k) {
      w.append_frame(hand_frame(base + k, std::size_t(k % 6)));
      w.append_series(hand_row(base + k));
    }
    w.finish();
  };
  std::thread a(work, "a.h5", 0), b(work, "b.h5", 1000);
  a.join();
  b.join();
  for (const auto& [name, base] : {std::pair{"a.h5", 0}, std::pair{"b.h5", 1000}}) {
    const Reader r = Reader::open(dir / name);
    ASSERT_EQ(r.frame_count(), 40u) << name;
    for (int k = 0; k < 40; ++k)
      ASSERT_TRUE(same_frames(r.frame(k), hand_frame(base + k, std::size_t(k % 6))))
          << name << " frame " << k;
  }
}

// A synthetic frame of the size of the study's samples: 10 000 grains, 20 000 contacts, values
// spread as a sheared packing's are (positions over the box, unit normals, small gaps).
Frame large_frame(std::int64_t step, std::mt19937_64& rng) {
  const std::size_t n = 10000, m = 20000;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Frame f;
  f.step = step;
  f.time = 0.002 * double(step);
  f.strain = 1e-4 * double(step);
  f.period_length = 100.0;
  f.bottom_level = 0.0;
  f.top_level = 100.0;
  for (std::size_t i = 0; i < n; ++i) {
    f.position.push_back(Vec2(100.0 * u(rng), 0.5 + 99.0 * u(rng)));
    f.angle.push_back(6.283 * u(rng));
    f.diameter.push_back(0.5 + double(i % 97) / 97.0);  // the same every frame (static)
    f.lambda.push_back(1.0 + 2.0 * double(i % 89) / 89.0);
    f.velocity.push_back(Vec2(0.01 * (u(rng) - 0.5), 0.01 * (u(rng) - 0.5)));
    f.angular_velocity.push_back(0.01 * (u(rng) - 0.5));
    f.glued.push_back(i < 200 ? -1 : i >= n - 200 ? 1 : 0);
  }
  std::uniform_int_distribution<std::int32_t> grain(0, std::int32_t(n) - 1);
  for (std::size_t k = 0; k < m; ++k) {
    FrameContact c;
    c.a = grain(rng);
    c.b = k % 50 == 0 ? kBottomWall : k % 50 == 1 ? kTopWall : (c.a + 1 + grain(rng) % 50) % 10000;
    c.feature = k % 7 == 0 ? 1 : 0;
    const double t = 6.283 * u(rng);
    c.normal = Vec2(std::cos(t), std::sin(t));
    c.point = f.position[std::size_t(c.a)] + 0.5 * c.normal;
    c.gap = -1e-4 * u(rng);
    c.fn = -std::log(1.0 - u(rng));
    c.ft = 0.4 * c.fn * (2.0 * u(rng) - 1.0);
    c.branch = (0.5 + u(rng)) * c.normal;
    f.contacts.push_back(c);
  }
  return f;
}

std::uintmax_t raw_bytes(const Frame& f) {
  const std::size_t n = f.grains(), m = f.contacts.size();
  return n * (2 + 1 + 2 + 1) * 8 + n + m * (4 + 4 + 1 + 3 * 16 + 3 * 8) + 7 * 8;
}

// Every chunked dataset of the file carries shuffle then deflate level 4.
herr_t check_filters(hid_t obj, const char* name, const H5O_info_t* info, void* data) {
  if (info->type != H5O_TYPE_DATASET) return 0;
  auto& checked = *static_cast<int*>(data);
  const hid_t d = H5Dopen2(obj, name, H5P_DEFAULT);
  const hid_t dcpl = H5Dget_create_plist(d);
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
    EXPECT_EQ(H5Pget_nfilters(dcpl), 2) << name;
    unsigned flags = 0, level = 0;
    std::size_t nvalues = 1;
    char fname[64];
    EXPECT_EQ(H5Pget_filter2(dcpl, 0, &flags, &nvalues, &level, sizeof fname, fname, nullptr),
              H5Z_FILTER_SHUFFLE)
        << name;
    nvalues = 1;
    EXPECT_EQ(H5Pget_filter2(dcpl, 1, &flags, &nvalues, &level, sizeof fname, fname, nullptr),
              H5Z_FILTER_DEFLATE)
        << name;
    EXPECT_EQ(level, 4u) << name;
    ++checked;
  } else {
    // Only the static and scalar datasets are not chunked: none of them can grow.
    const hid_t s = H5Dget_space(d);
    hsize_t dims[4], max[4];
    const int rank = H5Sget_simple_extent_dims(s, dims, max);
    for (int i = 0; i < rank; ++i)
      EXPECT_NE(max[i], H5S_UNLIMITED) << name << " can grow but is not chunked";
    H5Sclose(s);
  }
  H5Pclose(dcpl);
  H5Dclose(d);
  return 0;
}

TEST(ArchiveWriter, LargeFramesAreStoredCompressed) {
  TempDir dir;
  const auto path = dir / "large.h5";
  std::mt19937_64 rng(42);
  std::vector<Frame> frames;
  for (int k = 0; k < 5; ++k)
    frames.push_back(large_frame(1000 * (k + 1), rng));
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  {
    Writer w = Writer::create(path, hand_header());
    for (const Frame& f : frames)
      w.append_frame(f);
    w.finish();
  }
  const auto t1 = clock::now();
  const Reader r = Reader::open(path);
  std::vector<Frame> back;
  for (std::size_t k = 0; k < r.frame_count(); ++k)
    back.push_back(r.frame(k));
  const auto t2 = clock::now();
  ASSERT_EQ(back.size(), frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k)
    EXPECT_TRUE(same_frames(back[k], frames[k])) << "frame " << k;

  const std::uintmax_t size = std::filesystem::file_size(path);
  const std::uintmax_t raw = 5 * raw_bytes(frames[0]);
  EXPECT_LT(size, raw);
  const auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::printf(
      "[ archive ] 10000 grains, 20000 contacts: %.0f KiB/frame (raw %.0f KiB), write %.1f "
      "ms/frame, read %.1f ms/frame\n",
      double(size) / 5.0 / 1024.0, double(raw) / 5.0 / 1024.0, ms(t1 - t0) / 5.0,
      ms(t2 - t1) / 5.0);

  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  int checked = 0;
  H5Ovisit(f, H5_INDEX_NAME, H5_ITER_NATIVE, check_filters, &checked);
  H5Fclose(f);
  EXPECT_GT(checked, 30);  // frames, contacts and every series column
}

}  // namespace
}  // namespace granular::archive
