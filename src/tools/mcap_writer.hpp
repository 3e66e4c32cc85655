// A small MCAP writer (MCAP format specification, major version 0, the
// records of the unindexed, unchunked layout): magic, Header, Schema and
// Channel records, Message records, DataEnd with the CRC-32 of the data
// section, a Footer with no summary, magic. Readers that want an index
// (Foxglove Studio seeking in a long file) build one from a full scan; the
// optional Summary section and Chunks are left out to keep this short.
//
// All integers little-endian; a string is a u32 byte length and its UTF-8
// bytes; a record is u8 opcode, u64 content length, content.
#pragma once

#include "corvid/result.hpp"

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace corvid {

inline constexpr std::uint8_t kMcapMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

namespace mcap_op {
inline constexpr std::uint8_t header = 0x01;
inline constexpr std::uint8_t footer = 0x02;
inline constexpr std::uint8_t schema = 0x03;
inline constexpr std::uint8_t channel = 0x04;
inline constexpr std::uint8_t message = 0x05;
inline constexpr std::uint8_t data_end = 0x0F;
}  // namespace mcap_op

class McapWriter {
 public:
  // Writes the magic and the Header (`profile` "" is the MCAP default).
  static Result<McapWriter> create(const std::string& path, const std::string& profile, const std::string& library);
  McapWriter(McapWriter&& other) noexcept;
  McapWriter& operator=(McapWriter&&) = delete;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  ~McapWriter();

  // Ids start at 1 (0 means "no schema" for a channel).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  void add_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, const std::string& data);
  // DataEnd, Footer, magic; flushes and closes. Any write error so far is
  // reported here.
  Status finish();

 private:
  McapWriter(std::FILE* file, std::string path);
  void record(std::uint8_t opcode, const std::vector<std::uint8_t>& content);
  void write(const std::uint8_t* data, std::size_t size);

  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint32_t data_crc_ = 0;  // running CRC-32 of every byte before DataEnd
  std::uint16_t schemas_ = 0;
  std::uint16_t channels_ = 0;
  bool failed_ = false;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace corvid
