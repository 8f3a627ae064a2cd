// DBC generation from the protocol's signal table (protocol_signals.h).
#include <cstdio>
#include <string>

#include "stride/drivers/protocol_signals.h"

namespace stride::drivers::proto {
namespace {
std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}
}  // namespace

std::string generate_dbc() {
  std::string o;
  o += "VERSION \"stride-1\"\n\n";
  o += "NS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\n";
  o += "BS_:\n\n";
  o += "BU_: MASTER";
  for (std::uint8_t n : kAllNodes) o += std::string(" ") + node_name(n);
  o += "\n\n";
  std::string comments, values;
  for (const MessageDef& m : kMessages) {
    for (int pass = 0; pass < 128; ++pass) {
      std::uint8_t node = 0;
      std::string name = m.name;
      if (m.nodes != NodeClass::kNone) {
        if (pass >= proto::kNumNodes) break;
        node = kAllNodes[static_cast<std::size_t>(pass)];
        if (!in_class(m.nodes, node)) continue;
        name += std::string("_") + node_name(node);
      } else if (pass > 0) {
        break;
      }
      const std::uint32_t id = m.cob_base + node;
      const std::string sender = m.from_master ? "MASTER" : node_name(node);
      const std::string receiver = m.from_master ? (node != 0 ? node_name(node) : "Vector__XXX") : "MASTER";
      o += "BO_ " + std::to_string(id) + " " + name + ": " + std::to_string(m.dlc) + " " + sender + "\n";
      for (std::uint8_t i = 0; i < m.num_signals; ++i) {
        const SignalDef& s = m.signals[i];
        o += " SG_ " + std::string(s.name) + " : " + std::to_string(s.start_bit) + "|" +
             std::to_string(s.bits) + "@1" + (s.is_signed ? "-" : "+") + " (" + num(s.scale) + ",0) [" +
             num(s.min) + "|" + num(s.max) + "] \"" + s.unit + "\" " + receiver + "\n";
      }
      o += "\n";
      comments += "CM_ BO_ " + std::to_string(id) + " \"" + m.comment + "\";\n";
      if (m.kind == MsgKind::kJointState)
        values += "VAL_ " + std::to_string(id) +
                  " drive_state 0 \"disabled\" 1 \"enabled\" 2 \"torque\" 3 \"damping\" 4 \"fault\" 5 "
                  "\"estop\" ;\n";
      if (m.kind == MsgKind::kJointCommand)
        values += "VAL_ " + std::to_string(id) +
                  " control 0 \"disable\" 1 \"enable_request\" 2 \"torque\" 3 \"damping\" ;\n";
      if (m.kind == MsgKind::kHeartbeat)
        values += "VAL_ " + std::to_string(id) +
                  " nmt_state 0 \"boot_up\" 4 \"stopped\" 5 \"operational\" 127 \"pre_operational\" ;\n";
    }
  }
  o += comments + "\n" + values;
  return o;
}

}  // namespace stride::drivers::proto
