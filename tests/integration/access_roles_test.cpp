// Who may call what (access/, server/access_check.hpp, docs/service.md "Security"), end to end:
// every method of both services without a token, with a token of the wrong role and with the
// right one; a study run over TLS with the three roles; the addresses a server refuses to
// listen on without TLS and tokens.
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <map>
#include <mutex>

#include "access/channel.hpp"
#include "tests/integration/support/harness.hpp"

namespace granular::integration {
namespace {

const std::string kReader = "reader-token-0123456789abcdef";
const std::string kSubmitter = "submitter-token-0123456789abcdef";
const std::string kWorker = "worker-token-0123456789abcdef";

class AccessTest : public ServiceTest {
 protected:
  fs::path write_tokens() {
    const fs::path path = dir() / "tokens";
    write_text(path, "# test tokens\nreader " + kReader + "\nsubmitter " + kSubmitter +
                         "\nworker " + kWorker + "\n");
    return path;
  }
  fs::path write_token(const std::string& name, const std::string& token) {
    const fs::path path = dir() / name;
    write_text(path, token + "\n");
    return path;
  }
};

// One call through the generic stub with an empty request: its status.
grpc::Status call(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                  const std::string& token) {
  grpc::GenericStub generic(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + 15s);
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
  grpc::ByteBuffer request, response;
  grpc::Slice empty("", 0);
  request = grpc::ByteBuffer(&empty, 1);
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  grpc::Status status;
  generic.UnaryCall(&ctx, method, grpc::StubOptions(), &request, &response, [&](grpc::Status s) {
    std::lock_guard lock(mutex);
    status = std::move(s);
    done = true;
    done_cv.notify_one();
  });
  std::unique_lock lock(mutex);
  if (!done_cv.wait_for(lock, 20s, [&] { return done; }))
    return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "no answer");
  return status;
}

bool auth_error(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
         s.error_code() == grpc::StatusCode::PERMISSION_DENIED;
}

// The role each method needs, written here independently of the server's code, and checked
// to cover every method the two services have.
TEST_F(AccessTest, EveryMethodRefusesNoTokenAndTheWrongRoleAndTakesTheRightOne) {
  ServerOptions options;
  options.extra_args = {"--tokens", write_tokens().string()};
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  const std::map<std::string, std::vector<std::string>> allowed = {
      {"StudyService/SubmitStudy", {kSubmitter}},
      {"StudyService/CancelStudy", {kSubmitter}},
      {"StudyService/GetStudy", {kReader, kSubmitter}},
      {"StudyService/ListStudies", {kReader, kSubmitter}},
      {"StudyService/GetRun", {kReader, kSubmitter}},
      {"StudyService/ListRuns", {kReader, kSubmitter}},
      {"StudyService/WatchStudy", {kReader, kSubmitter}},
      {"StudyService/GetResults", {kReader, kSubmitter}},
      {"StudyService/GetSeries", {kReader, kSubmitter}},
      {"StudyService/QueryFrame", {kReader, kSubmitter}},
      {"StudyService/GetPicture", {kReader, kSubmitter}},
      {"WorkerService/RegisterWorker", {kWorker}},
      {"WorkerService/ClaimRun", {kWorker}},
      {"WorkerService/Heartbeat", {kWorker}},
      {"WorkerService/ReportMetrics", {kWorker}},
      {"WorkerService/UploadArtifact", {kWorker}},
      {"WorkerService/DownloadArtifact", {kReader, kSubmitter, kWorker}},
      {"WorkerService/CompleteRun", {kWorker}},
      {"WorkerService/FailRun", {kWorker}},
  };
  std::size_t methods = 0;
  for (const char* service : {"granular.v1.StudyService", "granular.v1.WorkerService"}) {
    const auto* d = google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(service);
    ASSERT_NE(d, nullptr) << service;
    for (int i = 0; i < d->method_count(); ++i) {
      const std::string key = d->name() + "/" + d->method(i)->name();
      ASSERT_TRUE(allowed.count(key)) << key << " has no role in this test: add it";
      ++methods;
    }
  }
  EXPECT_EQ(methods, allowed.size());

  const auto channel = server().channel();
  for (const auto& [key, tokens] : allowed) {
    SCOPED_TRACE(key);
    const std::string method = "/granular.v1." + key;
    const grpc::Status none = call(channel, method, "");
    EXPECT_EQ(none.error_code(), grpc::StatusCode::UNAUTHENTICATED) << none.error_message();
    const grpc::Status unknown = call(channel, method, "not-a-token-of-this-server");
    EXPECT_EQ(unknown.error_code(), grpc::StatusCode::UNAUTHENTICATED) << unknown.error_message();
    for (const std::string& token : {kReader, kSubmitter, kWorker}) {
      const bool ok = std::find(tokens.begin(), tokens.end(), token) != tokens.end();
      const grpc::Status s = call(channel, method, token);
      if (ok) {
        EXPECT_FALSE(auth_error(s)) << token << ": " << s.error_message();
      } else {
        EXPECT_EQ(s.error_code(), grpc::StatusCode::PERMISSION_DENIED)
            << token << ": " << s.error_message();
        EXPECT_NE(s.error_message().find("needs a"), std::string::npos) << s.error_message();
      }
    }
  }
  // Health stays open: a load balancer has no token.
  const grpc::Status health = call(channel, "/grpc.health.v1.Health/Check", "");
  EXPECT_TRUE(health.ok()) << health.error_message();
}

// A study over TLS: the worker with its worker token, the submitter submits and watches, a
// reader reads the results but may not submit; a client without the CA cannot connect.
TEST_F(AccessTest, AStudyRunsOverTlsWithTheThreeRoles) {
  if (std::system("command -v openssl > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "openssl is not installed (deploy/install-deps.sh installs it)";
  const fs::path cert = dir() / "cert.pem", key = dir() / "key.pem";
  const std::string make_cert =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=localhost -addext "
      "subjectAltName=IP:127.0.0.1,DNS:localhost -keyout " +
      key.string() + " -out " + cert.string() + " > " + (dir() / "openssl.log").string() + " 2>&1";
  ASSERT_EQ(std::system(make_cert.c_str()), 0) << read_text(dir() / "openssl.log");
  ServerOptions options;
  options.extra_args = {
      "--tokens", write_tokens().string(), "--tls-cert", cert.string(), "--tls-key", key.string()};
  ASSERT_NO_FATAL_FAILURE(start_server(options));
  EXPECT_NE(server().log().find("security: TLS, 3 token(s)"), std::string::npos) << server().log();

  const std::string submitter = write_token("submitter.token", kSubmitter).string();
  const std::string reader = write_token("reader.token", kReader).string();
  const std::string worker = write_token("worker.token", kWorker).string();
  start_worker("w1", {"--token-file", worker, "--tls-ca", cert.string()});

  const fs::path study = write_study("tls", tiny_study("over tls", "[0.0]"));
  const CliResult denied =
      cli({"--token-file", reader, "--tls-ca", cert.string(), "submit", study.string()});
  EXPECT_EQ(denied.exit_code, 4) << denied.err;
  EXPECT_NE(denied.err.find("PERMISSION_DENIED"), std::string::npos) << denied.err;

  const CliResult submitted =
      cli({"--token-file", submitter, "--tls-ca", cert.string(), "submit", study.string()});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const std::size_t at = submitted.out.find("st-");
  ASSERT_NE(at, std::string::npos) << submitted.out;
  const std::string id =
      submitted.out.substr(at, submitted.out.find_first_not_of("st-0123456789abcdef", at) - at);

  const CliResult watched =
      cli({"--token-file", submitter, "--tls-ca", cert.string(), "watch", id, "--plain"}, 240s);
  EXPECT_EQ(watched.exit_code, 0) << watched.err;
  const CliResult results =
      cli({"--token-file", reader, "--tls-ca", cert.string(), "results", id, "--csv"});
  EXPECT_EQ(results.exit_code, 0) << results.err;
  EXPECT_EQ(std::count(results.out.begin(), results.out.end(), '\n'), 2) << results.out;

  // No CA: the client cannot check the server, so it cannot talk to it. No token: refused.
  const CliResult plain = cli({"--token-file", reader, "list"});
  EXPECT_NE(plain.exit_code, 0);
  EXPECT_NE(plain.err.find("UNAVAILABLE"), std::string::npos) << plain.err;
  const CliResult anonymous = cli({"--tls-ca", cert.string(), "list"});
  EXPECT_EQ(anonymous.exit_code, 4) << anonymous.err;
  EXPECT_NE(anonymous.err.find("UNAUTHENTICATED"), std::string::npos) << anonymous.err;
}

// Beyond loopback the server needs TLS and tokens, or --insecure said out loud.
TEST_F(AccessTest, BeyondLoopbackTheServerNeedsTlsAndTokensOrInsecure) {
  Process refused(
      "server-any",
      {GRANULAR_SERVER_BIN, "--listen", "0.0.0.0:0", "--data", (dir() / "data-any").string()},
      dir());
  const auto status = refused.wait_exit(30s);
  ASSERT_TRUE(status);
  EXPECT_EQ(*status, 2);
  EXPECT_NE(refused.output().find("needs TLS (--tls-cert, --tls-key) and tokens (--tokens)"),
            std::string::npos)
      << refused.output();

  const fs::path port_file = dir() / "insecure-port";
  Process insecure("server-insecure",
                   {GRANULAR_SERVER_BIN, "--listen", "0.0.0.0:0", "--insecure", "--port-file",
                    port_file.string(), "--data", (dir() / "data-insecure").string()},
                   dir());
  EXPECT_TRUE(eventually([&] { return !read_text(port_file).empty(); }, 30s)) << insecure.output();
  EXPECT_TRUE(insecure.running());
}

}  // namespace
}  // namespace granular::integration
