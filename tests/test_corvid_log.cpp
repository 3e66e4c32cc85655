#include "log_cli.hpp"
#include "mcap_writer.hpp"

#include "corvid/base64.hpp"
#include "test_support.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <vector>

using namespace corvid;
using corvid::test::scratch_dir;
namespace fs = std::filesystem;

namespace {
using Run = corvid::test::CliRun;
Run run(std::vector<std::string> args) {
  return corvid::test::run_cli(corvid_log_main, "corvid-log", std::move(args));
}
}  // namespace

TEST_CASE("the MCAP writer's bytes, record by record, as the MCAP specification lays them out") {
  const auto dir = scratch_dir("mcap_bytes");
  const std::string path = (dir / "t.mcap").string();
  auto w = McapWriter::create(path, "", "c");
  REQUIRE(w.ok());
  CHECK(w->add_schema("S", "jsonschema", "{}") == 1);
  CHECK(w->add_channel(1, "/t", "json", {{"k", "v"}}) == 1);
  w->add_message(1, 7, 0x0102030405060708ULL, 9, "{}");
  REQUIRE(w->finish().ok());
  // Written by hand from the specification: opcode, u64 length, content.
  // clang-format off
  std::vector<std::uint8_t> want = {
      0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n',                 // magic
      0x01, 9, 0, 0, 0, 0, 0, 0, 0,                               // Header, 9 bytes:
      0, 0, 0, 0,                                                 //   profile ""
      1, 0, 0, 0, 'c',                                            //   library "c"
      0x03, 27, 0, 0, 0, 0, 0, 0, 0,                              // Schema, 27 bytes:
      1, 0,                                                       //   id 1
      1, 0, 0, 0, 'S',                                            //   name
      10, 0, 0, 0, 'j', 's', 'o', 'n', 's', 'c', 'h', 'e', 'm', 'a',  // encoding
      2, 0, 0, 0, '{', '}',                                       //   data
      0x04, 32, 0, 0, 0, 0, 0, 0, 0,                              // Channel, 32 bytes:
      1, 0, 1, 0,                                                 //   id 1, schema 1
      2, 0, 0, 0, '/', 't',                                       //   topic
      4, 0, 0, 0, 'j', 's', 'o', 'n',                             //   message encoding
      10, 0, 0, 0, 1, 0, 0, 0, 'k', 1, 0, 0, 0, 'v',              //   metadata: byte length, k, v
      0x05, 24, 0, 0, 0, 0, 0, 0, 0,                              // Message, 24 bytes:
      1, 0, 7, 0, 0, 0,                                           //   channel 1, sequence 7
      8, 7, 6, 5, 4, 3, 2, 1,                                     //   log time
      9, 0, 0, 0, 0, 0, 0, 0,                                     //   publish time
      '{', '}',                                                   //   data, to the end of the record
  };
  // clang-format on
  // DataEnd: the CRC-32 of all of the above (Python: zlib.crc32(bytes)).
  const std::vector<std::uint8_t> data_end = {0x0F, 4, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<std::uint8_t> footer = {0x02, 20, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                            0,    0,  0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const auto got = corvid::test::file_bytes(path);
  REQUIRE(got.size() == want.size() + data_end.size() + 4 + footer.size() + 8);
  CHECK(std::vector<std::uint8_t>(got.begin(), got.begin() + static_cast<std::ptrdiff_t>(want.size())) == want);
  const std::size_t at = want.size();
  CHECK(std::vector<std::uint8_t>(got.begin() + static_cast<std::ptrdiff_t>(at),
                                  got.begin() + static_cast<std::ptrdiff_t>(at + data_end.size())) == data_end);
  const std::uint32_t crc = static_cast<std::uint32_t>(got[at + 9]) | (std::uint32_t{got[at + 10]} << 8U) |
                            (std::uint32_t{got[at + 11]} << 16U) | (std::uint32_t{got[at + 12]} << 24U);
  CHECK(crc == 0xFE5CF99BU);
  const std::size_t f = at + data_end.size() + 4;
  CHECK(std::vector<std::uint8_t>(got.begin() + static_cast<std::ptrdiff_t>(f),
                                  got.begin() + static_cast<std::ptrdiff_t>(f + footer.size())) == footer);
  CHECK(std::equal(got.end() - 8, got.end(), want.begin()));
}

TEST_CASE("base64 round trip and refusals") {
  const std::uint8_t data[] = {'M', 'a', 'n', 0xFF, 0x00};
  CHECK(base64_encode(data, 3) == "TWFu");
  CHECK(base64_encode(data, 4) == "TWFu/w==");
  CHECK(base64_encode(data, 5) == "TWFu/wA=");
  const auto back = base64_decode("TWFu/wA=");
  REQUIRE(back.ok());
  CHECK(*back == std::vector<std::uint8_t>(data, data + 5));
  CHECK_FALSE(base64_decode("TWF").ok());
  CHECK_FALSE(base64_decode("TW*u").ok());
}

TEST_CASE("corvid-log summary, CSV export and verify on a log") {
  const auto dir = scratch_dir("corvid_log");
  corvid::test::write_corridor_log(dir / "log", 200, 2);
  const Run summary = run({"summary", (dir / "log").string()});
  INFO(summary.out << summary.err);
  REQUIRE(summary.code == 0);
  CHECK_THAT(summary.out, Catch::Contains("frames: 200"));
  CHECK_THAT(summary.out, Catch::Contains("runs after filtering: "));
  CHECK_THAT(summary.out, Catch::Contains("goals seen (frames): "));
  CHECK_THAT(summary.out, Catch::Contains("faults seen: none"));

  const Run csv = run({"export", (dir / "log").string(), "--csv", (dir / "f.csv").string()});
  REQUIRE(csv.code == 0);
  std::ifstream in(dir / "f.csv");
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  CHECK(header.rfind("time_s,timestamp_ms,step,mode,goal,action,explored,forward,turn,d0_m,status0,d1_m", 0) == 0);
  CHECK(header.find(",reward,predicted_reward,predicted_d0_m,") != std::string::npos);
  CHECK(std::count(header.begin(), header.end(), ',') == std::count(first.begin(), first.end(), ','));
  CHECK_THAT(csv.out, Catch::Contains("no model: no predictions"));

  CHECK(run({"verify", (dir / "log").string()}).code == 0);
  // One flipped byte inside a record: verify names the CRC failure.
  const fs::path segment = *fs::directory_iterator(dir / "log");
  {
    std::fstream f(segment, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(32 + 68 * 5 + 30);
    f.put('\x7f');
  }
  const Run bad = run({"verify", (dir / "log").string()});
  CHECK(bad.code == 1);
  CHECK_THAT(bad.err, Catch::Contains("1 records fail their CRC"));
}

TEST_CASE("corvid-log refuses what it cannot do, clearly") {
  const auto dir = scratch_dir("corvid_log_errors");
  fs::create_directories(dir / "empty");
  Run r = run({"export", (dir / "empty").string(), "--csv", (dir / "x.csv").string()});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("holds no frames"));
  CHECK_FALSE(fs::exists(dir / "x.csv"));
  r = run({"export", (dir / "empty").string()});
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("export needs --csv FILE or --mcap FILE"));
}
