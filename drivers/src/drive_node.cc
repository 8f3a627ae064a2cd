// The node-side protocol state machine (see drive_node.h).
#include "stride/drivers/drive_node.h"

namespace stride::drivers {

using namespace proto;

namespace {
constexpr DriveEmcy emcy(EmcyCode code, std::uint32_t detail = 0) noexcept {
  return DriveEmcy{true, code, detail};
}
}  // namespace

NmtState nmt_after(NmtCommand c) noexcept {
  switch (c) {
    case NmtCommand::kStart:
      return NmtState::kOperational;
    case NmtCommand::kStop:
      return NmtState::kStopped;
    case NmtCommand::kEnterPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      return NmtState::kPreOperational;
  }
  return NmtState::kPreOperational;
}

DriveEmcy DriveNode::on_estop(std::uint8_t reason) noexcept {
  if (state_ == DriveState::kEstop) return {};
  state_ = DriveState::kEstop;
  return emcy(EmcyCode::kEstopReceived, reason);
}

void DriveNode::on_nmt(NmtCommand c, NmtState nmt_now) noexcept {
  if (c == NmtCommand::kResetNode) *this = DriveNode(defaults_);
  if (nmt_now != NmtState::kOperational) {
    if (state_ != DriveState::kEstop && state_ != DriveState::kFault) state_ = DriveState::kDisabled;
    have_pending_ = false;
  }
}

DriveEmcy DriveNode::on_sync(std::uint8_t counter, bool operational) noexcept {
  DriveEmcy out{};
  const bool fresh = operational && have_pending_ && pending_.sync_counter == counter;
  cmd_stale_ = !fresh;
  if (fresh) {
    stale_ = 0;
    latched_ = pending_;
    const JointControl c = pending_.control;
    if (state_ == DriveState::kEstop) {
      // latched until NMT reset node
    } else if (state_ == DriveState::kFault) {
      if (c == JointControl::kDisable && !fault_active_) {
        state_ = DriveState::kDisabled;
        out = emcy(EmcyCode::kNoError);  // error reset
      }
    } else if (c == JointControl::kDisable) {
      state_ = DriveState::kDisabled;
    } else if (c == JointControl::kEnableRequest) {
      if (state_ == DriveState::kDisabled) {
        if (configured_)
          state_ = DriveState::kEnabled;
        else
          out = emcy(EmcyCode::kEnableRefused);
      }
    } else if (c == JointControl::kTorque) {
      if (state_ == DriveState::kEnabled || state_ == DriveState::kTorque || state_ == DriveState::kDamping) {
        state_ = DriveState::kTorque;
        rejected_reported_ = false;
      } else if (!rejected_reported_) {
        out = emcy(EmcyCode::kCommandRejected);
        rejected_reported_ = true;
      }
    } else if (c == JointControl::kDamping) {
      if (state_ != DriveState::kDisabled) state_ = DriveState::kDamping;
    }
  } else if (state_ == DriveState::kTorque) {
    const int limit = configured_ ? (config_.cmd_timeout_syncs > 1 ? config_.cmd_timeout_syncs : 1) : 2;
    if (++stale_ >= limit) {
      state_ = DriveState::kDamping;
      out = emcy(EmcyCode::kRpdoTimeout, static_cast<std::uint32_t>(stale_));
    }
  }
  have_pending_ = false;
  return out;
}

DriveEmcy DriveNode::set_fault(bool active, std::uint32_t joint) noexcept {
  DriveEmcy out{};
  if (active && !fault_active_ && state_ != DriveState::kEstop) {
    state_ = DriveState::kFault;
    out = emcy(EmcyCode::kValveFault, joint);
  }
  fault_active_ = active;
  return out;
}

DriveEmcy DriveNode::on_sync_lost(std::uint32_t joint) noexcept {
  if (state_ != DriveState::kTorque) return {};
  state_ = DriveState::kDamping;
  return emcy(EmcyCode::kHeartbeatLost, joint);
}

double DriveNode::torque_demand_Nm(double qd_radps) const noexcept {
  if (state_ == DriveState::kTorque) return latched_.tau_Nm;
  if (state_ == DriveState::kDamping) return -config_.kd_safe_Nmspr * qd_radps;
  return 0.0;
}

}  // namespace stride::drivers
