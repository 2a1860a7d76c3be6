// Without libFuzzer (gcc builds): replays every file of the given corpus directories through
// LLVMFuzzerTestOneInput, plus deterministic variants of each (every single-bit flip of the first
// 64 bytes, truncations, and a fixed-seed set of random byte changes), so `make test`
// exercises the same entry point and properties as the clang fuzzers.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::size_t files = 0, runs = 0;
  std::mt19937 rng(12345);
  for (int a = 1; a < argc; ++a) {
    for (const auto& entry : std::filesystem::directory_iterator(argv[a])) {
      if (!entry.is_regular_file()) continue;
      std::ifstream in(entry.path(), std::ios::binary);
      const std::vector<uint8_t> seed((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
      ++files;
      LLVMFuzzerTestOneInput(seed.data(), seed.size());
      ++runs;
      // Truncations: every length of short seeds, 512 evenly spaced ones of longer seeds.
      const std::size_t stride = seed.size() / 512 + 1;
      for (std::size_t len = 0; len < seed.size(); len += stride, ++runs) {
        LLVMFuzzerTestOneInput(seed.data(), len);
      }
      std::vector<uint8_t> v = seed;
      for (std::size_t bit = 0; bit < 8 * std::min<std::size_t>(v.size(), 64); ++bit, ++runs) {
        v[bit / 8] = static_cast<uint8_t>(v[bit / 8] ^ (1u << (bit % 8)));
        LLVMFuzzerTestOneInput(v.data(), v.size());
        v[bit / 8] = static_cast<uint8_t>(v[bit / 8] ^ (1u << (bit % 8)));
      }
      if (v.empty()) continue;
      std::uniform_int_distribution<std::size_t> pos(0, v.size() - 1);
      std::uniform_int_distribution<int> byte(0, 255);
      for (int i = 0; i < 2000; ++i, ++runs) {
        v = seed;
        for (int k = 0; k < 1 + i % 4; ++k) v[pos(rng)] = static_cast<uint8_t>(byte(rng));
        LLVMFuzzerTestOneInput(v.data(), v.size());
      }
    }
  }
  std::printf("replayed %zu seed files, %zu runs\n", files, runs);
  return files > 0 ? 0 : 1;
}
