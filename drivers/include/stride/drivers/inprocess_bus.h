#pragma once
/// @file
/// InProcessBus: endpoints of one in-memory hub, for fast experiments and
/// tests where the firmware cycle and the emulated nodes share one process.
/// No bit timing, no faults: a frame written by one endpoint is readable by
/// every other endpoint at once (in write order). Endpoints may live on
/// different threads (the hub takes a mutex); one endpoint per thread.
///
/// RT safety: read(), write(), status(), counters() take the hub's mutex for
/// O(frames) work and never allocate. The hub and attach() are not RT-safe.

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "stride/drivers/can_bus.h"

namespace stride::drivers {

class InProcessBus;

/// The shared medium. Outlives its endpoints.
class InProcessHub {
 public:
  /// `ring_frames`: frames kept for slow readers (a reader that falls behind
  /// more than this loses frames, counted as rx_overflow). Not RT-safe.
  explicit InProcessHub(std::string name = "inproc", std::size_t ring_frames = 4096, bool fd = true);
  ~InProcessHub();
  InProcessHub(const InProcessHub&) = delete;
  InProcessHub& operator=(const InProcessHub&) = delete;

  /// A new endpoint. Not RT-safe.
  std::unique_ptr<InProcessBus> attach(const std::string& endpoint);

  /// Frames written since creation.
  [[nodiscard]] std::uint64_t frames() const;

 private:
  friend class InProcessBus;
  struct Slot {
    CanFrame frame;
    int sender;
  };
  std::string name_;
  bool fd_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Slot> ring_;
  std::uint64_t head_ = 0;
  int next_endpoint_ = 0;
};

class InProcessBus final : public CanBus {
 public:
  ~InProcessBus() override = default;
  IoResult read(std::span<CanFrame> out) noexcept override;
  IoResult write(std::span<const CanFrame> frames) noexcept override;
  BusStatus status() const noexcept override;
  BusCounters counters() const noexcept override;
  Status set_filters(std::span<const CanFilter> filters) noexcept override;
  void set_restart_policy(const RestartPolicy& policy) noexcept override;
  void poll_restart() noexcept override {}
  Status restart() noexcept override { return Status::kOk; }
  bool wait_readable(std::int64_t timeout_ns) noexcept override;
  const char* name() const noexcept override { return label_.c_str(); }

 private:
  friend class InProcessHub;
  InProcessBus(InProcessHub& hub, int id, std::string label, std::uint64_t cursor);
  bool passes(const CanFrame& f) const noexcept;
  InProcessHub& hub_;
  int id_;
  std::string label_;
  std::uint64_t cursor_;
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t nfilters_ = 0;
  BusCounters c_{};
};

/// One in-process hub per bus and two endpoints on each: the master's (the
/// firmware's) and the robot's (the simulator's or a test double's), attached
/// in that order. What an in-process run of the firmware against a robot needs
/// instead of its CAN interfaces. Not RT-safe to build; the endpoints are as
/// RT-safe as InProcessBus.
class InProcessBusPairs {
 public:
  InProcessBusPairs() = default;
  /// A hub named `bus_name` with endpoints `master_name` and `robot_name`, as
  /// the next bus. Not RT-safe.
  void add(const std::string& bus_name, const std::string& master_name = "firmware",
           const std::string& robot_name = "sim");

  [[nodiscard]] int size() const noexcept { return static_cast<int>(hubs_.size()); }
  /// The master's endpoints, in bus order (non-owning, valid while this lives).
  [[nodiscard]] const std::vector<CanBus*>& master() const noexcept { return master_ptrs_; }
  /// The robot's endpoints, in bus order.
  [[nodiscard]] const std::vector<CanBus*>& robot() const noexcept { return robot_ptrs_; }
  [[nodiscard]] InProcessBus& master(int bus) noexcept { return *master_[static_cast<std::size_t>(bus)]; }
  [[nodiscard]] InProcessBus& robot(int bus) noexcept { return *robot_[static_cast<std::size_t>(bus)]; }

 private:
  std::vector<std::unique_ptr<InProcessHub>> hubs_;
  std::vector<std::unique_ptr<InProcessBus>> master_, robot_;
  std::vector<CanBus*> master_ptrs_, robot_ptrs_;
};

}  // namespace stride::drivers
