// SHA-256 against the FIPS 180-4 examples and against sha256sum on a real file.
#include "lsre/models/sha256.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace lsre::models {
namespace {

std::string hash_of(const std::string& text) {
  return sha256_hex({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
}

TEST(Sha256, MatchesTheStandardsExamples) {
  EXPECT_EQ(hash_of(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(hash_of("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(hash_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(hash_of(std::string(1'000'000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, AgreesWithSha256sumOnAFile) {
  const std::string path = testing::TempDir() + "/lsre_sha256_test.bin";
  {
    std::ofstream file(path, std::ios::binary);
    for (int i = 0; i < 200'000; ++i) file.put(static_cast<char>((i * 7919) & 0xFF));
  }
  std::FILE* pipe = popen(("sha256sum " + path).c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char expected[65] = {};
  ASSERT_EQ(std::fread(expected, 1, 64, pipe), 64U);
  pclose(pipe);
  EXPECT_EQ(sha256_of_file(path), std::string(expected));
  std::remove(path.c_str());
  EXPECT_THROW((void)sha256_of_file("/nonexistent/model.safetensors"), std::runtime_error);
}

}  // namespace
}  // namespace lsre::models
