// Input crafted to hurt the service, and the small ways the service or the CLI misled: a
// deeply nested study text, a second listening port, page sizes above the limit, bytes that are
// not UTF-8, terminal control sequences in names, a port beyond 65535, a CSV header before an
// error.
#include <dirent.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <set>
#include <sstream>

#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

class HostileInputTest : public ServiceTest {};

// Peak resident memory of a process, in kB (0 when unreadable).
std::size_t peak_rss_kb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.starts_with("VmHWM:")) return std::stoul(line.substr(6));
  return 0;
}

// The TCP ports a process listens on: its socket inodes matched with /proc/net/tcp{,6}.
std::set<int> listening_ports(pid_t pid) {
  std::set<std::string> inodes;
  const std::string fd_dir = "/proc/" + std::to_string(pid) + "/fd";
  if (DIR* d = opendir(fd_dir.c_str())) {
    while (dirent* e = readdir(d)) {
      char target[256];
      const std::string link = fd_dir + "/" + e->d_name;
      const ssize_t n = readlink(link.c_str(), target, sizeof target - 1);
      if (n <= 0) continue;
      const std::string t(target, static_cast<std::size_t>(n));
      if (t.starts_with("socket:[")) inodes.insert(t.substr(8, t.size() - 9));
    }
    closedir(d);
  }
  std::set<int> ports;
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
      fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
          timeout >> inode;
      if (state != "0A" || inodes.count(inode) == 0) continue;  // 0A: LISTEN
      ports.insert(std::stoi(local.substr(local.rfind(':') + 1), nullptr, 16));
    }
  }
  return ports;
}

// The pid of the test's server: the granular-server process whose command line names its
// data folder.
pid_t server_pid(const Server& server) {
  DIR* d = opendir("/proc");
  pid_t found = -1;
  while (dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream cmd("/proc/" + name + "/cmdline");
    const std::string args((std::istreambuf_iterator<char>(cmd)), std::istreambuf_iterator<char>());
    if (args.find(server.data().string()) != std::string::npos &&
        args.find("granular-server") != std::string::npos)
      found = std::stoi(name);
  }
  closedir(d);
  return found;
}

// `--listen 127.0.0.1:0` once bound a second free port, never reported, serving the whole API.
TEST_F(HostileInputTest, TheServerListensOnTheReportedPortOnly) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const pid_t pid = server_pid(server());
  ASSERT_GT(pid, 0);
  EXPECT_EQ(listening_ports(pid), std::set<int>{server().port()});
}

// 400 000 nested brackets (800 KB, under the 1 MiB study limit) once drove the server to 24 GB.
TEST_F(HostileInputTest, ADeeplyNestedStudyIsRefusedWithoutMemoryGrowth) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  std::string text = R"({"case":"A","sizeSpans":)";
  text.append(400000, '[');
  text.append(400000, ']');
  text += "}";
  auto stub = server().studies();
  v1::SubmitStudyRequest req;
  req.set_study_json(text);
  req.set_request_id("deep");
  v1::SubmitStudyResponse resp;
  const grpc::Status s = stub->SubmitStudy(call_context().get(), req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
  EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{"study_json"});
  EXPECT_NE(s.error_message().find("nested deeper than the limit of 32 levels"), std::string::npos)
      << s.error_message();
  // And a list nested once, which protobuf read as "no size spans".
  req.set_study_json(R"({"case":"A","sizeSpans":[[]]})");
  req.set_request_id("nested-once");
  const grpc::Status once = stub->SubmitStudy(call_context().get(), req, &resp);
  EXPECT_EQ(once.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << once.error_message();
  EXPECT_EQ(bad_request_fields(once), std::vector<std::string>{"study.size_spans[0]"});
  // Still answering, and small.
  v1::ListStudiesRequest list;
  v1::ListStudiesResponse studies;
  EXPECT_TRUE(stub->ListStudies(call_context().get(), list, &studies).ok());
  EXPECT_EQ(studies.studies_size(), 0);
  const pid_t pid = server_pid(server());
  ASSERT_GT(pid, 0);
  EXPECT_LT(peak_rss_kb(pid), 300u * 1024) << "the server's peak memory, kB";
}

