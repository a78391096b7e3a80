#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "alma/can/bus.hpp"
#include "user_bus.hpp"

namespace alma::can {

std::string DefaultUserPrefix() {
  if (const char* p = std::getenv("ALMA_CAN_PREFIX")) return p;
  if (const char* d = std::getenv("ALMA_DOMAIN_ID")) return std::string("domain") + d + "/";
  return "";
}

std::unique_ptr<Bus> OpenBus(const std::string& spec, const std::string& user_prefix) {
  const auto colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? "user" : spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? spec : spec.substr(colon + 1);
  if (kind == "user") return OpenUserBus(rest, user_prefix.empty() ? DefaultUserPrefix() : user_prefix);
  if (kind == "socketcan") return OpenSocketCanBus(rest);
  throw std::runtime_error("CAN bus '" + spec + "': unknown backend '" + kind + "' (expected socketcan:<ifname> or user:<channel>)");
}

namespace {
int Hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
bool Fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}
}  // namespace

bool ParseFrame(const std::string& text, can_frame& out, std::string* why) {
  out = can_frame{};
  const auto hash = text.find('#');
  if (hash == std::string::npos) return Fail(why, "'" + text + "': expected <id>#<data> (e.g. 123#DEADBEEF)");
  const std::string id = text.substr(0, hash), data = text.substr(hash + 1);
  if (id.size() != 3 && id.size() != 8) return Fail(why, "'" + text + "': the id has 3 (standard) or 8 (extended) hex digits");
  std::uint32_t v = 0;
  for (char c : id) {
    if (Hex(c) < 0) return Fail(why, "'" + text + "': id '" + id + "' is not hexadecimal");
    v = v * 16 + static_cast<std::uint32_t>(Hex(c));
  }
  if (id.size() == 3) {
    if (v > CAN_SFF_MASK) return Fail(why, "'" + text + "': standard id above 7FF");
    out.can_id = v;
  } else {
    if (v > CAN_EFF_MASK) return Fail(why, "'" + text + "': extended id above 1FFFFFFF");
    out.can_id = v | CAN_EFF_FLAG;
  }
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    out.can_id |= CAN_RTR_FLAG;
    return true;
  }
  std::string hex;
  for (char c : data)
    if (c != '.') hex += c;
  if (hex.size() % 2 != 0 || hex.size() > 16) return Fail(why, "'" + text + "': data must be 0..8 bytes of two hex digits");
  for (size_t i = 0; i < hex.size(); i += 2) {
    const int a = Hex(hex[i]), b = Hex(hex[i + 1]);
    if (a < 0 || b < 0) return Fail(why, "'" + text + "': data '" + data + "' is not hexadecimal");
    out.data[i / 2] = static_cast<std::uint8_t>(a * 16 + b);
  }
  out.can_dlc = static_cast<std::uint8_t>(hex.size() / 2);
  return true;
}

std::string FormatFrame(const can_frame& f) {
  char buf[96];
  int n;
  if (f.can_id & CAN_ERR_FLAG) {
    n = std::snprintf(buf, sizeof buf, "ERR %08X [%d]", f.can_id & CAN_ERR_MASK, f.can_dlc);
  } else if (f.can_id & CAN_EFF_FLAG) {
    n = std::snprintf(buf, sizeof buf, "%08X  [%d]", f.can_id & CAN_EFF_MASK, f.can_dlc);
  } else {
    n = std::snprintf(buf, sizeof buf, "%03X   [%d]", f.can_id & CAN_SFF_MASK, f.can_dlc);
  }
  std::string s(buf, static_cast<size_t>(n));
  if (f.can_id & CAN_RTR_FLAG) return s + "  remote request";
  for (int i = 0; i < f.can_dlc && i < 8; ++i) {
    std::snprintf(buf, sizeof buf, " %02X", f.data[i]);
    s += (i == 0 ? " " : "") + std::string(buf);
  }
  if (f.can_id & CAN_ERR_FLAG) {
    if (f.can_id & CAN_ERR_BUSOFF) s += "  bus-off";
    if (f.can_id & CAN_ERR_RESTARTED) s += "  restarted";
    if (f.can_id & CAN_ERR_PROT) s += "  protocol violation";
  }
  return s;
}

}  // namespace alma::can
