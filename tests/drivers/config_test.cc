// Bus map (JSON vs default), worst-case bus load budget, and the DBC file
// round trip against the codec.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "stride/drivers/bus_map_io.h"
#include "stride/drivers/busload.h"
#include "stride/drivers/frame_timing.h"
#include "stride/drivers/protocol_signals.h"

using namespace stride::drivers;
using namespace stride::drivers::proto;

#ifndef STRIDE_DBC_PATH
#error "STRIDE_DBC_PATH"
#endif

TEST(BusMap, ConfigFileEqualsDefault) {
  BusMap m;
  std::string err;
  ASSERT_TRUE(load_bus_map(default_bus_map_path(), m, &err)) << err;
  const BusMap d = default_bus_map();
  EXPECT_EQ(m.num_buses, d.num_buses);
  EXPECT_EQ(m.bus_of_node, d.bus_of_node);
  EXPECT_DOUBLE_EQ(m.cycle_rate_Hz, d.cycle_rate_Hz);
  for (int b = 0; b < d.num_buses; ++b) {
    EXPECT_EQ(std::string(m.buses[b].name.data()), std::string(d.buses[b].name.data()));
    EXPECT_EQ(m.buses[b].bitrate_bps, d.buses[b].bitrate_bps);
  }
  BusMap back;
  ASSERT_TRUE(parse_bus_map(bus_map_to_json(d), back, &err)) << err;
  EXPECT_EQ(back.bus_of_node, d.bus_of_node);
}

TEST(BusMap, RejectsBadMaps) {
  BusMap m;
  std::string err;
  EXPECT_FALSE(parse_bus_map("{", m, &err));
  EXPECT_FALSE(parse_bus_map(R"({"buses":[{"name":"can0","nodes":["L_KNEE"]}]})", m, &err));  // nodes missing
  EXPECT_NE(err.find("on no bus"), std::string::npos);
  EXPECT_FALSE(parse_bus_map(R"({"buses":[{"name":"can0","nodes":["NOPE"]}]})", m, &err));
}

TEST(BusLoad, DefaultMapAtOrUnderHalfOnEveryBus) {
  const auto loads = compute_bus_load(default_bus_map());
  ASSERT_EQ(loads.size(), 4u);
  int nodes = 0;
  for (const BusLoad& L : loads) {
    EXPECT_LE(L.load, 0.50) << L.name;
    EXPECT_GT(L.load, 0.30) << L.name;  // the budget is really used (sanity)
    nodes += L.nodes;
  }
  EXPECT_EQ(nodes, kNumNodes);
}

TEST(BusLoad, AllJointsOnOneClassicBusDoNotFit) {
  // DESIGN.md section 7: 12 joints with one command + one state frame each at
  // 400 Hz need 126-153 % of one 1 Mbit/s bus.
  BusMap one = default_bus_map();
  one.num_buses = 1;
  one.bus_of_node.fill(0);
  const auto loads = compute_bus_load(one);
  EXPECT_GT(loads[0].load, 1.0);
  double joints_only = 0.0;
  for (const BusLoadItem& it : loads[0].items)
    if (it.what.rfind("JOINT_", 0) == 0) joints_only += it.bits_per_s;
  EXPECT_NEAR(joints_only / 1e6, 24 * 135 * 400 / 1e6, 1e-9);  // 129.6 %
}

// ---- DBC ---------------------------------------------------------------------

namespace {
struct DbcSignal {
  std::string name;
  int start = 0, bits = 0;
  bool is_signed = false;
  double factor = 1.0, offset = 0.0, min = 0.0, max = 0.0;
};
struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::vector<DbcSignal> signals;
};

std::map<std::uint32_t, DbcMessage> parse_dbc(const std::string& text) {
  std::map<std::uint32_t, DbcMessage> out;
  std::istringstream in(text);
  std::string line;
  DbcMessage* cur = nullptr;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tok;
    ls >> tok;
    if (tok == "BO_") {
      DbcMessage m;
      std::string name;
      ls >> m.id >> name >> m.dlc;
      m.name = name.substr(0, name.size() - 1);
      cur = &(out[m.id] = m);
    } else if (tok == "SG_" && cur != nullptr) {
      DbcSignal s;
      std::string colon, layout, scale, range;
      ls >> s.name >> colon >> layout >> scale >> range;
      std::sscanf(layout.c_str(), "%d|%d@1", &s.start, &s.bits);
      s.is_signed = layout.back() == '-';
      std::sscanf(scale.c_str(), "(%lf,%lf)", &s.factor, &s.offset);
      std::sscanf(range.c_str(), "[%lf|%lf]", &s.min, &s.max);
      cur->signals.push_back(s);
    } else if (tok.empty()) {
      cur = nullptr;
    }
  }
  return out;
}

