#include "stride/simhost/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <nlohmann/json.hpp>

#include "stride/core/model/robot_indices.h"
#include "stride/simhost/plant_world.h"
#include "stride/tables/constants.h"

namespace stride::simhost {

using namespace stride::drivers;
namespace cm = stride::core::model;

namespace {

constexpr double kPeriod_s = stride::tables::kControlPeriod_s;
constexpr double kFallComHeight_m = 0.6;
constexpr double kFallTilt_rad = 45.0 * M_PI / 180.0;
// Contact hysteresis for gait events (ground-truth normal force).
constexpr double kTouchdown_N = 50.0;
constexpr double kLiftoff_N = 10.0;

std::vector<std::string> field_names() {
  std::vector<std::string> f = {"t_s"};
  for (int i = 0; i < 15; ++i) f.push_back("q" + std::to_string(i));
  for (int i = 0; i < 14; ++i) f.push_back("u" + std::to_string(i));
  for (const char* n : {"com_x_m", "com_y_m", "com_z_m", "vcom_x_mps", "vcom_y_mps", "vcom_z_mps",
                        "torso_com_x_m", "torso_com_y_m", "torso_com_z_m", "tilt_rad"})
    f.push_back(n);
  for (const char* side : {"L", "R"}) {
    const std::string s = std::string("foot") + side + "_";
    for (const char* n : {"p_x_m", "p_y_m", "p_z_m", "f_x_N", "f_y_N", "f_z_N", "tau_x_Nm", "tau_y_Nm",
                          "tau_z_Nm", "contact", "slip"})
      f.push_back(s + n);
  }
  for (int i = 0; i < 12; ++i) f.push_back("tau_drive" + std::to_string(i) + "_Nm");
  for (int i = 0; i < 12; ++i) f.push_back("tau_applied" + std::to_string(i) + "_Nm");
  for (const char* n : {"push_x_N", "push_y_N", "push_z_N"}) f.push_back(n);
  for (const char* p : {"torso_top", "hipL", "kneeL", "footL", "hipR", "kneeR", "footR"})
    for (const char* a : {"_x_m", "_y_m", "_z_m"}) f.push_back(std::string("pt_") + p + a);
  f.push_back("held");
  return f;
}

template <typename T>
void put(std::FILE* f, const T& v) {
  std::fwrite(&v, sizeof(T), 1, f);
}

}  // namespace

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

SimSession::SimSession(const Scenario& scenario, const BusMap& map, std::span<CanBus* const> raw_buses,
                       const SessionOptions& options)
    : sc_(scenario), map_(map), opt_(options) {
  WorldConfig wc;
  wc.step_s = sc_.step_s;
  // The plant's body, feet, ground and joint friction (plant_world.h).
  apply_plant_to_world(sc_.plant, sc_.seed, &wc);
  world_ = std::make_unique<World>(wc);
  auto q = World::standing_q(sc_.initial.knee_rad, sc_.initial.p_xy_m[0], sc_.initial.p_xy_m[1]);
  // The pose starts on the ground under it (a box the robot stands on; 0 on level ground).
  q[cm::kQTorsoPos + 2] += world_->ground_height_m(sc_.initial.p_xy_m[0], sc_.initial.p_xy_m[1]);
  std::array<double, 14> u{};
  for (int i = 0; i < 3; ++i) u[cm::kUTorsoLinVel + i] = sc_.initial.v_W_mps[i];
  world_->reset(q, u);
  for (std::size_t b = 0; b < raw_buses.size(); ++b) {
    fbus_.push_back(std::make_unique<FaultyBus>(
        *raw_buses[b], [this] { return clock_s_; }, sc_.seed * 1000003ull + b));
    fbus_.back()->set_can_layer(CanLayer{sc_.plant.can.retry_limit, sc_.plant.can.retransmit_s});
    fbus_ptrs_.push_back(fbus_.back().get());
  }
  NodeOptions no;
  no.actuator_lag_s = sc_.actuator_lag_s;
  no.sensors = sc_.plant.sensors;
  no.actuators = sc_.plant.actuators;
  no.seed = sc_.seed;
  nodes_ = std::make_unique<NodeEmulator>(*world_, map_, fbus_ptrs_, no);
  for (const FaultSpec& f : sc_.faults)
    if (f.kind == FaultSpec::Kind::kNode) nodes_->add_fault(f.node);
  commands_sorted_ = sc_.commands;
  std::stable_sort(commands_sorted_.begin(), commands_sorted_.end(),
                   [](const CommandSpec& a, const CommandSpec& b) { return a.t_s < b.t_s; });
  push_start_s_.assign(sc_.pushes.size(), std::numeric_limits<double>::quiet_NaN());
  push_logged_.assign(sc_.pushes.size(), false);
  for (std::size_t i = 0; i < sc_.pushes.size(); ++i)
    if (!sc_.pushes[i].at_phase) push_start_s_[i] = sc_.pushes[i].t_s;
  released_ = !sc_.initial.hold_until_torque;
  const GroundTruth& g = world_->truth();
  com_xy0_ = {g.p_W_com_m[0], g.p_W_com_m[1]};
  if (!opt_.log_path.empty()) {
    log_ = std::fopen(opt_.log_path.c_str(), "wb");
    if (log_ != nullptr) {
      const auto names = field_names();
      nlohmann::json meta;
      meta["fields"] = names;
      meta["scenario"] = sc_.name;
      meta["step_s"] = sc_.step_s;
      meta["control_period_s"] = kPeriod_s;
      std::vector<std::string> bn;
      for (int b = 0; b < map_.num_buses; ++b) bn.emplace_back(map_.buses[b].name.data());
      meta["bus_names"] = bn;
      const std::string js = meta.dump();
      std::fwrite("SSIMLOG1", 1, 8, log_);
      put<std::uint32_t>(log_, 1);
      put<std::uint32_t>(log_, static_cast<std::uint32_t>(names.size()));
      put<std::uint32_t>(log_, static_cast<std::uint32_t>(js.size()));
      std::fwrite(js.data(), 1, js.size(), log_);
      rec_.resize(names.size());
    }
  }
  nodes_->set_frame_tap([this](const FrameEvent& e) { log_frame(e); });
  if (!opt_.defer_boot) {
    nodes_->boot();
    booted_ = true;
  }
  nodes_->service_heartbeats(0.0);  // heartbeats on the session clock from now on
  log_truth();
}

SimSession::~SimSession() { close_log(); }

void SimSession::close_log() {
  if (log_ != nullptr) {
    std::fclose(log_);
    log_ = nullptr;
  }
}

void SimSession::log_frame(const FrameEvent& e) {
  if (e.tx)
    ++frames_tx_;
  else
    ++frames_rx_;
  if (log_ == nullptr || !opt_.log_frames) return;
  put<std::uint8_t>(log_, 2);
  put<double>(log_, e.t_s);
  put<std::uint8_t>(log_, static_cast<std::uint8_t>(e.bus));
  put<std::uint8_t>(log_, e.tx ? 1 : 0);
  put<std::uint32_t>(log_, e.frame.id);
  put<std::uint8_t>(log_, e.frame.len);
  put<std::uint8_t>(log_, e.frame.flags);
  std::fwrite(e.frame.data.data(), 1, e.frame.len, log_);
}

void SimSession::log_truth() {
  if (log_ == nullptr) return;
  const GroundTruth& g = world_->truth();
  std::size_t k = 0;
  auto add = [&](double v) { rec_[k++] = v; };
  add(g.t_s);
  for (double v : g.q) add(v);
  for (double v : g.u) add(v);
  for (double v : g.p_W_com_m) add(v);
  for (double v : g.v_W_com_mps) add(v);
  for (double v : g.p_W_torso_com_m) add(v);
  add(g.tilt_rad);
  for (const FootTruth& f : g.foot) {
    for (double v : f.p_W_m) add(v);
    for (double v : f.f_W_N) add(v);
    for (double v : f.tau_W_Nm) add(v);
    add(f.in_contact ? 1.0 : 0.0);
    add(f.slipping ? 1.0 : 0.0);
  }
  for (double v : nodes_->torque_applied()) add(v);
  for (double v : g.tau_applied) add(v);
  for (double v : g.f_W_push_N) add(v);
  for (const auto& p : g.points_W_m)
    for (double v : p) add(v);
  add(released_ ? 0.0 : 1.0);
  put<std::uint8_t>(log_, 1);
  std::fwrite(rec_.data(), sizeof(double), k, log_);
}

void SimSession::update_bus_faults() {
  const double t = world_->time_s();
  for (std::size_t b = 0; b < fbus_.size(); ++b) {
    BusFaults bf;
    bf.undetected_rate = sc_.plant.can.undetected_rate;
    for (const FaultSpec& f : sc_.faults) {
      if (f.kind != FaultSpec::Kind::kBus || (f.bus >= 0 && f.bus != static_cast<int>(b))) continue;
      if (t < f.t_s || t >= f.t_s + f.duration_s) continue;
      bf.loss_rate = std::max(bf.loss_rate, f.bus_faults.loss_rate);
      bf.corrupt_rate = std::max(bf.corrupt_rate, f.bus_faults.corrupt_rate);
      bf.delay_s = std::max(bf.delay_s, f.bus_faults.delay_s);
      bf.undetected_rate = std::max(bf.undetected_rate, f.bus_faults.undetected_rate);
      bf.bus_off = bf.bus_off || f.bus_faults.bus_off;
    }
    fbus_[b]->set_faults(bf);
  }
}

int SimSession::poll() {
  if (!booted_) {
    nodes_->boot();
    booted_ = true;
  }
  update_bus_faults();
  return nodes_->poll();
}

void SimSession::before_steps() {
  const double t = world_->time_s();
  std::array<double, 3> f{};
  for (std::size_t i = 0; i < sc_.pushes.size(); ++i) {
    const double t0 = push_start_s_[i];
    if (std::isnan(t0)) continue;
    const PushSpec& p = sc_.pushes[i];
    // Active over [t0, t0 + duration), resolved to the integration step.
    if (t + 1e-12 >= t0 && t + 1e-12 < t0 + p.duration_s) {
      for (int k = 0; k < 3; ++k) f[k] += p.force_W_N[k];
      if (!push_logged_[i]) {
        push_logged_[i] = true;
        AppliedPush a;
        a.t_start_s = t;
        a.duration_s = p.duration_s;
        a.force_W_N = p.force_W_N;
        char buf[96];
        if (p.at_phase)
          std::snprintf(buf, sizeof buf, "%.3f s after %s #%d", p.delay_s, to_string(p.event), p.occurrence);
        else
          std::snprintf(buf, sizeof buf, "t=%.3f s", p.t_s);
        a.trigger = buf;
        applied_.push_back(a);
      }
    }
  }
  world_->set_push_force(f);
}

void SimSession::after_period() {
  const GroundTruth& g = world_->truth();
  const double t = g.t_s;
  for (int side = 0; side < 2; ++side) {
    const double fz = g.foot[side].f_W_N[2];
    if (contact_[side] && fz < kLiftoff_N) {
      contact_[side] = false;
      lifted_once_ = true;
      events_.push_back({side == 0 ? GaitEvent::kLeftLiftoff : GaitEvent::kRightLiftoff, t});
    } else if (!contact_[side] && fz > kTouchdown_N) {
      contact_[side] = true;
      if (lifted_once_) ++steps_count_;
      events_.push_back({side == 0 ? GaitEvent::kLeftTouchdown : GaitEvent::kRightTouchdown, t});
    } else {
      continue;
    }
    // Resolve phase-triggered pushes on the event just seen.
    const GaitEvent ev = events_.back().event;
    int nth = 0;
    for (const auto& e : events_) nth += e.event == ev ? 1 : 0;
    for (std::size_t i = 0; i < sc_.pushes.size(); ++i) {
      const PushSpec& p = sc_.pushes[i];
      if (p.at_phase && std::isnan(push_start_s_[i]) && p.event == ev && p.occurrence == nth)
        push_start_s_[i] = t + p.delay_s;
    }
  }
  if (!fell_) {
    const char* why = nullptr;
    if (g.p_W_torso_com_m[2] < kFallComHeight_m)
      why = "torso CoM below 0.6 m";
    else if (g.tilt_rad > kFallTilt_rad)
      why = "torso tilt over 45 deg";
    else if (g.diverged)
      why = "simulation diverged";
    if (why != nullptr) {
      fell_ = true;
      fall_t_ = t;
      fall_reason_ = why;
    }
  }
  com_x_track_.emplace_back(t, g.p_W_com_m[0]);
  if (++periods_ % std::max(1, opt_.log_every_periods) == 0) log_truth();
}

void SimSession::advance_period() {
  clock_s_ += kPeriod_s;
  nodes_->service_heartbeats(clock_s_);
  if (!released_) {
    bool all_torque = true;
    for (int j = 0; j < cm::kNumLegJoints; ++j)
      all_torque = all_torque && nodes_->drive_state(j) == proto::DriveState::kTorque;
    hold_s_ += kPeriod_s;
    if (all_torque || hold_s_ >= sc_.initial.hold_max_s) {
      released_ = true;
    } else {
      return;  // on the hoist: the world stands still
    }
  }
  before_steps();
  nodes_->advance_period();
  after_period();
}

void SimSession::advance_to(double t_wall_s) {
  if (!released_) {  // on the hoist: the world waits, its time origin moves with the wall
    bool all_torque = true;
    for (int j = 0; j < cm::kNumLegJoints; ++j)
      all_torque = all_torque && nodes_->drive_state(j) == proto::DriveState::kTorque;
    hold_s_ = t_wall_s;
    if (!all_torque && hold_s_ < sc_.initial.hold_max_s) {
      clock_s_ = t_wall_s;
      nodes_->service_heartbeats(clock_s_);
      return;
    }
    released_ = true;
  }
  const double t_s = t_wall_s - hold_s_;
  const double step = world_->step_s();
  const double end = std::min(t_s, sc_.duration_s);
  while (world_->time_s() + step <= end + 1e-12) {
    before_steps();
    nodes_->advance_steps(1);
    const std::int64_t n = std::llround(world_->time_s() / step);
    if (n % std::llround(kPeriod_s / step) == 0) after_period();
  }
  clock_s_ = world_->time_s() + hold_s_;
  nodes_->service_heartbeats(clock_s_);
}

bool SimSession::finished() const {
  const double t = world_->time_s();
  if (t >= sc_.duration_s - 1e-9) return true;
  if (fell_ && t >= fall_t_ + sc_.stop_after_fall_s - 1e-9) return true;
  if (const_cast<World&>(*world_).truth().diverged) return true;
  return false;
}

std::vector<CommandSpec> SimSession::take_due_commands() {
  std::vector<CommandSpec> due;
  const double t = world_->time_s();
  while (next_command_ < commands_sorted_.size() && commands_sorted_[next_command_].t_s <= t + 1e-9)
    due.push_back(commands_sorted_[next_command_++]);
  return due;
}

Summary SimSession::summary() const {
  Summary s;
  GroundTruth g = const_cast<World&>(*world_).truth();
  s.scenario = sc_.name;
  s.duration_s = g.t_s;
  s.hold_s = hold_s_;
  s.fell = fell_;
  s.fall_time_s = fall_t_;
  s.fall_reason = fall_reason_;
  s.distance_x_m = g.p_W_com_m[0] - com_xy0_[0];
  s.distance_m = std::hypot(s.distance_x_m, g.p_W_com_m[1] - com_xy0_[1]);
  double a = sc_.speed_window_s[0], b = sc_.speed_window_s[1];
  if (a < 0 || b <= a) {
    a = 0.5 * g.t_s;
    b = g.t_s;
  }
  b = std::min(b, g.t_s);
  s.speed_window_s = {a, b};
  double xa = std::numeric_limits<double>::quiet_NaN(), xb = xa, ta = 0, tb = 0;
  for (const auto& [t, x] : com_x_track_) {
    if (std::isnan(xa) && t >= a - 1e-9) {
      xa = x;
      ta = t;
    }
    if (t <= b + 1e-9) {
      xb = x;
      tb = t;
    }
  }
  s.mean_speed_mps = (!std::isnan(xa) && !std::isnan(xb) && tb > ta) ? (xb - xa) / (tb - ta) : 0.0;
  s.step_count = steps_count_;
  s.pushes = applied_;
  s.frames_rx = frames_rx_;
  s.frames_tx = frames_tx_;
  for (const auto& fb : fbus_) {
    const BusCounters c = fb->counters();
    s.frames_lost += c.lost;
    s.frames_corrupted += c.rx_corrupted;
    s.frames_retransmitted += c.error_frames;
  }
  s.emcy = nodes_->emcy_count();
  s.syncs = nodes_->syncs();
  s.sim_steps = g.steps;
  s.wall_s = wall_s_;
  s.real_time_factor = wall_s_ > 0 ? g.t_s / wall_s_ : 0.0;
  s.cpu_s = cpu_s_;
  s.real_time_factor_cpu = cpu_s_ > 0 ? g.t_s / cpu_s_ : 0.0;
  return s;
}

std::string SimSession::summary_json() const {
  const Summary s = summary();
  nlohmann::json j;
  j["scenario"] = s.scenario;
  j["duration_s"] = s.duration_s;
  j["hoist_s"] = s.hold_s;
  j["fell"] = s.fell;
  j["fall_time_s"] = s.fell ? nlohmann::json(s.fall_time_s) : nlohmann::json(nullptr);
  j["fall_reason"] = s.fell ? nlohmann::json(s.fall_reason) : nlohmann::json(nullptr);
  j["fall_criteria"] = "torso CoM below 0.6 m or torso tilt over 45 deg";
  j["distance_m"] = s.distance_m;
  j["distance_x_m"] = s.distance_x_m;
  j["mean_speed_mps"] = s.mean_speed_mps;
  j["mean_speed_window_s"] = s.speed_window_s;
  j["mean_speed_definition"] = "whole-body CoM x displacement over the window / window length";
  j["step_count"] = s.step_count;
  nlohmann::json pushes = nlohmann::json::array();
  for (const AppliedPush& p : s.pushes) {
    const double fm = std::sqrt(p.force_W_N[0] * p.force_W_N[0] + p.force_W_N[1] * p.force_W_N[1] +
                                p.force_W_N[2] * p.force_W_N[2]);
    pushes.push_back({{"t_start_s", p.t_start_s},
                      {"duration_s", p.duration_s},
                      {"force_W_N", p.force_W_N},
                      {"impulse_Ns", fm * p.duration_s},
                      {"direction_deg", std::atan2(p.force_W_N[1], p.force_W_N[0]) * 180.0 / M_PI},
                      {"trigger", p.trigger}});
  }
  j["pushes_applied"] = pushes;
  j["frames_from_master"] = s.frames_rx;
  j["frames_from_nodes"] = s.frames_tx;
  j["frames_lost"] = s.frames_lost;
  j["frames_corrupted"] = s.frames_corrupted;
  j["frames_retransmitted"] = s.frames_retransmitted;
  j["emcy_sent"] = s.emcy;
  j["sync_periods"] = s.syncs;
  j["sim_steps"] = s.sim_steps;
  j["step_s"] = sc_.step_s;
  j["wall_s"] = s.wall_s;
  j["real_time_factor"] = s.real_time_factor;
  j["cpu_s"] = s.cpu_s;
  j["real_time_factor_cpu"] = s.real_time_factor_cpu;
  j["plant"] = nlohmann::json::parse(plant_to_json(sc_.plant));
  return j.dump(2);
}

}  // namespace stride::simhost
