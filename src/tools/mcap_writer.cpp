#include "mcap_writer.hpp"

#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace corvid {
namespace {

void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_string(std::vector<std::uint8_t>& out, const std::string& s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}

}  // namespace

Result<McapWriter> McapWriter::create(const std::string& path, const std::string& profile, const std::string& library) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return Error{"cannot write " + path + ": " + std::strerror(errno)};
  McapWriter w(f, path);
  w.write(kMcapMagic, sizeof kMcapMagic);
  std::vector<std::uint8_t> header;
  put_string(header, profile);
  put_string(header, library);
  w.record(mcap_op::header, header);
  return w;
}

McapWriter::McapWriter(std::FILE* file, std::string path) : file_(file), path_(std::move(path)) {}

McapWriter::McapWriter(McapWriter&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      path_(std::move(other.path_)),
      data_crc_(other.data_crc_),
      schemas_(other.schemas_),
      channels_(other.channels_),
      failed_(other.failed_) {}

McapWriter::~McapWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void McapWriter::write(const std::uint8_t* data, std::size_t size) {
  if (std::fwrite(data, 1, size, file_) != size) failed_ = true;
  data_crc_ = static_cast<std::uint32_t>(crc32(data_crc_, data, static_cast<uInt>(size)));
}

void McapWriter::record(std::uint8_t opcode, const std::vector<std::uint8_t>& content) {
  std::vector<std::uint8_t> prefix{opcode};
  put_u64(prefix, content.size());
  write(prefix.data(), prefix.size());
  write(content.data(), content.size());
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = ++schemas_;
  scratch_.clear();
  put_u16(scratch_, id);
  put_string(scratch_, name);
  put_string(scratch_, encoding);
  put_string(scratch_, data);  // bytes: the same u32 length prefix
  record(mcap_op::schema, scratch_);
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  const auto id = ++channels_;
  scratch_.clear();
  put_u16(scratch_, id);
  put_u16(scratch_, schema_id);
  put_string(scratch_, topic);
  put_string(scratch_, message_encoding);
  // A map: u32 byte length of its entries, then key, value strings.
  std::vector<std::uint8_t> entries;
  for (const auto& [key, value] : metadata) {
    put_string(entries, key);
    put_string(entries, value);
  }
  put_u32(scratch_, static_cast<std::uint32_t>(entries.size()));
  scratch_.insert(scratch_.end(), entries.begin(), entries.end());
  record(mcap_op::channel, scratch_);
  return id;
}

void McapWriter::add_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                             std::uint64_t publish_time_ns, const std::string& data) {
  scratch_.clear();
  put_u16(scratch_, channel_id);
  put_u32(scratch_, sequence);
  put_u64(scratch_, log_time_ns);
  put_u64(scratch_, publish_time_ns);
  scratch_.insert(scratch_.end(), data.begin(), data.end());  // the rest of the record, no length
  record(mcap_op::message, scratch_);
}

Status McapWriter::finish() {
  std::vector<std::uint8_t> data_end;
  put_u32(data_end, data_crc_);
  record(mcap_op::data_end, data_end);
  // No summary section: summary start and summary offset start are 0, and
  // so is the summary CRC.
  std::vector<std::uint8_t> footer;
  put_u64(footer, 0);
  put_u64(footer, 0);
  put_u32(footer, 0);
  record(mcap_op::footer, footer);
  write(kMcapMagic, sizeof kMcapMagic);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (failed_ || !closed) return Error{"writing " + path_ + " failed: " + std::strerror(errno)};
  return success();
}

}  // namespace corvid
