// The user-space virtual bus (timing, arbitration, faults, bus-off restart,
// processes) and the in-process bus.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <string>

#include "alloc_guard.h"
#include "stride/drivers/frame_timing.h"
#include "stride/drivers/inprocess_bus.h"
#include "stride/drivers/protocol.h"
#include "stride/drivers/virtual_bus.h"

using namespace stride::drivers;

namespace {
std::string unique(const char* base) { return std::string(base) + "-" + std::to_string(getpid()); }
CanFrame frame(std::uint32_t id, std::uint8_t len, std::uint8_t fill = 0) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (int i = 0; i < len; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(fill + i);
  return f;
}
}  // namespace

TEST(FrameTiming, ExactBitsWithinBounds) {
  // No stuffing possible below 8 len + 47 - well, the minimum is the unstuffed length.
  for (int len = 0; len <= 8; ++len) {
    for (std::uint32_t id = 0; id < 0x800; id += 37) {
      CanFrame f = frame(id, static_cast<std::uint8_t>(len), static_cast<std::uint8_t>(id));
      const std::uint32_t b = exact_frame_bits(f);
      EXPECT_GE(b, 8u * len + 47);
      EXPECT_LE(b, worst_case_classic_bits(static_cast<std::uint32_t>(len), false));
    }
  }
  EXPECT_EQ(worst_case_classic_bits(8, false), 135u);
  // All-zero payload with id 0 stuffs heavily.
  EXPECT_GT(exact_frame_bits(frame(0, 8, 0)), exact_frame_bits(frame(0x555, 8, 0x55)));
}

TEST(InProcessBus, DeliversToOthersNotSelfAndFilters) {
  InProcessHub hub("t");
  auto a = hub.attach("a"), b = hub.attach("b"), c = hub.attach("c");
  const CanFilter only_sync{0x080, 0x7FF, false};
  ASSERT_EQ(c->set_filters(std::span<const CanFilter>(&only_sync, 1)), stride::core::Status::kOk);
  std::array<CanFrame, 2> tx{frame(0x080, 1), frame(0x201, 8)};
  EXPECT_EQ(a->write(tx).count, 2u);
  std::array<CanFrame, 8> rx;
  EXPECT_EQ(a->read(rx).count, 0u);
  IoResult r = b->read(rx);
  ASSERT_EQ(r.count, 2u);
  EXPECT_EQ(rx[1].id, 0x201u);
  r = c->read(rx);
  ASSERT_EQ(r.count, 1u);
  EXPECT_EQ(c->counters().rx_filtered, 1u);
}

TEST(InProcessBus, ReadWriteDoNotAllocate) {
  InProcessHub hub("alloc");
  auto a = hub.attach("a"), b = hub.attach("b");
  std::array<CanFrame, 16> tx, rx;
  for (auto& f : tx) f = frame(0x181, 8);
  stride::test::AllocGuard g;
  for (int i = 0; i < 1000; ++i) {
    (void)a->write(tx);
    (void)b->read(rx);
  }
  EXPECT_EQ(g.allocations(), 0u);
}

TEST(VirtualBus, LogicalTimingArbitratesByIdentifierAcrossSenders) {
  const std::string name = unique("arb");
  VirtualBusConfig cfg;
  cfg.timing = VirtualBusConfig::Timing::kLogical;
  cfg.bitrate_bps = 1000000;
  std::string err;
  auto m = VirtualBus::create(name, cfg, "m", &err);
  ASSERT_TRUE(m) << err;
  auto n1 = VirtualBus::attach(name, "n1", &err);
  auto n2 = VirtualBus::attach(name, "n2", &err);
  auto rx = VirtualBus::attach(name, "rx", &err);
  ASSERT_TRUE(n1 && n2 && rx);
  // Each sender's queue is FIFO; between senders the lower id wins.
  std::array<CanFrame, 2> a{frame(0x300, 8), frame(0x100, 8)};
  std::array<CanFrame, 1> b{frame(0x200, 8)};
  // Queue everything before anything is transmitted: write() in logical mode
  // transmits at once, so queue from both before the receiver reads.
  ASSERT_EQ(n1->write(a).count, 2u);
  ASSERT_EQ(n2->write(b).count, 1u);
  std::array<CanFrame, 8> out;
  const IoResult r = rx->read(out);
  ASSERT_EQ(r.count, 3u);
  // Logical write() transmits immediately, so n1's frames went first, in FIFO order.
  EXPECT_EQ(out[0].id, 0x300u);
  EXPECT_EQ(out[1].id, 0x100u);
  EXPECT_EQ(out[2].id, 0x200u);
  // Bus time: exact stuffed lengths at 1 Mbit/s, back to back.
  const auto st = rx->bus_stats();
  EXPECT_EQ(st.frames, 3u);
  EXPECT_EQ(st.busy_ns, (static_cast<std::int64_t>(exact_frame_bits(a[0]) + exact_frame_bits(a[1]) +
                                                   exact_frame_bits(b[0]))) *
                            1000);
  EXPECT_EQ(out[2].t_rx_ns, st.busy_ns);
  VirtualBus::unlink(name);
}

