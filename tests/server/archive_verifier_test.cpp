// The child-process archive check (server/archive_verifier.hpp): the summary comes back from
// the real program; a refusal, a crash, a hang or an answer that is not a summary refuse the
// file, naming why, and never reach the caller as anything but ArchiveError.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "server/archive_verifier.hpp"
#include "tests/support/archive_fixtures.hpp"

namespace granular::server {
namespace {

using archive::testing::archive_error;
using archive::testing::hand_frame;
using archive::testing::hand_header;
using archive::testing::TempDir;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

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
  EXPECT_EQ(s.frames, 1u);
  EXPECT_EQ(s.grains, 4u);
  EXPECT_FALSE(s.complete);

  const auto junk = dir / "junk.h5";
  std::ofstream(junk) << std::string(5000, 'x');
  const std::string msg = archive_error([&] { verify(junk); });
  EXPECT_TRUE(contains(msg, junk.string())) << msg;
  EXPECT_TRUE(contains(msg, "not an HDF5 file")) << msg;
}

TEST(ArchiveVerifier, ACrashAHangOrNoSummaryRefusesTheFile) {
  TempDir dir;
  const auto file = dir / "any.h5";
  std::ofstream(file) << "x";
  const auto crash = child_process_verifier(script(dir, "kill -SEGV $$"), std::chrono::seconds(5));
  std::string msg = archive_error([&] { crash(file); });
  EXPECT_TRUE(contains(msg, "killed by signal 11")) << msg;

  TempDir hang_dir;
  const auto hang =
      child_process_verifier(script(hang_dir, "exec sleep 60"), std::chrono::seconds(1));
  const auto start = std::chrono::steady_clock::now();
  msg = archive_error([&] { hang(file); });
  EXPECT_TRUE(contains(msg, "took longer than 1 s")) << msg;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30)) << "not killed";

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
