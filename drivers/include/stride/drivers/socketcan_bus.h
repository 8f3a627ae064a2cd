#pragma once
/// @file
/// SocketCanBus: a Linux SocketCAN raw socket (CAN_RAW) on one interface
/// (can0 on the robot, vcan0 inside the UML harness). Kernel receive filters,
/// CAN FD (CAN_RAW_FD_FRAMES), error frames (CAN_RAW_ERR_FILTER: bus-off,
/// controller state, restarts), the kernel's receive-queue overflow counter
/// (SO_RXQ_OVFL), non-blocking batched I/O with recvmmsg/sendmmsg, and a
/// bus-off restart policy (netlink IFLA_CAN_RESTART, needs CAP_NET_ADMIN; vcan
/// has no bus-off, so it is exercised there with injected error frames).
///
/// RT safety: read(), write(), status(), counters(), poll_restart() are one
/// non-blocking system call each (poll_restart: at most one netlink message
/// when a restart is due) on buffers preallocated by open(); open() and
/// set_filters() are not RT-safe.

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "stride/drivers/can_bus.h"

namespace stride::drivers {

struct SocketCanOptions {
  bool fd = false;           ///< enable CAN FD frames (the interface must have MTU 72)
  bool receive_own = false;  ///< CAN_RAW_RECV_OWN_MSGS
  bool loopback = true;      ///< CAN_RAW_LOOPBACK: other sockets on this host see our frames
  int rcvbuf_bytes = 0;      ///< SO_RCVBUF (0 = kernel default)
  RestartPolicy restart{};
};

class SocketCanBus final : public CanBus {
 public:
  /// Maximum frames per recvmmsg/sendmmsg call; bigger spans loop.
  static constexpr std::size_t kBatch = 64;

  /// Opens and binds a raw socket on `ifname`. nullptr and *error on failure
  /// (EAFNOSUPPORT on kernels without CAN). Not RT-safe.
  static std::unique_ptr<SocketCanBus> open(const std::string& ifname, const SocketCanOptions& opt = {},
                                            std::string* error = nullptr);
  /// True when this kernel has AF_CAN (a CAN_RAW socket can be created).
  static bool available(std::string* why = nullptr);

  ~SocketCanBus() override;

  IoResult read(std::span<CanFrame> out) noexcept override;
  IoResult write(std::span<const CanFrame> frames) noexcept override;
  BusStatus status() const noexcept override;
  BusCounters counters() const noexcept override;
  Status set_filters(std::span<const CanFilter> filters) noexcept override;
  void set_restart_policy(const RestartPolicy& policy) noexcept override;
  void poll_restart() noexcept override;
  Status restart() noexcept override;
  bool wait_readable(std::int64_t timeout_ns) noexcept override;
  const char* name() const noexcept override;

  /// The socket descriptor (for poll()/epoll in non-RT code).
  [[nodiscard]] int fd() const noexcept;
  /// Restart attempts that the kernel refused (no permission, not a real CAN device).
  [[nodiscard]] std::uint64_t restart_failures() const noexcept;

  struct Impl;

 private:
  explicit SocketCanBus(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace stride::drivers