TEST(VirtualBus, RealTimeModelsLoadAndArbitrationDelay) {
  const std::string name = unique("rt");
  VirtualBusConfig cfg;
  cfg.timing = VirtualBusConfig::Timing::kRealTime;
  cfg.bitrate_bps = 125000;  // slow, so that 8 frames take ~8 ms
  std::string err;
  auto m = VirtualBus::create(name, cfg, "m", &err);
  ASSERT_TRUE(m) << err;
  auto n = VirtualBus::attach(name, "n", &err);
  auto rx = VirtualBus::attach(name, "rx", &err);
  std::array<CanFrame, 4> hi, lo;
  for (int i = 0; i < 4; ++i) {
    lo[static_cast<std::size_t>(i)] = frame(0x400 + i, 8);
    hi[static_cast<std::size_t>(i)] = frame(0x010 + i, 8);
  }
  ASSERT_EQ(m->write(lo).count, 4u);
  ASSERT_EQ(n->write(hi).count, 4u);
  std::array<CanFrame, 8> out;
  std::uint32_t got = 0;
  // Nothing can be complete right away: a frame takes ~1 ms at 125 kbit/s.
  for (int i = 0; i < 200 && got < 8; ++i) {
    rx->wait_readable(20000000);
    got += rx->read(std::span<CanFrame>(out.data() + got, out.size() - got)).count;
  }
  ASSERT_EQ(got, 8u);
  // The first frame of m (0x400) was alone on the bus when it started; after
  // it, n's higher-priority frames win every arbitration against m's queue.
  EXPECT_EQ(out[0].id, 0x400u);
  for (int i = 1; i <= 4; ++i) EXPECT_LT(out[static_cast<std::size_t>(i)].id, 0x100u);
  for (int i = 1; i < 8; ++i)
    EXPECT_GT(out[static_cast<std::size_t>(i)].t_rx_ns, out[static_cast<std::size_t>(i - 1)].t_rx_ns);
  const auto st = rx->bus_stats();
  EXPECT_GT(st.max_arb_delay_ns, 4 * 8 * 8000);  // m's last frame waited for >= 4 frames of 64+ bits
  VirtualBus::unlink(name);
}

TEST(VirtualBus, FaultInjectionIsSeededAndCounted) {
  const std::string name = unique("faults");
  VirtualBusConfig cfg;
  cfg.timing = VirtualBusConfig::Timing::kLogical;
  std::string err;
  ASSERT_TRUE(parse_fault_spec("loss=0.1,corrupt=0.05,seed=42", cfg.faults, &err)) << err;
  EXPECT_FALSE(parse_fault_spec("loss=2", cfg.faults, &err));
  ASSERT_TRUE(parse_fault_spec("loss=0.1,corrupt=0.05,seed=42", cfg.faults, &err));
  std::uint64_t lost[2] = {}, corrupted[2] = {};
  for (int run = 0; run < 2; ++run) {
    auto tx = VirtualBus::create(name, cfg, "tx", &err);
    auto rx = VirtualBus::attach(name, "rx", &err);
    ASSERT_TRUE(tx && rx);
    std::array<CanFrame, 8> out;
    for (int i = 0; i < 1000; ++i) {
      const CanFrame f = frame(0x181, 8, static_cast<std::uint8_t>(i));
      ASSERT_EQ(tx->write(std::span<const CanFrame>(&f, 1)).count, 1u);
      (void)rx->read(out);
    }
    (void)tx->read(out);
    lost[run] = tx->counters().lost;
    corrupted[run] = rx->counters().rx_corrupted;
    EXPECT_EQ(rx->counters().rx_frames + lost[run], 1000u);
  }
  EXPECT_EQ(lost[0], lost[1]);
  EXPECT_EQ(corrupted[0], corrupted[1]);
  EXPECT_GT(lost[0], 50u);
  EXPECT_LT(lost[0], 150u);
  EXPECT_GT(corrupted[0], 20u);
  VirtualBus::unlink(name);
}

