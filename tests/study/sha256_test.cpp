// SHA-256: the known digests of FIPS 180-2, and the same digest whichever way the bytes arrive.
#include "study/sha256.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace granular {
namespace {

TEST(Sha256, KnownDigests) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, PiecesAndFilesMatchOneShot) {
  std::mt19937 rng(7);
  std::string bytes(3'000'001, '\0');
  for (char& c : bytes)
    c = static_cast<char>(rng());
  Sha256 pieces;
  for (std::size_t at = 0; at < bytes.size(); at += 65'537)
    pieces.update(std::string_view(bytes).substr(at, 65'537));
  const std::string expected = sha256_hex(bytes);
  EXPECT_EQ(pieces.finish(), expected);
  EXPECT_THROW(pieces.finish(), std::logic_error);

  const auto path = std::filesystem::temp_directory_path() / "granular-sha256-test.bin";
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(sha256_file(path), expected);
  std::filesystem::remove(path);
  EXPECT_THROW(sha256_file(path), std::runtime_error);
}

}  // namespace
}  // namespace granular
