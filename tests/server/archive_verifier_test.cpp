// The child-process archive check (server/archive_verifier.hpp): the summary comes back from
// the real program; a refusal, a crash or an answer that is not a summary refuse the file
// (ArchiveError, naming why); a check out of time is Unavailable (the upload may come again).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "server/archive_verifier.hpp"
#include "server/rpc_status.hpp"
#include "tests/support/archive_fixtures.hpp"

namespace granular::server {
namespace {

using archive::testing::archive_error;
using archive::testing::contains;
using archive::testing::hand_frame;
using archive::testing::hand_header;
using archive::testing::TempDir;

// A stand-in for the program: a shell script doing `body`.
std::filesystem::path script(const TempDir& dir, const std::string& body) {
  const auto path = dir / "checker.sh";
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  ::chmod(path.c_str(), 0755);
  return path;
}

TEST(ArchiveVerifier, TheRealProgramSummarisesASoundArchiveAndRefusesGarbage) {
  TempDir dir;
  const auto archive = dir / "run.h5";
  {
    archive::Writer w = archive::Writer::create(archive, hand_header());
    w.append_frame(hand_frame(10, 5));
  }
  const ArchiveVerifier verify =
      child_process_verifier(GRANULAR_SERVER_BIN, std::chrono::seconds(30));
  const archive::ArchiveSummary s = verify(archive);
  EXPECT_EQ(s.header.params_hash, hand_header().params_hash);
  EXPECT_EQ(s.header.params_text, hand_header().params_text);  // 100 kB: the pipe is drained
  // Every header field crosses, as archive::verify gives it (the server compares them).
  const archive::ArchiveHeader& h = s.header;
  const archive::ArchiveHeader want = hand_header();
  EXPECT_EQ(h.software_version, want.software_version);
  EXPECT_EQ(h.study_json, want.study_json);  // UTF-8 beyond ASCII
  EXPECT_EQ(h.run_name, want.run_name);
  EXPECT_EQ(h.particles, want.particles);
  EXPECT_EQ(h.size_span, want.size_span);
  EXPECT_EQ(h.seed, want.seed);  // the largest uint64
  EXPECT_EQ(h.shape_case, want.shape_case);
  EXPECT_EQ(s.frames, 1u);
  EXPECT_EQ(s.grains, 4u);
  EXPECT_FALSE(s.complete);

  const auto junk = dir / "junk.h5";
  std::ofstream(junk) << std::string(5000, 'x');
  const std::string msg = archive_error([&] { verify(junk); });
  EXPECT_TRUE(contains(msg, junk.string())) << msg;
  EXPECT_TRUE(contains(msg, "not an HDF5 file")) << msg;
}

TEST(ArchiveVerifier, ACrashOrNoSummaryRefusesTheFileAndAHangIsUnavailable) {
  TempDir dir;
  const auto file = dir / "any.h5";
  std::ofstream(file) << "x";
  const auto crash = child_process_verifier(script(dir, "kill -SEGV $$"), std::chrono::seconds(5));
  std::string msg = archive_error([&] { crash(file); });
  EXPECT_TRUE(contains(msg, "killed by signal 11")) << msg;

  // Out of time: not the file's fault (a loaded server), so the upload may come again.
  TempDir hang_dir;
  const auto hang =
      child_process_verifier(script(hang_dir, "exec sleep 60"), std::chrono::seconds(1));
  const auto start = std::chrono::steady_clock::now();
  try {
    hang(file);
    ADD_FAILURE() << "a hanging check passed";
  } catch (const Unavailable& e) {
    EXPECT_TRUE(contains(e.what(), "took longer than 1 s")) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30)) << "not killed";
  TempDir alarm_dir;
  const auto alarm =
      child_process_verifier(script(alarm_dir, "kill -ALRM $$"), std::chrono::seconds(5));
  EXPECT_THROW(alarm(file), Unavailable) << "the child's own time limit is a timeout too";

  TempDir talk_dir;
  const auto talk =
      child_process_verifier(script(talk_dir, "echo hello; exit 3"), std::chrono::seconds(5));
  msg = archive_error([&] { talk(file); });
  EXPECT_TRUE(contains(msg, "ended with status 3 and no summary")) << msg;

  TempDir partial_dir;
  const auto partial = child_process_verifier(script(partial_dir, "echo '{\"params_hash\": 1}'"),
                                              std::chrono::seconds(5));
  msg = archive_error([&] { partial(file); });
  EXPECT_TRUE(contains(msg, "summary is malformed")) << msg;
}

}  // namespace
}  // namespace granular::server
