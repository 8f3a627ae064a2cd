#pragma once
/// @file
/// CanRobotIo: RobotIo over the drivers' CanBus set and the Stride CAN protocol
/// (drivers/PROTOCOL.md). Per cycle:
///  - read(): drains every bus (at most kMaxBatches x kBatch frames per bus per
///    cycle: bounded), decodes with proto::decode, applies the calibration
///    (q = sign * (raw - offset), qd and tau times sign) and updates node health
///    (data, heartbeat, EMCY), bus-off flags and a hardware e-stop seen on a bus;
///  - write(): one JointCommand per joint drive (the torque-enable handshake:
///    kEnableRequest until the drive reports kEnabled, then kTorque; kDamping in
///    safe stop; kDisable otherwise), the e-stop frame when asked, then SYNC on
///    every bus (commands take effect at that SYNC; nodes sample and answer).
///  - wait_step() (lockstep): drains until every node has answered the last
///    SYNC (its sync counter), or a timeout.
/// configure()/activate() are not RT-safe (filters, restart policy, joint
/// configuration, NMT start); read()/write() are RT-safe (no heap, bus I/O only).
/// wait_step() blocks in CanBus::wait_readable() (lockstep only).

#include <array>
#include <cstdint>
#include <span>

#include "stride/drivers/bus_map.h"
#include "stride/drivers/can_bus.h"
#include "stride/drivers/protocol.h"
#include "stride/firmware/config.h"
#include "stride/firmware/robot_io.h"

namespace stride::firmware {

/// A configuration for CanRobotIo alone over the buses and nodes of `map`: identity
/// calibration, every drive given the same command clip and safe damping, the default
/// limits. For masters without the firmware's config file (test masters, simhost's
/// in-process runner). Not RT-safe.
[[nodiscard]] FirmwareConfig master_config_for(const stride::drivers::BusMap& map, double tau_cmd_max_Nm,
                                               double safe_kd_Nms_per_rad, int drive_cmd_timeout_syncs);

class CanRobotIo final : public RobotIo {
 public:
  static constexpr int kBatch = 32;
  static constexpr int kMaxBatches = 4;

  /// `buses[b]` serves cfg.buses[b]; non-owning, must outlive this. Not RT-safe.
  [[nodiscard]] stride::core::Status configure(const FirmwareConfig& cfg,
                                               std::span<stride::drivers::CanBus* const> buses);
  /// Sends each drive its JointConfig (torque clip, safe damping) and NMT start. Not RT-safe.
  [[nodiscard]] stride::core::Status activate();
  /// NMT stop to every node. Not RT-safe.
  void deactivate();

  void read(std::int64_t now_ns, Measurements& m) noexcept override;
  void write(std::int64_t now_ns, const ActuatorCommands& c) noexcept override;
  bool wait_step(std::int64_t timeout_ns) noexcept override;

  [[nodiscard]] const stride::drivers::proto::CodecCounters& codec_counters() const noexcept {
    return codec_;
  }
  [[nodiscard]] std::uint64_t tx_dropped() const noexcept { return tx_dropped_; }
  [[nodiscard]] std::uint8_t sync_counter() const noexcept { return sync_; }

 private:
  void drain() noexcept;
  void apply(const stride::drivers::CanFrame& f) noexcept;
  [[nodiscard]] bool step_complete() const noexcept;
  [[nodiscard]] double period_s(std::uint32_t cycles) const noexcept;
  void accept(int slot) noexcept;  ///< a sample taken: the node is fresh this cycle
  void reject(int slot) noexcept;  ///< an implausible sample: counted, held, kept to be confirmed

  const FirmwareConfig* cfg_ = nullptr;
  std::array<stride::drivers::CanBus*, kMaxBuses> buses_{};
  int num_buses_ = 0;
  /// node id (0..127) -> index in cfg.nodes, or -1.
  std::array<std::int8_t, 128> node_slot_{};
  Measurements m_{};                        ///< accumulated state (raw -> calibrated)
  std::array<bool, kMaxNodes> got_data_{};  ///< data since the last read()
  std::array<bool, kMaxNodes> got_heartbeat_{};
  std::array<std::uint8_t, kMaxNodes> node_sync_{};  ///< sync counter of each node's last data
  std::array<std::uint8_t, kMaxNodes> step_mask_{};  ///< frames seen for node_sync_ (lockstep completeness)
  std::array<stride::drivers::proto::DriveState, kNumJoints> drive_state_{};
  // Sample plausibility: the last accepted sample's age, and a rejected sample kept to be
  // confirmed by the next one (two consistent samples in a row are real).
  std::array<std::uint32_t, kMaxNodes> cycles_since_accept_{};
  std::array<bool, kMaxNodes> accepted_once_{};
  std::array<bool, kMaxNodes> pending_valid_{};
  std::array<stride::core::supervisor::JointSample, kMaxNodes> pending_joint_{};
  std::array<double, kMaxNodes> pending_fz_N_{};
  std::array<bool, kMaxNodes> sensor_fault_{};  ///< an IMU / foot node reported a sensor fault: data held
  std::uint32_t rx_implausible_ = 0;
  stride::drivers::proto::CodecCounters codec_{};
  std::uint32_t rx_frames_ = 0;
  std::uint32_t rx_rejected_ = 0;
  bool hw_estop_ = false;
  std::uint8_t sync_ = 0;  ///< counter of the last SYNC sent (0: none yet)
  std::uint64_t tx_dropped_ = 0;
};

}  // namespace stride::firmware
