// `alma can dump` / `alma can send`: candump / cansend on either bus backend (socketcan:<if> or user:<channel>).
#include <csignal>
#include <iostream>
#include <memory>

#include "alma/can/bus.hpp"
#include "alma/can/protocol.hpp"
#include "alma/cli/registry.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

void AddCan(CLI::App& parent) {
  auto* can = parent.add_subcommand("can", "CAN bus tools (docs/can-protocol.md)");
  can->require_subcommand(1);
  struct Options {
    std::string bus, frame, prefix;
    int count = 0, bus_off_ms = 0, corrupt = 0;
    double duration = 0;
    bool decode = false;
  };
  auto o = std::make_shared<Options>();
  auto* dump = can->add_subcommand("dump", "print every frame on a bus (like candump)");
  dump->add_option("bus", o->bus, "socketcan:<ifname> or user:<channel> (a bare name is a user channel)")->required();
  dump->add_option("-n,--count", o->count, "stop after N frames (0: until Ctrl-C)");
  dump->add_option("--duration", o->duration, "stop after S seconds (0: until Ctrl-C)");
  dump->add_option("--prefix", o->prefix, "user-space bus namespace prefix (tests)");
  dump->add_flag("--decode", o->decode, "name the protocol frame kind and node");
  dump->callback([o] {
    std::unique_ptr<alma::can::Bus> bus;
    try {
      bus = alma::can::OpenBus(o->bus, o->prefix);
    } catch (const std::exception& e) {
      std::cerr << "alma can dump: " << e.what() << "\n";
      throw alma::cli::ExitCode(2);
    }
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    const auto start = std::chrono::steady_clock::now();
    int n = 0;
    while (!g_stop && (o->count == 0 || n < o->count)) {
      if (o->duration > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > o->duration) break;
      can_frame f;
      if (bus->Receive(f, 100000) != alma::can::BusResult::kOk) continue;
      std::cout << "  " << o->bus << "  " << alma::can::FormatFrame(f);
      if (o->decode) {
        int node = 0;
        static const char* kinds[] = {"unknown", "STATUS", "COMMAND", "CONTROL", "error"};
        const auto k = alma::can::Classify(f, &node);
        std::cout << "   " << kinds[static_cast<int>(k)];
        if (k == alma::can::FrameKind::kStatus || k == alma::can::FrameKind::kCommand || k == alma::can::FrameKind::kControl)
          std::cout << " node " << node;
      }
      std::cout << std::endl;
      ++n;
    }
  });
  auto* send = can->add_subcommand("send", "send one frame (like cansend: 123#DEADBEEF) or inject a bus-off");
  send->add_option("bus", o->bus, "socketcan:<ifname> or user:<channel>")->required();
  send->add_option("frame", o->frame, "<id>#<data>: 3 hex digits (standard) or 8 (extended), 0..8 data bytes, #R remote");
  send->add_option("--prefix", o->prefix, "user-space bus namespace prefix (tests)");
  send->add_option("--bus-off", o->bus_off_ms, "user-space bus only: every endpoint goes bus-off for MS milliseconds");
  send->callback([o] {
    try {
      if (o->bus_off_ms > 0) {
        const std::string ch = o->bus.rfind("user:", 0) == 0 ? o->bus.substr(5) : o->bus;
        if (o->bus.rfind("socketcan:", 0) == 0) throw std::runtime_error("--bus-off needs a user-space bus");
        if (!alma::can::InjectUserBusOff(ch, o->bus_off_ms, o->prefix)) throw std::runtime_error("no endpoint on " + o->bus);
        return;
      }
      can_frame f;
      std::string why;
      if (!alma::can::ParseFrame(o->frame, f, &why)) throw std::runtime_error(why);
      auto bus = alma::can::OpenBus(o->bus, o->prefix);
      if (bus->Send(f) != alma::can::BusResult::kOk) throw std::runtime_error("the bus refused the frame (bus-off?)");
    } catch (const std::exception& e) {
      std::cerr << "alma can send: " << e.what() << "\n";
      throw alma::cli::ExitCode(2);
    }
  });
}

}  // namespace

ALMA_CLI_COMMAND("", AddCan);
