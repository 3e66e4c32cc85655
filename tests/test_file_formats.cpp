// The model file and the experience log against bytes written by hand from
// the layouts documented in model_file.hpp and experience_log.hpp, in both
// directions: the reader parses the hand-made bytes, and the writer
// produces exactly them. A round trip alone passes when writer and reader
// share an offset error; these do not. The CRC-32 here is computed bit by
// bit below, not by zlib as the library does.
#include "corvid/experience_log.hpp"
#include "corvid/model_file.hpp"

#include "hand_bytes.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace corvid;
using namespace corvid::test;
namespace fs = std::filesystem;

namespace {

// Offsets in the comments are model_file.hpp's.
Bytes hand_made_model() {
  Bytes b;
  text(b, "CVDMODEL");                                      // 0 magic
  b.insert(b.end(), {1, 0, 0, 0});                          // 8 format version 1
  b.insert(b.end(), {22, 0, 0, 0});                         // 12 input size
  b.insert(b.end(), {8, 0, 0, 0});                          // 16 output size
  b.insert(b.end(), {2, 0, 0, 0});                          // 20 hidden units
  b.insert(b.end(), {0x88, 0x13, 0, 0, 0, 0, 0, 0});        // 24 sample count 5000
  b.insert(b.end(), {0x00, 0x00, 0x20, 0x3f});              // 32 accuracy 0.625
  b.insert(b.end(), {0x00, 0xfe, 0x3d, 0x69, 0, 0, 0, 0});  // 36 created 1765670400
  b.insert(b.end(), {70, 0, 0, 0});                         // 44 weights: 2*22 + 2 + 8*2 + 8
  REQUIRE(b.size() == 48);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 22; ++c) f32(b, w1(r, c));  // input weights, row by row
  for (int r = 0; r < 2; ++r) f32(b, b1(r));
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 2; ++c) f32(b, w2(r, c));  // output weights, row by row
  for (int r = 0; r < 8; ++r) f32(b, b2(r));
  REQUIRE(b.size() == 48 + 4 * 70);
  // The first input weight after the header is w1(0, 0) = 0.0, the second
  // w1(0, 1) = 1.0: bytes 00 00 80 3f.
  CHECK(Bytes(b.begin() + 52, b.begin() + 56) == Bytes{0x00, 0x00, 0x80, 0x3f});
  crc_of_all(b);
  return b;
}

ForwardModel positional_model() {
  ForwardModel m(2);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 22; ++c) m.input_weights()(r, c) = w1(r, c);
    m.hidden_bias()(r) = b1(r);
  }
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 2; ++c) m.output_weights()(r, c) = w2(r, c);
    m.output_bias()(r) = b2(r);
  }
  return m;
}

}  // namespace

TEST_CASE("the reference CRC-32 is the standard one") {
  const char* check = "123456789";
  CHECK(reference_crc32(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xCBF43926U);
}

TEST_CASE("the model file reader parses hand-made bytes of the documented layout") {
  const Bytes bytes = hand_made_model();
  auto parsed = parse_model(bytes.data(), bytes.size(), "hand.bin");
  REQUIRE(parsed.ok());
  REQUIRE(parsed->ensemble.size() == 1);
  const ForwardModel& m = parsed->ensemble.member(0);
  REQUIRE(m.hidden() == 2);
  CHECK(parsed->metadata.sample_count == 5000);
  CHECK(parsed->metadata.validation_direction_accuracy == 0.625F);
  CHECK(parsed->metadata.created_unix_s == 1765670400);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 22; ++c) CHECK(m.input_weights()(r, c) == w1(r, c));
    CHECK(m.hidden_bias()(r) == b1(r));
  }
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 2; ++c) CHECK(m.output_weights()(r, c) == w2(r, c));
    CHECK(m.output_bias()(r) == b2(r));
  }
}

TEST_CASE("the model file writer produces exactly the hand-made bytes") {
  const Bytes written = serialize_model(positional_model(), ModelMetadata{5000, 0.625F, 1765670400});
  const Bytes expected = hand_made_model();
  REQUIRE(written.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    INFO("byte " << i);
    REQUIRE(written[i] == expected[i]);
  }
}

