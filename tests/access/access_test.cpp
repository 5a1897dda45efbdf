// The security model's pieces (access/): the token table, the bearer header, the addresses a
// server may listen on without TLS and tokens, a client's token and CA from flags and files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

#include "access/channel.hpp"
#include "access/server_security.hpp"
#include "access/tokens.hpp"

namespace granular::access {
namespace {

const std::string kReader = "reader-0123456789abcdef";
const std::string kSubmitter = "submitter-0123456789abcdef";
const std::string kWorker = "worker-0123456789abcdef";

TEST(Tokens, AFileGivesEachTokenItsRole) {
  const TokenTable t =
      TokenTable::parse("# the lab's tokens\n\nreader " + kReader + "\r\n  submitter\t" +
                            kSubmitter + "\nworker " + kWorker + "\n",
                        "tokens.txt");
  EXPECT_EQ(t.size(), 3u);
  EXPECT_EQ(t.role_of(kReader), Role::Reader);
  EXPECT_EQ(t.role_of(kSubmitter), Role::Submitter);
  EXPECT_EQ(t.role_of(kWorker), Role::Worker);
  EXPECT_EQ(t.role_of(""), std::nullopt);
  EXPECT_EQ(t.role_of(kReader.substr(0, kReader.size() - 1)), std::nullopt);
  EXPECT_EQ(t.role_of(kReader + "x"), std::nullopt);
}

TEST(Tokens, ABadFileIsRefusedNamingTheLine) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"admin " + kReader, "t:1: the line does not start with a role"},
      {kReader + " reader", "t:1: the line does not start with a role"},
      {"reader " + kReader + "\xc3\xa9", "t:1: the token holds a byte that is not printable"},
      {"reader", "t:1: no token after the role"},
      {"\nreader short", "t:2: the token is 5 bytes, shorter than the minimum of 16"},
      {"reader " + kReader + " extra", "t:1: more than a role and a token"},
      {"reader " + kReader + "\nworker " + kReader, "t:2: a token given twice"},
      {"# nothing\n", "t: no token in the file"},
  };
  for (const auto& [text, message] : bad) {
    try {
      TokenTable::parse(text, "t");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find(kReader), std::string::npos) << "the token is shown";
    }
  }
  EXPECT_THROW(TokenTable::load("/nonexistent/tokens"), std::runtime_error);
}

TEST(Tokens, RolesAllowWhatTheySay) {
  EXPECT_TRUE(allows(Role::Reader, Role::Reader));
  EXPECT_TRUE(allows(Role::Submitter, Role::Reader));
  EXPECT_TRUE(allows(Role::Submitter, Role::Submitter));
  EXPECT_TRUE(allows(Role::Worker, Role::Worker));
  EXPECT_FALSE(allows(Role::Reader, Role::Submitter));
  EXPECT_FALSE(allows(Role::Reader, Role::Worker));
  EXPECT_FALSE(allows(Role::Worker, Role::Reader));
  EXPECT_FALSE(allows(Role::Submitter, Role::Worker));
  for (const Role r : {Role::Reader, Role::Submitter, Role::Worker})
    EXPECT_EQ(role_from_name(role_name(r)), r);
  EXPECT_EQ(role_from_name("Reader"), std::nullopt);
}

TEST(Tokens, TheBearerHeaderIsRead) {
  EXPECT_EQ(bearer_token("Bearer abc"), "abc");
  EXPECT_EQ(bearer_token("bearer   abc"), "abc");
  EXPECT_EQ(bearer_token("Basic abc"), std::nullopt);
  EXPECT_EQ(bearer_token("Bearer "), std::nullopt);
  EXPECT_EQ(bearer_token("abc"), std::nullopt);
}

TEST(ServerSecurity, BeyondLoopbackNeedsTlsAndTokensUnlessInsecure) {
  for (const char* a : {"127.0.0.1:50051", "127.1.2.3:0", "localhost:1", "[::1]:50051"})
    EXPECT_TRUE(is_loopback(a)) << a;
  for (const char* a : {"0.0.0.0:50051", "[::]:50051", "10.0.0.5:1", "example.org:443",
                        "127.corp.example:1", "127.0.0.1.example.org:1", "127:1"})
    EXPECT_FALSE(is_loopback(a)) << a;
  EXPECT_EQ(refusal_to_listen("127.0.0.1:1", false, false, false), "");
  EXPECT_EQ(refusal_to_listen("0.0.0.0:1", true, true, false), "");
  EXPECT_EQ(refusal_to_listen("0.0.0.0:1", false, false, true), "");
  EXPECT_NE(refusal_to_listen("0.0.0.0:1", false, true, false).find("needs TLS"),
            std::string::npos);
  EXPECT_NE(refusal_to_listen("0.0.0.0:1", true, false, false).find("needs tokens"),
            std::string::npos);
  EXPECT_NE(refusal_to_listen("0.0.0.0:1", false, false, false).find("--insecure"),
            std::string::npos);
  EXPECT_THROW(server_credentials("cert.pem", ""), std::runtime_error);
  EXPECT_THROW(server_credentials("/nonexistent/cert.pem", "/nonexistent/key.pem"),
               std::runtime_error);
  EXPECT_NE(server_credentials("", ""), nullptr);
}

