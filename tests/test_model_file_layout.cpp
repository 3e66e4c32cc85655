// Model file version 3 (an input layout other than the thesis's, issue 23)
// against bytes written by hand from the layout in model_file.hpp, both
// ways, as test_file_formats.cpp does for versions 1 and 2; and the
// refusals of a layout this build does not know.
#include "corvid/model_file.hpp"

#include "hand_bytes.hpp"

#include <catch2/catch.hpp>

#include <cstring>

using namespace corvid;
using namespace corvid::test;

namespace {

struct Header {
  std::uint32_t inputs = 30;
  std::uint32_t flags = 1;
  std::uint32_t frames = 2;
  std::uint32_t members = 1;
};

// Two hidden units over the 30 inputs of the change layout: W = 2*30 + 2
// + 8*2 + 8 = 86 per member (2*I + 26 for I inputs).
Bytes hand_made(const Header& h = {}) {
  const std::uint32_t weights = 2 * h.inputs + 26;
  Bytes b;
  for (char c : std::string("CVDMODEL")) b.push_back(static_cast<std::uint8_t>(c));  // 0 magic
  b.insert(b.end(), {3, 0, 0, 0});                                                   // 8 format version 3
  u32(b, h.inputs);                                                                  // 12 input size
  b.insert(b.end(), {8, 0, 0, 0});                                                   // 16 output size
  b.insert(b.end(), {2, 0, 0, 0});                                                   // 20 hidden units
  b.insert(b.end(), {0x88, 0x13, 0, 0, 0, 0, 0, 0});                                 // 24 sample count 5000
  b.insert(b.end(), {0x00, 0x00, 0x20, 0x3f});                                       // 32 accuracy 0.625
  b.insert(b.end(), {0x00, 0xfe, 0x3d, 0x69, 0, 0, 0, 0});                           // 36 created 1765670400
  u32(b, h.members);                                                                 // 44 member count
  u32(b, h.flags);                                                                   // 48 input flags
  u32(b, h.frames);                                                                  // 52 frames of history
  REQUIRE(b.size() == 56);
  for (std::uint32_t k = 0; k < h.members; ++k) {
    const float sign = k == 0 ? 1.0F : -1.0F;
    b.insert(b.end(), {2, 0, 0, 0});  // member hidden units
    u32(b, weights);                  // its weight count
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < static_cast<int>(h.inputs); ++c) f32(b, sign * w1(r, c));
    for (int r = 0; r < 2; ++r) f32(b, sign * b1(r));
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < 2; ++c) f32(b, sign * w2(r, c));
    for (int r = 0; r < 8; ++r) f32(b, sign * b2(r));
  }
  if (h.members == 1) {
    REQUIRE(b.size() == 56 + 8 + 4 * weights);
    // The first input past the thesis's 22 (a change input or the oldest
    // frame's forward motor), w1(0, 22) = 22.0 (41b00000), sits after the
    // 22 thesis inputs' at 64 + 4 * 22 = 152.
    if (h.inputs > 22) CHECK(Bytes(b.begin() + 152, b.begin() + 156) == Bytes{0x00, 0x00, 0xb0, 0x41});
  }
  u32(b, reference_crc32(b.data(), b.size()));
  return b;
}

ForwardModel positional(float sign = 1.0F, const InputLayout& layout = {true, 2}) {
  ForwardModel m(2, layout);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < layout.input_size(); ++c) m.input_weights()(r, c) = sign * w1(r, c);
    m.hidden_bias()(r) = sign * b1(r);
  }
  for (int r = 0; r < 8; ++r) {
    for (int c = 0; c < 2; ++c) m.output_weights()(r, c) = sign * w2(r, c);
    m.output_bias()(r) = sign * b2(r);
  }
  return m;
}

const ModelMetadata kMeta{5000, 0.625F, 1765670400};

void require_same(const Bytes& written, const Bytes& expected) {
  REQUIRE(written.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    INFO("byte " << i);
    REQUIRE(written[i] == expected[i]);
  }
}

}  // namespace

TEST_CASE("model file version 3: the reader parses hand-made bytes, change inputs and all") {
  const Bytes bytes = hand_made();
  auto parsed = parse_model(bytes.data(), bytes.size(), "v3.bin");
  REQUIRE(parsed.ok());
  REQUIRE(parsed->ensemble.size() == 1);
  const ForwardModel& m = parsed->ensemble.member(0);
  CHECK(m.layout() == InputLayout{true, 2});
  CHECK(m.input_size() == 30);
  CHECK(m.hidden() == 2);
  CHECK(parsed->metadata.sample_count == 5000);
  CHECK(parsed->metadata.created_unix_s == 1765670400);
  CHECK(m == positional());
}

