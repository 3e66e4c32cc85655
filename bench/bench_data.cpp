#include "bench_data.hpp"

#include "corvid/rng.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace corvid::bench {

std::string pairs_file() {
  const std::string path = "rprop-pairs-5000.data";
  if (std::filesystem::exists(path)) return path;
  Rng rng(2024);
  Eigen::Matrix<float, kOutputSize, kInputSize> c;
  for (int j = 0; j < kOutputSize; ++j)
    for (int i = 0; i < kInputSize; ++i) c(j, i) = rng.uniform(-0.6F, 0.6F);
  std::ofstream out(path + ".tmp");
  out << kPairs << ' ' << kInputSize << ' ' << kOutputSize << '\n';
  out.precision(9);
  for (int n = 0; n < kPairs; ++n) {
    ModelInput x;
    for (int i = 0; i < kInputSize; ++i) x(i) = rng.uniform(-1.0F, 1.0F);
    for (int i = 0; i < kInputSize; ++i) out << x(i) << (i + 1 < kInputSize ? ' ' : '\n');
    for (int j = 0; j < kOutputSize; ++j) {
      const float y = 0.8F * std::tanh(c.row(j).dot(x)) + 0.1F * std::sin(3.0F * x(j));
      out << y << (j + 1 < kOutputSize ? ' ' : '\n');
    }
  }
  out.close();
  std::filesystem::rename(path + ".tmp", path);
  return path;
}

Dataset load_pairs() {
  std::ifstream in(pairs_file());
  int n = 0, ni = 0, no = 0;
  in >> n >> ni >> no;
  if (n != kPairs || ni != kInputSize || no != kOutputSize) throw std::runtime_error("bad pairs file");
  Dataset d;
  d.inputs.resize(kInputSize, n);
  d.targets.resize(kOutputSize, n);
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < kInputSize; ++i) in >> d.inputs(i, k);
    for (int j = 0; j < kOutputSize; ++j) in >> d.targets(j, k);
  }
  d.changes_m = d.targets * 0.1F;
  return d;
}

}  // namespace corvid::bench