// Every program (the CLI, the worker, the dashboard) dials the address this gives.
TEST(ServerAddress, TheFlagThenTheEnvironmentThenTheDefault) {
  EXPECT_EQ(resolve_server(std::string("flag:1"), "env:2"), "flag:1");
  EXPECT_EQ(resolve_server(std::string(), "env:2"), "env:2");
  EXPECT_EQ(resolve_server(std::nullopt, "env:2"), "env:2");
  EXPECT_EQ(resolve_server(std::nullopt, ""), std::string(kDefaultServer));
  EXPECT_EQ(resolve_server(std::nullopt, nullptr), "127.0.0.1:50051");
  // Targets gRPC reads itself pass as they are.
  EXPECT_EQ(resolve_server(std::string("unix:/run/granular.sock"), nullptr),
            "unix:/run/granular.sock");
  EXPECT_EQ(resolve_server(std::string("dns:///head01:50051"), nullptr), "dns:///head01:50051");
  EXPECT_EQ(resolve_server(std::string("[::1]:65535"), nullptr), "[::1]:65535");
}

TEST(ServerAddress, APortOutOfRangeIsRefusedNamingWhereItCameFrom) {
  const auto message = [](const std::optional<std::string>& flag, const char* env) {
    try {
      resolve_server(flag, env);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(message(std::string("127.0.0.1:99999"), nullptr),
            "--server 127.0.0.1:99999: port 99999 is not in 1..65535");
  EXPECT_EQ(message(std::nullopt, "head01:0"),
            "GRANULAR_SERVER head01:0: port 0 is not in 1..65535");
  EXPECT_EQ(message(std::string("h:1234567"), nullptr),
            "--server h:1234567: port 1234567 is not in 1..65535");
}

TEST(ClientSecurity, TheTokenAndCaComeFromFlagsThenTheEnvironment) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("granular-access-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string token_file = (dir / "token").string(), ca = (dir / "ca.pem").string(),
                    not_pem = (dir / "ca.txt").string();
  std::ofstream(token_file) << "  " << kSubmitter << " \n";
  std::ofstream(ca) << "-----BEGIN CERTIFICATE-----\nMIIB\n-----END CERTIFICATE-----\n";
  std::ofstream(not_pem) << "hello\n";
  unsetenv(kTokenEnv);
  unsetenv(kTokenFileEnv);
  unsetenv(kTlsCaEnv);
  EXPECT_EQ(client_security("", "").token, "");
  EXPECT_EQ(client_security("", "").ca_pem, "");
  EXPECT_EQ(client_security(token_file, "").token, kSubmitter);
  EXPECT_NE(client_security("", ca).ca_pem.find("BEGIN CERTIFICATE"), std::string::npos);
  setenv(kTokenEnv, kReader.c_str(), 1);
  EXPECT_EQ(client_security("", "").token, kReader);
  EXPECT_EQ(client_security(token_file, "").token, kSubmitter);  // the flag first
  setenv(kTokenFileEnv, token_file.c_str(), 1);
  EXPECT_EQ(client_security("", "").token, kSubmitter);  // the file before the token
  setenv(kTlsCaEnv, ca.c_str(), 1);
  EXPECT_FALSE(client_security("", "").ca_pem.empty());
  unsetenv(kTokenEnv);
  unsetenv(kTokenFileEnv);
  unsetenv(kTlsCaEnv);
  EXPECT_THROW(client_security((dir / "missing").string(), ""), std::runtime_error);
  // A token in the clear: to loopback only.
  ClientSecurity clear;
  clear.token = kReader;
  EXPECT_NE(make_channel("127.0.0.1:50051", clear, grpc::ChannelArguments()), nullptr);
  EXPECT_THROW(make_channel("head01:50051", clear, grpc::ChannelArguments()), std::runtime_error);
  clear.token.clear();
  EXPECT_NE(make_channel("head01:50051", clear, grpc::ChannelArguments()), nullptr);
  EXPECT_THROW(client_security("", not_pem), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace granular::access