namespace {

// Version 2: two members of two units. The second member's weights are the
// first's negated and less 0.5, so a member swapped or offset shows.
constexpr float kSecond = -0.5F;
Bytes hand_made_ensemble(std::uint32_t members = 2, std::uint32_t second_hidden = 2) {
  Bytes b;
  text(b, "CVDMODEL");                                      // 0 magic
  b.insert(b.end(), {2, 0, 0, 0});                          // 8 format version 2
  b.insert(b.end(), {22, 0, 0, 0});                         // 12 input size
  b.insert(b.end(), {8, 0, 0, 0});                          // 16 output size
  b.insert(b.end(), {2, 0, 0, 0});                          // 20 hidden units of every member
  b.insert(b.end(), {0x88, 0x13, 0, 0, 0, 0, 0, 0});        // 24 sample count 5000
  b.insert(b.end(), {0x00, 0x00, 0x20, 0x3f});              // 32 accuracy 0.625
  b.insert(b.end(), {0x00, 0xfe, 0x3d, 0x69, 0, 0, 0, 0});  // 36 created 1765670400
  u32(b, members);                                          // 44 member count
  REQUIRE(b.size() == 48);
  for (std::uint32_t k = 0; k < members; ++k) {
    const std::uint32_t h = k == 1 ? second_hidden : 2;
    const float sign = k == 0 ? 1.0F : -1.0F;
    const float shift = k == 0 ? 0.0F : kSecond;
    u32(b, h);                       // member hidden units
    u32(b, h * 22 + h + 8 * h + 8);  // its weight count
    for (std::uint32_t r = 0; r < h; ++r)
      for (int c = 0; c < 22; ++c) f32(b, sign * w1(static_cast<int>(r), c) + shift);
    for (std::uint32_t r = 0; r < h; ++r) f32(b, sign * b1(static_cast<int>(r)) + shift);
    for (int r = 0; r < 8; ++r)
      for (std::uint32_t c = 0; c < h; ++c) f32(b, sign * w2(r, static_cast<int>(c)) + shift);
    for (int r = 0; r < 8; ++r) f32(b, sign * b2(r) + shift);
  }
  if (members == 2 && second_hidden == 2) {
    REQUIRE(b.size() == 48 + 2 * (8 + 4 * 70));
    // Member 2 starts at 48 + 8 + 280 = 336 with its hidden units, 2, and
    // its first weight -w1(0, 0) - 0.5 = -0.5 (bf000000) at 344.
    CHECK(Bytes(b.begin() + 336, b.begin() + 340) == Bytes{2, 0, 0, 0});
    CHECK(Bytes(b.begin() + 344, b.begin() + 348) == Bytes{0x00, 0x00, 0x00, 0xbf});
  }
  crc_of_all(b);
  return b;
}

ForwardEnsemble positional_ensemble() {
  ForwardEnsemble e(positional_model());
  ForwardModel second = positional_model();
  second.input_weights() = -second.input_weights().array() + kSecond;
  second.hidden_bias() = -second.hidden_bias().array() + kSecond;
  second.output_weights() = -second.output_weights().array() + kSecond;
  second.output_bias() = -second.output_bias().array() + kSecond;
  e.add(second);
  return e;
}

}  // namespace

TEST_CASE("the model file reader parses hand-made bytes of the ensemble layout (version 2)") {
  const Bytes bytes = hand_made_ensemble();
  auto parsed = parse_model(bytes.data(), bytes.size(), "hand2.bin");
  REQUIRE(parsed.ok());
  REQUIRE(parsed->ensemble.size() == 2);
  CHECK(parsed->metadata.sample_count == 5000);
  CHECK(parsed->metadata.validation_direction_accuracy == 0.625F);
  CHECK(parsed->metadata.created_unix_s == 1765670400);
  for (int k = 0; k < 2; ++k) {
    INFO("member " << k + 1);
    const ForwardModel& m = parsed->ensemble.member(k);
    REQUIRE(m.hidden() == 2);
    const float sign = k == 0 ? 1.0F : -1.0F;
    const float shift = k == 0 ? 0.0F : kSecond;
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 22; ++c) CHECK(m.input_weights()(r, c) == sign * w1(r, c) + shift);
      CHECK(m.hidden_bias()(r) == sign * b1(r) + shift);
    }
    for (int r = 0; r < 8; ++r) {
      for (int c = 0; c < 2; ++c) CHECK(m.output_weights()(r, c) == sign * w2(r, c) + shift);
      CHECK(m.output_bias()(r) == sign * b2(r) + shift);
    }
  }
}

