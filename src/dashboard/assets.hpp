// The page's files, compiled in by embed_assets.cmake: the robot has no
// internet and corvidctl is installed as a single binary.
#pragma once

#include <cstddef>

namespace corvid::dashboard {

struct Asset {
  const char* path;  // URL path
  const char* content_type;
  const unsigned char* data;
  std::size_t size;
};

extern const Asset kAssets[];
extern const std::size_t kAssetCount;

}  // namespace corvid::dashboard