double dbc_get(const CanFrame& f, const DbcSignal& s) {
  std::uint64_t raw = 0;
  for (int i = 0; i < 8; ++i)
    raw |= static_cast<std::uint64_t>(f.data[static_cast<std::size_t>(i)]) << (8 * i);
  std::uint64_t v = (raw >> s.start) & ((s.bits == 64) ? ~0ULL : ((1ULL << s.bits) - 1));
  std::int64_t sv = static_cast<std::int64_t>(v);
  if (s.is_signed && (v >> (s.bits - 1)) != 0) sv -= static_cast<std::int64_t>(1ULL << s.bits);
  return static_cast<double>(sv) * s.factor + s.offset;
}

void dbc_set(CanFrame& f, const DbcSignal& s, double phys) {
  std::uint64_t raw = 0;
  for (int i = 0; i < 8; ++i)
    raw |= static_cast<std::uint64_t>(f.data[static_cast<std::size_t>(i)]) << (8 * i);
  const std::int64_t r = std::llround((phys - s.offset) / s.factor);
  const std::uint64_t mask = (s.bits == 64) ? ~0ULL : ((1ULL << s.bits) - 1);
  raw = (raw & ~(mask << s.start)) | ((static_cast<std::uint64_t>(r) & mask) << s.start);
  for (int i = 0; i < 8; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(raw >> (8 * i));
}

/// The codec's decoded values, named as the DBC signals.
std::map<std::string, double> codec_values(const Message& m) {
  std::map<std::string, double> v;
  switch (m.id.kind) {
    case MsgKind::kSync:
      v["counter"] = m.sync.counter;
      break;
    case MsgKind::kNmt:
      v["command"] = static_cast<double>(m.nmt.command);
      v["node"] = m.nmt.node;
      break;
    case MsgKind::kEstop:
      v["magic0"] = kEstopMagic0;
      v["magic1"] = kEstopMagic1;
      v["reason"] = m.estop.reason;
      v["source"] = m.estop.source;
      break;
    case MsgKind::kEmcy:
      v["error_code"] = static_cast<double>(m.emcy.code);
      v["error_register"] = m.emcy.error_register;
      v["state"] = m.emcy.state;
      v["detail"] = m.emcy.detail;
      break;
    case MsgKind::kJointCommand:
      v["tau_Nm"] = m.joint_command.tau_Nm;
      v["q_des_rad"] = m.joint_command.q_des_rad;
      v["qd_des_radps"] = m.joint_command.qd_des_radps;
      v["control"] = static_cast<double>(m.joint_command.control);
      v["sync_counter"] = m.joint_command.sync_counter;
      break;
    case MsgKind::kJointState:
      v["q_rad"] = m.joint_state.q_rad;
      v["qd_radps"] = m.joint_state.qd_radps;
      v["tau_Nm"] = m.joint_state.tau_Nm;
      v["drive_state"] = static_cast<double>(m.joint_state.state);
      v["pressure_ok"] = (m.joint_state.flags & kJsPressureOk) ? 1 : 0;
      v["saturated"] = (m.joint_state.flags & kJsSaturated) ? 1 : 0;
      v["cmd_stale"] = (m.joint_state.flags & kJsCmdStale) ? 1 : 0;
      v["at_limit"] = (m.joint_state.flags & kJsLimit) ? 1 : 0;
      v["sync_counter"] = m.joint_state.sync_counter;
      break;
    case MsgKind::kJointConfig:
    case MsgKind::kJointConfigAck:
      v["tau_max_Nm"] = m.joint_config.tau_max_Nm;
      v["kd_safe_Nmspr"] = m.joint_config.kd_safe_Nmspr;
      v["cmd_timeout_syncs"] = m.joint_config.cmd_timeout_syncs;
      v["flags"] = m.joint_config.flags;
      v["config_id"] = m.joint_config.config_id;
      break;
    case MsgKind::kImuGyro:
      v["w_x_radps"] = m.imu_gyro.w_I_radps[0];
      v["w_y_radps"] = m.imu_gyro.w_I_radps[1];
      v["w_z_radps"] = m.imu_gyro.w_I_radps[2];
      v["status"] = m.imu_gyro.status;
      v["sync_counter"] = m.imu_gyro.sync_counter;
      break;
    case MsgKind::kImuAccel:
      v["f_x_mps2"] = m.imu_accel.f_I_mps2[0];
      v["f_y_mps2"] = m.imu_accel.f_I_mps2[1];
      v["f_z_mps2"] = m.imu_accel.f_I_mps2[2];
      v["status"] = m.imu_accel.status;
      v["sync_counter"] = m.imu_accel.sync_counter;
      break;
    case MsgKind::kImuQuat:
      v["q_w"] = m.imu_quat.q_WI[0];
      v["q_x"] = m.imu_quat.q_WI[1];
      v["q_y"] = m.imu_quat.q_WI[2];
      v["q_z"] = m.imu_quat.q_WI[3];
      break;
    case MsgKind::kFootForce:
      v["f_x_N"] = m.foot_force.f_N[0];
      v["f_y_N"] = m.foot_force.f_N[1];
      v["f_z_N"] = m.foot_force.f_N[2];
      v["status"] = m.foot_force.status;
      v["sync_counter"] = m.foot_force.sync_counter;
      break;
    case MsgKind::kFootMoment:
      v["tau_x_Nm"] = m.foot_moment.tau_Nm[0];
      v["tau_y_Nm"] = m.foot_moment.tau_Nm[1];
      v["tau_z_Nm"] = m.foot_moment.tau_Nm[2];
      v["status"] = m.foot_moment.status;
      v["sync_counter"] = m.foot_moment.sync_counter;
      break;
    case MsgKind::kHeartbeat:
      v["nmt_state"] = static_cast<double>(m.heartbeat.state);
      break;
    case MsgKind::kUnknown:
      break;
  }
  return v;
}

std::string read_file(const char* p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Dbc, CheckedInFileIsTheGeneratedOne) {
  EXPECT_EQ(read_file(STRIDE_DBC_PATH), generate_dbc())
      << "drivers/stride.dbc is stale: regenerate with stride-dbc drivers/stride.dbc";
}

TEST(Dbc, RoundTripsAgainstTheCodec) {
  const auto dbc = parse_dbc(read_file(STRIDE_DBC_PATH));
  // Every message id the codec knows is in the DBC, with the codec's DLC.
  int ids = 0;
  for (std::uint32_t id = 0; id < 0x800; ++id) {
    const MsgId k = classify(id);
    if (k.kind == MsgKind::kUnknown) {
      EXPECT_EQ(dbc.count(id), 0u) << id;
      continue;
    }
    ++ids;
    ASSERT_EQ(dbc.count(id), 1u) << "id 0x" << std::hex << id;
    EXPECT_EQ(dbc.at(id).dlc, dlc_of(k.kind)) << id;
  }
  EXPECT_EQ(static_cast<std::size_t>(ids), dbc.size());
  // Random valid frames: DBC decode == codec decode, and DBC re-encode of the
  // codec's values gives the same bytes.
  std::mt19937_64 rng(7);
  int checked = 0;
  for (const auto& [id, msg] : dbc) {
    int valid = 0;
    for (int trial = 0; trial < 4000 && valid < 200; ++trial) {
      CanFrame f;
      f.id = id;
      f.len = static_cast<std::uint8_t>(msg.dlc);
      for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
      for (int i = f.len; i < 64; ++i) f.data[static_cast<std::size_t>(i)] = 0;
      // Bias enumerations and counters into range so that enough frames are valid.
      for (const DbcSignal& s : msg.signals)
        if (s.bits <= 8 && !s.is_signed && s.max >= s.min && s.max < 255)
          dbc_set(f, s, s.min + static_cast<double>(rng() % static_cast<std::uint64_t>(s.max - s.min + 1)));
      if (classify(id).kind == MsgKind::kImuQuat) {
        dbc_set(f, msg.signals[0], 1.0);
        for (int i = 1; i < 4; ++i) dbc_set(f, msg.signals[static_cast<std::size_t>(i)], 0.0);
      }
      if (classify(id).kind == MsgKind::kNmt) {
        static constexpr std::uint8_t kCmds[] = {0x01, 0x02, 0x80, 0x81, 0x82};
        f.data[0] = kCmds[rng() % 5];
        f.data[1] = (rng() % 2) ? 0 : kAllNodes[rng() % kAllNodes.size()];
      }
      if (classify(id).kind == MsgKind::kEstop) {
        f.data[0] = kEstopMagic0;
        f.data[1] = kEstopMagic1;
      }
      Message m;
      if (decode(f, m) != DecodeError::kOk) continue;
      ++valid;
      const auto cv = codec_values(m);
      CanFrame g;
      g.id = id;
      g.len = f.len;
      for (const DbcSignal& s : msg.signals) {
        ASSERT_EQ(cv.count(s.name), 1u) << msg.name << "." << s.name;
        const double dv = dbc_get(f, s);
        EXPECT_NEAR(dv, cv.at(s.name), 1e-9 * (1 + std::fabs(dv))) << msg.name << "." << s.name;
        EXPECT_GE(dv, s.min - 1e-9) << msg.name << "." << s.name;
        EXPECT_LE(dv, s.max + 1e-9) << msg.name << "." << s.name;
        dbc_set(g, s, cv.at(s.name));
      }
      // Bits not covered by a DBC signal (JointState bit 55) must be zero in valid frames.
      EXPECT_TRUE(same_frame(f, g)) << msg.name;
    }
    EXPECT_GT(valid, 20) << msg.name;
    checked += valid;
  }
  EXPECT_GT(checked, 5000);
}
