#include "stride/firmware/commands.h"

#include <cmath>
#include <cstdlib>

namespace stride::firmware {

namespace {
bool word(const char* t, std::size_t len, const char* w, std::size_t& rest) noexcept {
  std::size_t n = 0;
  while (w[n] != '\0') ++n;
  if (len < n) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (t[i] != w[i]) return false;
  if (len > n && t[n] != ' ' && t[n] != '\n' && t[n] != '\t') return false;
  rest = n;
  return true;
}
}  // namespace

bool parse_command(const char* text, std::size_t len, Command& out, const char** why) noexcept {
  while (len > 0 && (text[len - 1] == '\n' || text[len - 1] == ' ' || text[len - 1] == '\0')) --len;
  std::size_t n = 0;
  out = Command{};
  *why = "";
  if (word(text, len, "start", n))
    out.kind = CommandKind::kStartWalking;
  else if (word(text, len, "stop", n))
    out.kind = CommandKind::kStop;
  else if (word(text, len, "stand", n))
    out.kind = CommandKind::kStand;
  else if (word(text, len, "reset", n))
    out.kind = CommandKind::kReset;
  else if (word(text, len, "estop", n))
    out.kind = CommandKind::kEStop;
  else if (word(text, len, "vdes", n)) {
    char buf[32];
    std::size_t k = 0;
    std::size_t i = n;
    while (i < len && text[i] == ' ') ++i;
    while (i < len && k + 1 < sizeof(buf)) buf[k++] = text[i++];
    buf[k] = '\0';
    if (k == 0) {
      *why = "vdes needs a value in m/s";
      return false;
    }
    char* end = nullptr;
    const double v = std::strtod(buf, &end);
    if (end == buf || *end != '\0' || !std::isfinite(v)) {
      *why = "vdes: not a number";
      return false;
    }
    out.kind = CommandKind::kSetVdes;
    out.value = v;
    return true;
  } else {
    *why = "unknown command (start, stop, stand, reset, estop, vdes <m/s>, status)";
    return false;
  }
  if (n != len) {
    *why = "this command takes no argument";
    return false;
  }
  return true;
}

}  // namespace stride::firmware