TEST_CASE("the model file writer produces exactly the hand-made ensemble bytes, and version 1 for one member") {
  const ModelMetadata meta{5000, 0.625F, 1765670400};
  const Bytes written = serialize_model(positional_ensemble(), meta);
  const Bytes expected = hand_made_ensemble();
  REQUIRE(written.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    INFO("byte " << i);
    REQUIRE(written[i] == expected[i]);
  }
  // One member is the thesis's file, byte for byte: an older corvidd reads it.
  CHECK(serialize_model(ForwardEnsemble(positional_model()), meta) == hand_made_model());
}

TEST_CASE("a hand-made ensemble file of 0 or 9 members, mixed sizes, truncated or corrupt is refused whole") {
  auto error_of = [](const Bytes& b) {
    auto r = parse_model(b.data(), b.size(), "hand2.bin");
    return r.ok() ? std::string("accepted") : r.error();
  };
  CHECK_THAT(error_of(hand_made_ensemble(0)), Catch::Contains("0 ensemble members, this build runs 1 to 8"));
  CHECK_THAT(error_of(hand_made_ensemble(9)), Catch::Contains("9 ensemble members, this build runs 1 to 8"));
  CHECK_THAT(error_of(hand_made_ensemble(2, 3)), Catch::Contains("member 2: 3 hidden units where the header says 2") &&
                                                     Catch::Contains("share one hidden size"));
  const Bytes good = hand_made_ensemble();
  CHECK_THAT(error_of(Bytes(good.begin(), good.end() - 5)), Catch::Contains("truncated"));
  CHECK_THAT(error_of(Bytes(good.begin(), good.begin() + 340)), Catch::Contains("truncated"));
  Bytes longer = good;
  longer.push_back(0);
  CHECK_THAT(error_of(longer), Catch::Contains("trailing data"));
  Bytes flipped = good;
  flipped[400] ^= 0x01U;  // a weight of member 2
  CHECK_THAT(error_of(flipped), Catch::Contains("checksum mismatch"));
  // One member in version 2 is unusual but valid.
  CHECK(error_of(hand_made_ensemble(1)) == "accepted");
}

namespace {

// One record at the offsets of experience_log.hpp.
Bytes hand_made_record() {
  Bytes b;
  b.insert(b.end(), {0x43, 0x56, 0x44, 0x52});                               // 0 sync 0x52445643, "CVDR"
  b.insert(b.end(), {0x14, 0x1a, 0x99, 0xbe, 0x1c, 0, 0, 0});                // 4 timestamp 123456789012 ms
  b.insert(b.end(), {0x00, 0x00, 0x00, 0xbf});                               // 12 forward -0.5
  b.insert(b.end(), {0x00, 0x00, 0x80, 0x3e});                               // 16 turn 0.25
  for (int i = 0; i < 8; ++i) f32(b, 0.5F + 0.25F * static_cast<float>(i));  // 20 distances 0.5 .. 2.25 m
  b.insert(b.end(),
           {0, 1, 0, 3, 4, 5, 6, 2});  // 52 status: ok, no_echo, ok, bus_error, stale, failed, stuck, below_minimum
  b.insert(b.end(), {2, 3, 1, 4});     // 60 goal keep_forward_distance, action turn_left, explored, mode evaluate
  REQUIRE(b.size() == 64);
  crc_of_all(b);  // 64 CRC-32 of bytes 0..63
  return b;
}

ExperienceRecord the_record() {
  ExperienceRecord r;
  r.frame.timestamp_ms = 123456789012LL;
  r.frame.motors = {-0.5F, 0.25F};
  for (int i = 0; i < 8; ++i) r.frame.distances_m(i) = 0.5F + 0.25F * static_cast<float>(i);
  r.frame.status = {SensorStatus::ok,    SensorStatus::no_echo, SensorStatus::ok,    SensorStatus::bus_error,
                    SensorStatus::stale, SensorStatus::failed,  SensorStatus::stuck, SensorStatus::below_minimum};
  r.goal = Goal::keep_forward_distance;
  r.action = Action::turn_left;
  r.explored = true;
  r.mode = ControlMode::evaluate;
  return r;
}

Bytes hand_made_header(std::uint64_t sequence) {
  Bytes b;
  text(b, "CVDXPLOG");               // 0 magic
  b.insert(b.end(), {1, 0, 0, 0});   // 8 format version 1
  b.insert(b.end(), {68, 0, 0, 0});  // 12 record size
  u64(b, sequence);                  // 16 sequence number
  b.insert(b.end(), {0, 0, 0, 0});   // 24 reserved
  REQUIRE(b.size() == 28);
  crc_of_all(b);  // 28 CRC-32 of bytes 0..27
  return b;
}

}  // namespace

