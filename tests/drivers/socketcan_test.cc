// SocketCanBus over real AF_CAN sockets on vcan. Runs inside user-mode Linux
// (tools/uml/stride-uml-run, ctest label vcan); outside, AF_CAN is missing and
// the binary fails loudly (it is never run there by ctest).
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <vector>

#include "alloc_guard.h"
#include "stride/drivers/protocol.h"
#include "stride/drivers/socketcan_bus.h"

using namespace stride::drivers;
using stride::core::Status;

namespace {
CanFrame frame(std::uint32_t id, std::uint8_t len, std::uint8_t fill = 0) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (int i = 0; i < len; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(fill + i);
  return f;
}
std::uint32_t drain(CanBus& b, std::vector<CanFrame>& out, int want, int rounds = 100) {
  std::array<CanFrame, 256> buf;
  for (int i = 0; i < rounds && static_cast<int>(out.size()) < want; ++i) {
    b.wait_readable(20000000);
    const IoResult r = b.read(buf);
    for (std::uint32_t k = 0; k < r.count; ++k) out.push_back(buf[k]);
  }
  return static_cast<std::uint32_t>(out.size());
}
/// Writes a raw error frame to vcan0 (vcan loops it back to every socket with an error mask).
void inject_error(std::uint32_t err_class, std::uint8_t d1 = 0) {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ifreq ifr{};
  std::strcpy(ifr.ifr_name, "vcan0");
  ASSERT_EQ(ioctl(s, SIOCGIFINDEX, &ifr), 0);
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = ifr.ifr_ifindex;
  ASSERT_EQ(bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | err_class;
  f.len = CAN_ERR_DLC;
  f.data[1] = d1;
  ASSERT_EQ(write(s, &f, sizeof f), static_cast<ssize_t>(sizeof f));
  close(s);
}
}  // namespace

TEST(SocketCan, AvailableInsideUml) {
  std::string why;
  ASSERT_TRUE(SocketCanBus::available(&why)) << why;
}

TEST(SocketCan, BatchedReadWriteBetweenSockets) {
  std::string err;
  auto a = SocketCanBus::open("vcan0", {}, &err);
  auto b = SocketCanBus::open("vcan0", {}, &err);
  ASSERT_TRUE(a && b) << err;
  std::vector<CanFrame> tx;
  for (int i = 0; i < 150; ++i) tx.push_back(frame(0x180 + (i % 12) + 1, 8, static_cast<std::uint8_t>(i)));
  const IoResult w = a->write(tx);  // > kBatch: several sendmmsg calls
  EXPECT_EQ(w.count, 150u);
  std::vector<CanFrame> rx;
  EXPECT_EQ(drain(*b, rx, 150), 150u);
  for (int i = 0; i < 150; ++i)
    EXPECT_TRUE(same_frame(rx[static_cast<std::size_t>(i)], tx[static_cast<std::size_t>(i)]));
  // No local loopback to the sender itself.
  std::vector<CanFrame> own;
  EXPECT_EQ(drain(*a, own, 1, 3), 0u);
  EXPECT_EQ(a->counters().tx_frames, 150u);
  EXPECT_EQ(b->counters().rx_frames, 150u);
}

TEST(SocketCan, KernelFilters) {
  auto a = SocketCanBus::open("vcan0");
  auto b = SocketCanBus::open("vcan0");
  ASSERT_TRUE(a && b);
  // Only TPDO1 of nodes 1..12 (0x181..0x18C) - here: 0x180 with mask 0x7F0 passes 0x180..0x18F.
  const CanFilter f{0x180, 0x7F0, false};
  ASSERT_EQ(b->set_filters(std::span<const CanFilter>(&f, 1)), Status::kOk);
  std::array<CanFrame, 3> tx{frame(0x181, 8), frame(0x201, 8), frame(0x18C, 8)};
  ASSERT_EQ(a->write(tx).count, 3u);
  std::vector<CanFrame> rx;
  drain(*b, rx, 3, 5);
  ASSERT_EQ(rx.size(), 2u);
  EXPECT_EQ(rx[0].id, 0x181u);
  EXPECT_EQ(rx[1].id, 0x18Cu);
}

TEST(SocketCan, FdFrames) {
  SocketCanOptions o;
  o.fd = true;
  std::string err;
  auto a = SocketCanBus::open("vcan0", o, &err);
  auto b = SocketCanBus::open("vcan0", o, &err);
  ASSERT_TRUE(a && b) << err;
  CanFrame f = frame(0x123, 64, 9);
  f.flags = kFlagFd | kFlagBrs;
  ASSERT_EQ(a->write(std::span<const CanFrame>(&f, 1)).count, 1u);
  std::vector<CanFrame> rx;
  ASSERT_EQ(drain(*b, rx, 1), 1u);
  EXPECT_TRUE(rx[0].fd());
  EXPECT_EQ(rx[0].len, 64);
  EXPECT_TRUE(same_frame(rx[0], f));
  // A classic-only socket refuses FD frames.
  auto c = SocketCanBus::open("vcan0");
  EXPECT_EQ(c->write(std::span<const CanFrame>(&f, 1)).status, Status::kInvalidArgument);
}

TEST(SocketCan, ErrorFramesBusOffAndRestartPolicy) {
  auto b = SocketCanBus::open("vcan0");
  ASSERT_TRUE(b);
  RestartPolicy p;
  p.mode = RestartPolicy::Mode::kAuto;
  p.delay_ms = 0;
  p.max_restarts = 2;
  b->set_restart_policy(p);
  inject_error(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE);
  std::array<CanFrame, 4> buf;
  b->wait_readable(100000000);
  IoResult r = b->read(buf);
  EXPECT_EQ(r.count, 0u);  // error frames are not data
  EXPECT_TRUE(r.events & kEventErrorPassive);
  EXPECT_EQ(b->status().state, BusState::kErrorPassive);
  inject_error(CAN_ERR_BUSOFF);
  b->wait_readable(100000000);
  r = b->read(buf);
  EXPECT_TRUE(r.events & kEventBusOff);
  EXPECT_EQ(b->counters().bus_off_events, 1u);
  // vcan cannot be restarted over netlink: the policy tries, counts the
  // failure, and after max_restarts latches.
  EXPECT_EQ(b->status().state, BusState::kBusOff);
  const CanFrame f = frame(0x181, 8);
  EXPECT_EQ(b->write(std::span<const CanFrame>(&f, 1)).status, Status::kFault);
  for (int i = 0; i < 4; ++i) b->poll_restart();
  EXPECT_EQ(b->restart_failures(), 2u);
  EXPECT_TRUE(b->status().restart_latched);
  // The kernel's own restart (restart-ms) reports CAN_ERR_RESTARTED: back to error-active.
  inject_error(CAN_ERR_RESTARTED);
  b->wait_readable(100000000);
  r = b->read(buf);
  EXPECT_TRUE(r.events & kEventRestarted);
  EXPECT_EQ(b->status().state, BusState::kErrorActive);
  EXPECT_EQ(b->counters().error_frames, 3u);
}

TEST(SocketCan, RxOverflowCounter) {
  SocketCanOptions small;
  small.rcvbuf_bytes = 1;  // the kernel's minimum: a few frames
  auto rx = SocketCanBus::open("vcan0", small);
  auto tx = SocketCanBus::open("vcan0");
  ASSERT_TRUE(rx && tx);
  std::vector<CanFrame> burst(60, frame(0x181, 8));
  std::uint32_t sent = 0;
  for (int i = 0; i < 20; ++i) sent += tx->write(burst).count;
  std::vector<CanFrame> got;
  drain(*rx, got, static_cast<int>(sent), 5);
  // SO_RXQ_OVFL reports the drop count with the next frame queued after the
  // drops: send one more and read it.
  const CanFrame last = frame(0x182, 8);
  sent += tx->write(std::span<const CanFrame>(&last, 1)).count;
  std::vector<CanFrame> more;
  drain(*rx, more, 1, 10);
  got.insert(got.end(), more.begin(), more.end());
  EXPECT_GT(rx->counters().rx_overflow, 0u);
  EXPECT_EQ(got.size() + rx->counters().rx_overflow, sent);
}

TEST(SocketCan, ReadWriteDoNotAllocate) {
  auto a = SocketCanBus::open("vcan0");
  auto b = SocketCanBus::open("vcan0");
  std::array<CanFrame, 16> tx, rxb;
  for (auto& f : tx) f = frame(0x181, 8);
  stride::test::AllocGuard g;
  for (int i = 0; i < 200; ++i) {
    (void)a->write(tx);
    (void)b->read(rxb);
  }
  EXPECT_EQ(g.allocations(), 0u);
}