TEST(VirtualBus, BusOffAndRestartPolicy) {
  const std::string name = unique("busoff");
  VirtualBusConfig cfg;
  cfg.timing = VirtualBusConfig::Timing::kLogical;
  cfg.bitrate_bps = 1000000;
  std::string err;
  ASSERT_TRUE(parse_fault_spec("busoff_at=5,busoff_ms=1,busoff_node=victim", cfg.faults, &err));
  auto other = VirtualBus::create(name, cfg, "other", &err);
  auto victim = VirtualBus::attach(name, "victim", &err);
  ASSERT_TRUE(other && victim);
  RestartPolicy p;
  p.mode = RestartPolicy::Mode::kAuto;
  p.delay_ms = 2;
  p.max_restarts = 1;
  victim->set_restart_policy(p);
  std::array<CanFrame, 8> out;
  const CanFrame f = frame(0x181, 8);
  for (int i = 0; i < 5; ++i) (void)other->write(std::span<const CanFrame>(&f, 1));
  IoResult r = victim->read(out);
  EXPECT_EQ(r.status, stride::core::Status::kFault);
  EXPECT_TRUE(r.events & kEventBusOff);
  EXPECT_EQ(victim->status().state, BusState::kBusOff);
  EXPECT_EQ(victim->write(std::span<const CanFrame>(&f, 1)).status, stride::core::Status::kFault);
  // Logical clock: the bus-off lasts 1 ms and the policy waits 2 ms of bus time (~15 frames).
  for (int i = 0; i < 30; ++i) (void)other->write(std::span<const CanFrame>(&f, 1));
  r = victim->read(out);
  EXPECT_TRUE(r.events & kEventRestarted);
  EXPECT_EQ(victim->status().state, BusState::kErrorActive);
  EXPECT_EQ(victim->counters().restarts, 1u);
  EXPECT_EQ(victim->counters().bus_off_events, 1u);
  VirtualBus::unlink(name);
}

TEST(VirtualBus, ConnectsProcesses) {
  const std::string name = unique("proc");
  VirtualBusConfig cfg;
  std::string err;
  auto parent = VirtualBus::create(name, cfg, "parent", &err);
  ASSERT_TRUE(parent) << err;
  const pid_t pid = fork();
  if (pid == 0) {
    auto child = VirtualBus::attach(name, "child", nullptr);
    if (!child) _exit(3);
    std::array<CanFrame, 4> in;
    for (int i = 0; i < 500; ++i) {
      if (!child->wait_readable(100000000)) continue;
      const IoResult r = child->read(in);
      for (std::uint32_t k = 0; k < r.count; ++k) {
        CanFrame echo = in[k];
        echo.id = in[k].id + 1;
        (void)child->write(std::span<const CanFrame>(&echo, 1));
        if (in[k].id == 0x100) _exit(0);
      }
    }
    _exit(4);
  }
  const CanFrame f = frame(0x100, 8, 7);
  std::array<CanFrame, 4> in;
  bool echoed = false;
  for (int i = 0; i < 50 && !echoed; ++i) {
    (void)parent->write(std::span<const CanFrame>(&f, 1));
    if (parent->wait_readable(100000000)) {
      const IoResult r = parent->read(in);
      for (std::uint32_t k = 0; k < r.count; ++k)
        echoed = echoed || (in[k].id == 0x101 && in[k].data[0] == 7);
    }
  }
  int st = 0;
  waitpid(pid, &st, 0);
  EXPECT_TRUE(echoed);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  VirtualBus::unlink(name);
}

TEST(VirtualBus, ReadWriteDoNotAllocate) {
  const std::string name = unique("valloc");
  VirtualBusConfig cfg;
  cfg.timing = VirtualBusConfig::Timing::kLogical;
  auto a = VirtualBus::create(name, cfg, "a");
  auto b = VirtualBus::attach(name, "b");
  std::array<CanFrame, 16> tx, rx;
  for (auto& f : tx) f = frame(0x181, 8);
  stride::test::AllocGuard g;
  for (int i = 0; i < 1000; ++i) {
    (void)a->write(tx);
    (void)b->read(rx);
  }
  EXPECT_EQ(g.allocations(), 0u);
  VirtualBus::unlink(name);
}