TEST_CASE("the experience log reader parses a hand-made segment of the documented layout") {
  const auto dir = scratch_dir("format_log_read");
  Bytes segment = hand_made_header(7);
  const Bytes record = hand_made_record();
  segment.insert(segment.end(), record.begin(), record.end());
  {
    std::ofstream out(dir / "experience-0000000007.log", std::ios::binary);
    out.write(reinterpret_cast<const char*>(segment.data()), static_cast<std::streamsize>(segment.size()));
  }
  ExperienceRecord decoded;
  REQUIRE(decode_record(record.data(), decoded));
  auto reader = ExperienceLogReader::open(dir.string());
  REQUIRE(reader.ok());
  ExperienceRecord r;
  REQUIRE(reader->next(r));
  const ExperienceRecord want = the_record();
  for (const ExperienceRecord* got : {&decoded, &r}) {
    CHECK(got->frame.timestamp_ms == want.frame.timestamp_ms);
    CHECK(got->frame.motors.forward == -0.5F);
    CHECK(got->frame.motors.turn == 0.25F);
    CHECK(got->frame.distances_m == want.frame.distances_m);
    CHECK(got->frame.status == want.frame.status);
    CHECK(got->goal == Goal::keep_forward_distance);
    CHECK(got->action == Action::turn_left);
    CHECK(got->explored);
    CHECK(got->mode == ControlMode::evaluate);
  }
  CHECK_FALSE(reader->next(r));
}

TEST_CASE("the experience log's goal and mode bytes: goal 3 is taught, mode 5 manual, past them nothing") {
  // The hand-made record with one byte changed, its checksum made again.
  auto decoded = [](std::size_t at, std::uint8_t value, ExperienceRecord& r) {
    Bytes record = hand_made_record();
    record[at] = value;
    record.resize(64);
    crc_of_all(record);
    return decode_record(record.data(), r);
  };
  ExperienceRecord r;
  REQUIRE(decoded(60, 3, r));
  CHECK(r.goal == Goal::taught);
  CHECK_FALSE(decoded(60, 4, r));
  REQUIRE(decoded(63, 5, r));
  CHECK(r.mode == ControlMode::manual);
  CHECK_FALSE(decoded(63, 6, r));
}

TEST_CASE("the experience log writer produces exactly the hand-made bytes") {
  std::uint8_t encoded[kLogRecordSize];
  encode_record(the_record(), encoded);
  CHECK(Bytes(encoded, encoded + kLogRecordSize) == hand_made_record());

  const auto dir = scratch_dir("format_log_write");
  {
    auto writer = ExperienceLogWriter::open(dir.string(), {});
    REQUIRE(writer.ok());
    REQUIRE((*writer)->append(the_record()).ok());
  }
  std::vector<fs::path> files(fs::directory_iterator(dir), fs::directory_iterator{});
  REQUIRE(files.size() == 1);
  // The name carries the sequence number the header repeats.
  const std::string name = files[0].filename().string();
  REQUIRE(name.size() == std::string("experience-0000000000.log").size());
  CHECK(name.rfind("experience-", 0) == 0);
  const std::uint64_t sequence = std::stoull(name.substr(11, 10));
  Bytes expected = hand_made_header(sequence);
  const Bytes record = hand_made_record();
  expected.insert(expected.end(), record.begin(), record.end());
  CHECK(file_bytes(files[0]) == expected);
}
