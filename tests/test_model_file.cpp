#include "corvid/model_file.hpp"

#include "corvid/file_io.hpp"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

using namespace corvid;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  const char* base = std::getenv("CORVID_TEST_TMP");
  fs::path dir = fs::path(base != nullptr ? base : "/tmp/corvid-test") / "model_file";
  fs::create_directories(dir);
  return dir / name;
}

SavedModel sample() {
  Rng rng(11);
  return {ForwardModel::random(8, rng), ModelMetadata{5000, 0.6375F, 1765670400}};
}
}  // namespace

TEST_CASE("model file round-trips bit for bit") {
  const SavedModel in = sample();
  const fs::path path = scratch("round.bin");
  REQUIRE(save_model(path.string(), in.model, in.metadata).ok());
  const auto out = load_model(path.string());
  REQUIRE(out.ok());
  CHECK(out->model == in.model);
  CHECK(out->metadata.sample_count == 5000);
  CHECK(out->metadata.validation_direction_accuracy == 0.6375F);
  CHECK(out->metadata.created_unix_s == 1765670400);
  CHECK(fs::file_size(path) == kModelHeaderSize + 4 * (8 * 22 + 8 + 8 * 8 + 8) + 4);
}

TEST_CASE("every truncation of a model file is refused") {
  const SavedModel in = sample();
  const auto bytes = serialize_model(in.model, in.metadata);
  for (std::size_t len = 0; len < bytes.size(); ++len) {
    const auto r = parse_model(bytes.data(), len, "m.bin");
    INFO("length " << len);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().rfind("model file m.bin: ", 0) == 0);
  }
}

TEST_CASE("every single-bit flip of a model file is refused") {
  const SavedModel in = sample();
  auto bytes = serialize_model(in.model, in.metadata);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      bytes[i] ^= static_cast<std::uint8_t>(1U << bit);
      const bool ok = parse_model(bytes.data(), bytes.size(), "m.bin").ok();
      bytes[i] ^= static_cast<std::uint8_t>(1U << bit);
      if (ok) FAIL("flip of bit " << bit << " in byte " << i << " was accepted");
    }
  }
  CHECK(parse_model(bytes.data(), bytes.size(), "m.bin").ok());
}

TEST_CASE("model file errors say what is wrong") {
  const SavedModel in = sample();
  auto bytes = serialize_model(in.model, in.metadata);

  auto magic = bytes;
  magic[0] = 'X';
  CHECK_THAT(parse_model(magic.data(), magic.size(), "m").error(), Catch::Contains("bad magic"));

  auto version = bytes;
  version[8] = 2;
  CHECK_THAT(parse_model(version.data(), version.size(), "m").error(),
             Catch::Contains("format version 2, this build reads version 1"));

  auto payload = bytes;
  payload[100] ^= 0x10;
  CHECK_THAT(parse_model(payload.data(), payload.size(), "m").error(), Catch::Contains("checksum mismatch"));

  CHECK_THAT(parse_model(bytes.data(), 60, "m").error(), Catch::Contains("truncated"));

  auto longer = bytes;
  longer.push_back(0);
  CHECK_THAT(parse_model(longer.data(), longer.size(), "m").error(), Catch::Contains("trailing data"));
}

TEST_CASE("loading names the missing file; a failed save keeps the old model") {
  const auto missing = load_model("/nonexistent/corvid/model.bin");
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error(), Catch::Contains("/nonexistent/corvid/model.bin") && Catch::Contains("No such file"));

  const SavedModel in = sample();
  const fs::path path = scratch("keep.bin");
  REQUIRE(save_model(path.string(), in.model, in.metadata).ok());
  ForwardModel bad = in.model;
  bad.hidden_bias()(0) = std::numeric_limits<float>::infinity();
  CHECK_FALSE(save_model(path.string(), bad, in.metadata).ok());
  const auto still = load_model(path.string());
  REQUIRE(still.ok());
  CHECK(still->model == in.model);

  CHECK_FALSE(save_model("/nonexistent/dir/model.bin", in.model, in.metadata).ok());
}

TEST_CASE("a corrupt file on disk is refused without touching it") {
  const SavedModel in = sample();
  const fs::path path = scratch("corrupt.bin");
  auto bytes = serialize_model(in.model, in.metadata);
  bytes[200] ^= 0xFF;
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  const auto r = load_model(path.string());
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error(), Catch::Contains(path.string()) && Catch::Contains("checksum"));
  CHECK(fs::file_size(path) == bytes.size());
}