TEST_F(HostileInputTest, PageSizesAboveTheLimitAreRefusedNamingIt) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  auto stub = server().studies();
  {
    v1::ListStudiesRequest req;
    req.set_page_size(1001);
    v1::ListStudiesResponse resp;
    const grpc::Status s = stub->ListStudies(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(bad_request_fields(s), std::vector<std::string>{"page_size"});
    EXPECT_NE(s.error_message().find("above the limit of 1000"), std::string::npos)
        << s.error_message();
    req.set_page_size(1000);
    EXPECT_TRUE(stub->ListStudies(call_context().get(), req, &resp).ok());
  }
  {
    v1::GetSeriesRequest req;
    req.set_run_id("run-00000000deadbeef");
    req.set_page_size(100001);
    v1::GetSeriesResponse resp;
    const grpc::Status s = stub->GetSeries(call_context().get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_NE(s.error_message().find("above the limit of 100000"), std::string::npos)
        << s.error_message();
  }
}

// A study file that is not UTF-8: gRPC answers such a string field with a bare INTERNAL (and
// the CLI used to suggest a retry); the CLI now names the byte and sends nothing.
TEST_F(HostileInputTest, AStudyFileThatIsNotUtf8IsRefusedByTheCliNamingTheByte) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const fs::path bad =
      write_study("latin1", "{\"case\":\"A\",\"sizeSpans\":[0.5],\"name\":\"caf\xe9\"}");
  const CliResult r = cli({"submit", bad.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("not UTF-8 at byte 41"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("retry"), std::string::npos) << r.err;
  EXPECT_EQ(query_db(server().db_path(), "SELECT id FROM studies").size(), 0u);
  // Sent by another client anyway: gRPC refuses the request before the service sees it.
  auto stub = server().studies();
  v1::SubmitStudyRequest req;
  req.set_study_json(read_text(bad));
  req.set_request_id("latin1");
  v1::SubmitStudyResponse resp;
  const grpc::Status s = stub->SubmitStudy(call_context().get(), req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INTERNAL) << s.error_message();  // docs/service.md
  EXPECT_EQ(query_db(server().db_path(), "SELECT id FROM studies").size(), 0u);
}

// Control characters in a study's name are shown, not obeyed, wherever the CLI prints them.
TEST_F(HostileInputTest, TheCliShowsControlCharactersInNamesInsteadOfSendingThem) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const std::string hostile = "x\\u001b]0;owned\\u0007\\u001b[2J\\u009b31m";
  const fs::path study = write_study(
      "hostile", R"({"name":")" + hostile + R"(","case":"A","sizeSpans":[0.0],"particles":60,
                   "targetStrain":0.01})");
  const CliResult submitted = cli({"submit", study.string()});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const std::size_t at = submitted.out.find("st-");
  ASSERT_NE(at, std::string::npos) << submitted.out;
  const std::string id =
      submitted.out.substr(at, submitted.out.find_first_not_of("st-0123456789abcdef", at) - at);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"list"}, std::vector<std::string>{"show", id}}) {
    const CliResult r = cli(args);
    SCOPED_TRACE(testing::PrintToString(args));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const std::string all = r.out + r.err;
    EXPECT_EQ(all.find('\x1b'), std::string::npos) << all;
    EXPECT_EQ(all.find('\x07'), std::string::npos) << all;
    EXPECT_EQ(all.find("\xc2\x9b"), std::string::npos) << all;
    EXPECT_NE(all.find("x\\x1b]0;owned\\x07\\x1b[2J\\u009b31m"), std::string::npos) << all;
  }
}

TEST_F(HostileInputTest, AServerPortBeyond65535IsRefusedNotWrapped) {
  for (const char* address : {"127.0.0.1:99999", "127.0.0.1:0", "localhost:65536"}) {
    SCOPED_TRACE(address);
    Process p(std::string("cli-port-") + std::to_string(std::strlen(address)) + address[10],
              {GRANULAR_CLIENT_BIN, "--server", address, "list"}, dir());
    const auto status = p.wait_exit(30s);
    ASSERT_TRUE(status);
    EXPECT_EQ(*status, 2);
    const std::string err = read_text(p.stderr_path());
    EXPECT_NE(err.find("is not in 1..65535"), std::string::npos) << err;
  }
}

TEST_F(HostileInputTest, SeriesOfAnUnknownRunWritesNoCsvHeader) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  const CliResult r = cli({"series", "run-00000000deadbeef"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace granular::integration

namespace granular::integration {
namespace {

// A large study's SubmitStudy reply holds its first 1000 runs and the count, so it stays
// under gRPC's default 4 MiB limit (25 000 runs once did not); ListRuns pages through all.
TEST_F(HostileInputTest, ALargeStudysSubmitReplyHoldsTheFirstRunsAndTheCount) {
  ASSERT_NO_FATAL_FAILURE(start_server());
  std::string seeds;
  for (int s = 1; s <= 2500; ++s) {
    if (s > 1) seeds += ',';
    seeds += std::to_string(s);
  }
  const v1::SubmitStudyResponse r =
      submit(R"({"name":"large","case":"A","sizeSpans":[0.0],"lambdaMax":1,"particles":60,)"
             R"("targetStrain":0.05,"seeds":[)" +
                 seeds + "]}",
             "large-1");
  EXPECT_EQ(r.run_count(), 2500);
  ASSERT_EQ(r.runs_size(), 1000);
  EXPECT_EQ(r.runs(0).name(), "A-S0.000-seed1");
  EXPECT_EQ(r.runs(999).name(), "A-S0.000-seed1000");
  EXPECT_EQ(list_runs(r.study().id()).size(), 2500u);
  const CliResult cancel = cli({"cancel", r.study().id()});
  EXPECT_EQ(cancel.exit_code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("2500 cancelled"), std::string::npos) << cancel.out;
}

}  // namespace
}  // namespace granular::integration
