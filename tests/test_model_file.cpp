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

struct Sample {
  ForwardModel model;
  ModelMetadata metadata;
};

Sample sample() {
  Rng rng(11);
  return {ForwardModel::random(8, rng), ModelMetadata{5000, 0.6375F, 1765670400}};
}

// Three small members: a version 2 file.
ForwardEnsemble sample_ensemble() {
  Rng rng(12);
  ForwardEnsemble e;
  for (int k = 0; k < 3; ++k) e.add(ForwardModel::random(2, rng));
  return e;
}

// Both layouts, for the checks every file must pass.
std::vector<std::vector<std::uint8_t>> both_versions() {
  const Sample in = sample();
  return {serialize_model(in.model, in.metadata), serialize_model(sample_ensemble(), in.metadata)};
}
}  // namespace

TEST_CASE("model file round-trips bit for bit") {
  const Sample in = sample();
  const fs::path path = scratch("round.bin");
  REQUIRE(save_model(path.string(), in.model, in.metadata).ok());
  const auto out = load_model(path.string());
  REQUIRE(out.ok());
  CHECK(out->ensemble.size() == 1);
  CHECK(out->ensemble.member(0) == in.model);
  CHECK(out->metadata.sample_count == 5000);
  CHECK(out->metadata.validation_direction_accuracy == 0.6375F);
  CHECK(out->metadata.created_unix_s == 1765670400);
  CHECK(fs::file_size(path) == kModelHeaderSize + 4 * (8 * 22 + 8 + 8 * 8 + 8) + 4);
}

TEST_CASE("an ensemble file round-trips bit for bit, every member") {
  const ForwardEnsemble in = sample_ensemble();
  const fs::path path = scratch("ensemble.bin");
  REQUIRE(save_model(path.string(), in, ModelMetadata{7, 0.5F, 3}).ok());
  const auto out = load_model(path.string());
  REQUIRE(out.ok());
  REQUIRE(out->ensemble.size() == 3);
  for (int k = 0; k < 3; ++k) CHECK(out->ensemble.member(k) == in.member(k));
  CHECK(out->metadata.sample_count == 7);
  CHECK(fs::file_size(path) == kModelHeaderSize + 3 * (8 + 4 * (2 * 22 + 2 + 8 * 2 + 8)) + 4);
}

TEST_CASE("every truncation of a model file is refused") {
  for (const auto& bytes : both_versions())
    for (std::size_t len = 0; len < bytes.size(); ++len) {
      const auto r = parse_model(bytes.data(), len, "m.bin");
      INFO("length " << len);
      REQUIRE_FALSE(r.ok());
      CHECK(r.error().rfind("model file m.bin: ", 0) == 0);
    }
}

TEST_CASE("every single-bit flip of a model file is refused") {
  for (auto bytes : both_versions()) {
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      for (int bit = 0; bit < 8; ++bit) {
        bytes[i] ^= static_cast<std::uint8_t>(1U << bit);
        const bool ok = parse_model(bytes.data(), bytes.size(), "m.bin").ok();
        bytes[i] ^= static_cast<std::uint8_t>(1U << bit);
        if (ok) FAIL("flip of bit " << bit << " in byte " << i << " of " << bytes.size() << " was accepted");
      }
    }
    CHECK(parse_model(bytes.data(), bytes.size(), "m.bin").ok());
  }
}

TEST_CASE("model file errors say what is wrong") {
  const Sample in = sample();
  auto bytes = serialize_model(in.model, in.metadata);

  auto magic = bytes;
  magic[0] = 'X';
  CHECK_THAT(parse_model(magic.data(), magic.size(), "m").error(), Catch::Contains("bad magic"));

  auto version = bytes;
  version[8] = 4;
  CHECK_THAT(parse_model(version.data(), version.size(), "m").error(),
             Catch::Contains("format version 4, this build reads versions 1 to 3"));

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

  const Sample in = sample();
  const fs::path path = scratch("keep.bin");
  REQUIRE(save_model(path.string(), in.model, in.metadata).ok());
  ForwardModel bad = in.model;
  bad.hidden_bias()(0) = std::numeric_limits<float>::infinity();
  CHECK_FALSE(save_model(path.string(), bad, in.metadata).ok());
  ForwardEnsemble bad_member(in.model);
  bad_member.add(bad);
  CHECK_FALSE(save_model(path.string(), bad_member, in.metadata).ok());
  CHECK_FALSE(save_model(path.string(), ForwardEnsemble(), in.metadata).ok());
  const auto still = load_model(path.string());
  REQUIRE(still.ok());
  CHECK(still->ensemble.member(0) == in.model);

  CHECK_FALSE(save_model("/nonexistent/dir/model.bin", in.model, in.metadata).ok());
}

TEST_CASE("a corrupt file on disk is refused without touching it") {
  const Sample in = sample();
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