TEST_CASE("model file version 3: the writer produces exactly the hand-made bytes, one member or two") {
  require_same(serialize_model(positional(), kMeta), hand_made());
  ForwardEnsemble two(positional());
  REQUIRE(two.add(positional(-1.0F)));
  Header h;
  h.members = 2;
  require_same(serialize_model(two, kMeta), hand_made(h));
  CHECK(model_file_bytes(2, 2, InputLayout{true, 2}) == hand_made(h).size());
  const auto back = parse_model(hand_made(h).data(), hand_made(h).size(), "v3.bin");
  REQUIRE(back.ok());
  CHECK(back->ensemble.member(1) == positional(-1.0F));
}

TEST_CASE("model file version 3: three frames of history, with the change inputs and without, both ways") {
  // The oldest frame's 10 inputs follow the change inputs (40 inputs,
  // W = 106) or the thesis's 22 (32 inputs, W = 90).
  const Header with_change{40, 1, 3, 1};
  const Header frames_only{32, 0, 3, 1};
  const Bytes a = hand_made(with_change);
  const Bytes b = hand_made(frames_only);
  CHECK(a.size() == 56 + 8 + 4 * 106 + 4);
  CHECK(b.size() == 56 + 8 + 4 * 90 + 4);
  // The oldest frame's first weight, w1(0, 30) = 30.0 (41f00000), after
  // the change inputs' at 64 + 4 * 30 = 184.
  CHECK(Bytes(a.begin() + 184, a.begin() + 188) == Bytes{0x00, 0x00, 0xf0, 0x41});
  for (const auto& [bytes, layout] : {std::pair{a, InputLayout{true, 3}}, std::pair{b, InputLayout{false, 3}}}) {
    INFO("inputs " << layout.input_size());
    auto parsed = parse_model(bytes.data(), bytes.size(), "v3.bin");
    REQUIRE(parsed.ok());
    CHECK(parsed->ensemble.layout() == layout);
    CHECK(parsed->ensemble.member(0) == positional(1.0F, layout));
    require_same(serialize_model(positional(1.0F, layout), kMeta), bytes);
    CHECK(model_file_bytes(2, 1, layout) == bytes.size());
  }
  CHECK(kMaxModelFileBytes == model_file_bytes(kMaxHidden, kMaxEnsemble, InputLayout{true, 3}));
}

TEST_CASE("an ensemble's members share one input layout") {
  ForwardEnsemble e(positional());
  CHECK_FALSE(e.add(ForwardModel(2)));
  CHECK(e.size() == 1);
}

TEST_CASE("model file version 3: an unknown or inconsistent layout is refused for what it is") {
  auto error = [](const Header& h) {
    const Bytes b = hand_made(h);
    const auto r = parse_model(b.data(), b.size(), "m");
    REQUIRE_FALSE(r.ok());
    return r.error();
  };
  Header flag;
  flag.flags = 3;
  CHECK_THAT(error(flag), Catch::Contains("unknown input layout (flags 3"));
  Header frames;
  frames.frames = 4;
  CHECK_THAT(error(frames), Catch::Contains("unknown input layout") && Catch::Contains("4 frames"));
  Header one;
  one.frames = 1;
  CHECK_THAT(error(one), Catch::Contains("unknown input layout") && Catch::Contains("1 frames"));
  Header thin;
  thin.frames = 3;  // the 30 inputs of two frames and the change inputs
  CHECK_THAT(error(thin),
             Catch::Contains("network shape 30->8 does not match this build's 40->8 for its input layout"));
  Header shape;
  shape.inputs = 22;
  CHECK_THAT(error(shape),
             Catch::Contains("network shape 22->8 does not match this build's 30->8 for its input layout"));
  Header none;
  none.members = 0;
  CHECK_THAT(error(none), Catch::Contains("0 ensemble members"));
}

TEST_CASE("model file version 3: every truncation and every single-bit flip is refused") {
  Bytes bytes = hand_made();
  for (std::size_t len = 0; len < bytes.size(); ++len) {
    INFO("length " << len);
    REQUIRE_FALSE(parse_model(bytes.data(), len, "m").ok());
  }
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      bytes[i] ^= static_cast<std::uint8_t>(1U << bit);
      const bool ok = parse_model(bytes.data(), bytes.size(), "m").ok();
      bytes[i] ^= static_cast<std::uint8_t>(1U << bit);
      if (ok) FAIL("flip of bit " << bit << " in byte " << i << " was accepted");
    }
  }
  CHECK(parse_model(bytes.data(), bytes.size(), "m").ok());
}

TEST_CASE("the thesis's layout is still written as versions 1 and 2") {
  Rng rng(5);
  const ForwardModel one = ForwardModel::random(3, rng);
  CHECK(serialize_model(one, kMeta)[8] == 1);
  ForwardEnsemble two(one);
  REQUIRE(two.add(ForwardModel::random(3, rng)));
  CHECK(serialize_model(two, kMeta)[8] == 2);
  CHECK(serialize_model(ForwardModel::random(3, rng, 0.5F, InputLayout{true, 2}), kMeta)[8] == 3);
}
