// The server address and the deadline of unary calls (client/connection.hpp).
#include <gtest/gtest.h>

#include <chrono>

#include "client/connection.hpp"

namespace granular::client {
namespace {

TEST(ClientConnection, FlagWinsOverEnvironmentAndDefault) {
  EXPECT_EQ(resolve_address(std::string("flag:1"), "env:2"), "flag:1");
  EXPECT_EQ(resolve_address(std::string("flag:1"), nullptr), "flag:1");
}

TEST(ClientConnection, EnvironmentWinsOverDefault) {
  EXPECT_EQ(resolve_address(std::nullopt, "env:2"), "env:2");
}

TEST(ClientConnection, DefaultWhenNeitherIsGivenOrBothAreEmpty) {
  EXPECT_EQ(resolve_address(std::nullopt, nullptr), "127.0.0.1:50051");
  EXPECT_EQ(resolve_address(std::nullopt, ""), "127.0.0.1:50051");
  EXPECT_EQ(resolve_address(std::string(), ""), "127.0.0.1:50051");
  EXPECT_EQ(resolve_address(std::string(), "env:2"), "env:2");
}

TEST(ClientConnection, UnaryCallsGetTheTimeoutAsDeadline) {
  const Connection c("127.0.0.1:1", std::chrono::milliseconds(2500));
  EXPECT_EQ(c.address(), "127.0.0.1:1");
  grpc::ClientContext context;
  const auto before = std::chrono::system_clock::now();
  c.prepare_unary(context);
  const auto after = std::chrono::system_clock::now();
  EXPECT_GE(context.deadline(), before + std::chrono::milliseconds(2500));
  EXPECT_LE(context.deadline(), after + std::chrono::milliseconds(2500));
}

}  // namespace
}  // namespace granular::client
