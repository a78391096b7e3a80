// recorder_synthetic_stack SECONDS COUNTS_JSON: publishes the synthetic stack traffic (synthetic_stack.hpp) once
// every topic has a subscriber (the recorder), then writes {"sent": {"topic": n, ...}, "refused": {...}} to
// COUNTS_JSON (refused: Publish() calls DDS refused).
#include "synthetic_stack.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::cerr << "usage: recorder_synthetic_stack SECONDS COUNTS_JSON [SHM_SEGMENT_MB]\n";
    return 2;
  }
  const double seconds = std::atof(argv[1]);
  alma::runtime::TransportConfig transport = alma::runtime::DefaultTransportConfig();
  if (argc == 4) transport.shm_segment_bytes = static_cast<uint32_t>(std::atof(argv[3]) * 1024 * 1024);
  alma::runtime::Participant p("synthetic_stack", transport);
  alma::recorder::testing::SyntheticStack stack(p);
  const uint64_t end = alma::runtime::SteadyNowNs() + 30'000'000'000ull;
  while (!stack.Matched()) {
    if (alma::runtime::SteadyNowNs() > end) {
      std::cerr << "recorder_synthetic_stack: no subscriber on every topic after 30 s\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Matching is not symmetric in time: the recorder's readers must match these writers too.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  stack.Run(seconds);
  // Reliable writers repair what a loaded recorder missed of the last samples (heartbeat period 100 ms).
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::ofstream out(argv[2]);
  auto write = [&](const char* key, const std::map<std::string, uint64_t>& counts) {
    out << "\"" << key << "\": {";
    bool first = true;
    for (const auto& [topic, n] : counts) {
      out << (first ? "" : ", ") << "\"" << topic << "\": " << n;
      first = false;
    }
    out << "}";
  };
  out << "{";
  write("sent", stack.sent);
  out << ", ";
  write("refused", stack.refused);
  out << "}\n";
  return out ? 0 : 1;
}
