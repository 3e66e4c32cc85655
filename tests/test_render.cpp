// corvid-sim render: the PNG bytes, the reward survey and the drawing.
#include "corvid/sim/render.hpp"

#include "test_support.hpp"

#include <zlib.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iterator>

namespace corvid::sim {
namespace {

std::uint32_t u32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24U) | (std::uint32_t{b[at + 1]} << 16U) | (std::uint32_t{b[at + 2]} << 8U) |
         std::uint32_t{b[at + 3]};
}

const char* kEmptyRoom = R"(name = "box"
[[walls]]
points = [[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [0.0, 5.0]]
[starts]
centre = { x = 2.5, y = 2.5, heading_deg = 0 }
)";

TEST_CASE("write_png: signature, IHDR, and the rows deflated behind filter bytes", "[render]") {
  Image image(3, 2);
  image.set(0, 0, {255, 0, 0});
  image.set(2, 1, {0, 0, 255});
  image.set(7, 7, {1, 2, 3});  // outside: ignored
  const auto path = corvid::test::scratch_dir("render_png") / "tiny.png";
  REQUIRE(write_png(image, path.string()));
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)), {});
  REQUIRE(b.size() > 8 + 25 + 12 + 12);
  CHECK(std::vector<std::uint8_t>(b.begin(), b.begin() + 8) ==
        std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'});
  CHECK(u32(b, 8) == 13);
  CHECK(std::string(b.begin() + 12, b.begin() + 16) == "IHDR");
  CHECK(u32(b, 16) == 3);
  CHECK(u32(b, 20) == 2);
  CHECK(std::vector<std::uint8_t>(b.begin() + 24, b.begin() + 29) == std::vector<std::uint8_t>{8, 2, 0, 0, 0});
  CHECK(u32(b, 29) == crc32(0L, b.data() + 12, 17));
  const std::uint32_t idat_size = u32(b, 33);
  CHECK(std::string(b.begin() + 37, b.begin() + 41) == "IDAT");
  std::vector<std::uint8_t> raw(2 * (1 + 9));
  uLongf raw_size = raw.size();
  REQUIRE(uncompress(raw.data(), &raw_size, b.data() + 41, idat_size) == Z_OK);
  CHECK(raw == std::vector<std::uint8_t>{0, 255, 0,   0,   255, 255, 255, 255, 255, 255,  //
                                         0, 255, 255, 255, 255, 255, 255, 0,   0,   255});
  CHECK(std::string(b.end() - 8, b.end() - 4) == "IEND");
}

TEST_CASE("survey_rewards: hand-computed reward beside a wall, nothing where the robot does not fit", "[render]") {
  const auto world = parse_world(kEmptyRoom, "box.toml");
  REQUIRE(world);
  const RewardSurvey s = survey_rewards(*world, 0.05, 16);
  CHECK(s.columns == 100);
  CHECK(s.rows == 100);
  // Cell (23, 49) is centred at (1.175, 2.475). Facing east, the back pair
  // sits 0.15 m behind the centre, 1.025 m from the west wall, with a ray
  // straight at it: min distance 1.025 m, hold_distance -|1.025 - 1| =
  // -0.025. The survey keeps the best heading, so it is at least that (a
  // slanted heading brings a back sonar a little nearer to 1 m: -0.009).
  const float beside_wall = s.at(Goal::hold_distance, 23, 49);
  CHECK(beside_wall >= -0.025F - 1e-4F);
  CHECK(beside_wall <= 0.0F);
  // In the middle everything is over 2.3 m away: -|2.3 - 1| at best.
  CHECK(s.at(Goal::hold_distance, 49, 49) < -1.2F);
  // A 0.30 m square does not fit with its centre 0.075 m from a wall.
  CHECK(std::isnan(s.at(Goal::maximize_distances, 1, 49)));
  CHECK_FALSE(std::isnan(s.at(Goal::maximize_distances, 49, 49)));
}

TEST_CASE("render_world: walls, the outside and start poses where the world puts them", "[render]") {
  const auto world = parse_world(R"(name = "l"
[[walls]]
points = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]
[starts]
here = { x = 0.5, y = 0.5, heading_deg = 90 }
)",
                                 "l.toml");
  REQUIRE(world);
  const Image plain = render_world(*world, nullptr, 100);
  // 2 m at 100 px/m and a 12 px margin each side.
  CHECK(plain.width == 224);
  CHECK(plain.height == 224);
  auto pixel = [](const Image& im, int x, int y) {
    const auto at = static_cast<std::size_t>((y * im.width + x) * 3);
    return std::array<int, 3>{im.rgb[at], im.rgb[at + 1], im.rgb[at + 2]};
  };
  CHECK(pixel(plain, 12 + 150, 224 - 1 - 12 - 150) == std::array<int, 3>{200, 200, 200});  // (1.5, 1.5): outside
  CHECK(pixel(plain, 12 + 150, 224 - 1 - 12 - 50) == std::array<int, 3>{255, 255, 255});   // (1.5, 0.5): free
  CHECK(pixel(plain, 12 + 150, 224 - 1 - 12) == std::array<int, 3>{20, 20, 20});           // the south wall
  CHECK(pixel(plain, 12 + 50, 224 - 1 - 12 - 50) == std::array<int, 3>{200, 30, 30});      // the start
  CHECK(pixel(plain, 12 + 50, 224 - 1 - 12 - 70) == std::array<int, 3>{200, 30, 30});      // facing north
  CHECK(pixel(plain, 12 + 70, 224 - 1 - 12 - 50) == std::array<int, 3>{255, 255, 255});

  const RewardSurvey survey = survey_rewards(*world, 0.1, 4);
  const Image heat = render_world(*world, &survey, 100);
  CHECK(heat.width == 4 * 224);
  // A free cell of the first heat map is coloured, neither white nor grey.
  const auto c = pixel(heat, 224 + 12 + 150, 224 - 1 - 12 - 50);
  CHECK_FALSE((c[0] == c[1] && c[1] == c[2]));
}

}  // namespace
}  // namespace corvid::sim
