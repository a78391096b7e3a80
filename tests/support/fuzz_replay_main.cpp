// Replay driver for fuzz targets in builds without libFuzzer (see alma_add_fuzzer in cmake/AlmaHelpers.cmake).
// Runs LLVMFuzzerTestOneInput on every file of the directories or files given, then on a fixed number of
// deterministic mutations of them (bit flips, truncations, byte insertions), so a crash in a parser of outside
// input shows up in the ordinary test run. ALMA_FUZZ_REPLAY_MUTATIONS overrides the count (default 2000).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

std::vector<std::vector<std::uint8_t>> LoadInputs(int argc, char** argv) {
  std::vector<std::vector<std::uint8_t>> inputs;
  auto load = [&](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    inputs.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path path(argv[i]);
    if (std::filesystem::is_directory(path)) {
      for (const auto& entry : std::filesystem::recursive_directory_iterator(path))
        if (entry.is_regular_file()) load(entry.path());
    } else if (std::filesystem::is_regular_file(path)) {
      load(path);
    } else {
      std::fprintf(stderr, "fuzz replay: no such file or directory: %s\n", argv[i]);
      std::exit(2);
    }
  }
  if (inputs.empty()) inputs.emplace_back();
  return inputs;
}

}  // namespace

int main(int argc, char** argv) {
  const auto inputs = LoadInputs(argc, argv);
  for (const auto& input : inputs) LLVMFuzzerTestOneInput(input.data(), input.size());
  const char* env = std::getenv("ALMA_FUZZ_REPLAY_MUTATIONS");
  const long mutations = env ? std::strtol(env, nullptr, 10) : 2000;
  std::mt19937_64 rng(0xA1A1A1A1u);
  std::vector<std::uint8_t> buffer;
  for (long m = 0; m < mutations; ++m) {
    buffer = inputs[rng() % inputs.size()];
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 4) {
        case 0:
          if (!buffer.empty()) buffer[rng() % buffer.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
          break;
        case 1:
          if (!buffer.empty()) buffer.resize(rng() % buffer.size());
          break;
        case 2:
          buffer.insert(buffer.begin() + static_cast<long>(buffer.empty() ? 0 : rng() % buffer.size()),
                        static_cast<std::uint8_t>(rng()));
          break;
        default:
          if (!buffer.empty()) buffer[rng() % buffer.size()] = static_cast<std::uint8_t>(rng());
          break;
      }
    }
    LLVMFuzzerTestOneInput(buffer.data(), buffer.size());
  }
  std::printf("fuzz replay: %zu inputs, %ld mutations, no crash\n", inputs.size(), mutations);
  return 0;
}
