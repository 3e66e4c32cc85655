// The Sabertooth's golden byte streams (tests/data/sabertooth_packets.txt,
// hand-computed) and a port that records every byte the driver writes.
#pragma once

#include "corvid/drivers/serial_port.hpp"
#include "test_paths.hpp"

#include <catch2/catch.hpp>

#include <cerrno>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace corvid::test {

using Bytes = std::vector<std::uint8_t>;

inline const std::map<std::string, Bytes>& golden() {
  static const std::map<std::string, Bytes> streams = [] {
    std::map<std::string, Bytes> out;
    std::ifstream in(std::string(corvid::test::test_data_dir()) + "/sabertooth_packets.txt");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      std::string name;
      fields >> name;
      Bytes bytes;
      int b = 0;
      while (fields >> b) bytes.push_back(static_cast<std::uint8_t>(b));
      out[name] = bytes;
    }
    return out;
  }();
  return streams;
}

inline Bytes expect(const std::string& name) {
  const auto it = golden().find(name);
  REQUIRE(it != golden().end());
  return it->second;
}

// A recording port: every byte the driver writes, nothing interpreted.
class RecordingPort final : public SerialPort {
 public:
  SerialResult open() override {
    open_ = true;
    ++connection_;
    return {};
  }
  void close() override { open_ = false; }
  bool is_open() const override { return open_; }
  SerialResult write(const std::uint8_t* data, std::size_t size, int) override {
    if (fail_) return {EIO, "recording: Input/output error"};
    bytes.insert(bytes.end(), data, data + size);
    return {};
  }
  SerialResult drain(int) override { return {}; }
  std::uint64_t connection() const override { return connection_; }
  const std::string& name() const override { return name_; }
  Bytes take() {
    Bytes out;
    out.swap(bytes);
    return out;
  }
  Bytes bytes;
  bool fail_ = false;

 private:
  bool open_ = false;
  std::uint64_t connection_ = 0;
  std::string name_ = "recording";
};

}  // namespace corvid::test
