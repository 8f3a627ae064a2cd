// Infrastructure of the firmware: SPSC ring, seqlock, command parsing, the
// logger's drop counting, the control socket.
#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <cstring>
#include <thread>

#include "alloc_guard.h"
#include "stride/firmware/commands.h"
#include "stride/firmware/control_socket.h"
#include "stride/firmware/log.h"
#include "stride/firmware/spsc_ring.h"

namespace fw = stride::firmware;

TEST(SpscRing, FifoAndDropCount) {
  fw::SpscRing<int> r(8);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(99));
  EXPECT_FALSE(r.push(100));
  EXPECT_EQ(r.dropped(), 2u);
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, TwoThreadsLoseNothingUncounted) {
  fw::SpscRing<std::uint64_t> r(64);
  constexpr std::uint64_t kN = 200000;
  std::uint64_t got = 0, last = 0, out_of_order = 0;
  std::thread consumer([&] {
    std::uint64_t v;
    while (got + r.dropped() < kN) {
      if (r.pop(v)) {
        if (got > 0 && v <= last) ++out_of_order;
        last = v;
        ++got;
      }
    }
  });
  stride::test::AllocGuard guard;
  for (std::uint64_t i = 1; i <= kN; ++i) (void)r.push(i);
  EXPECT_EQ(guard.allocations(), 0u);
  consumer.join();
  EXPECT_EQ(got + r.dropped(), kN);
  EXPECT_EQ(out_of_order, 0u);
}

TEST(SeqLock, ReadsWhatWasWritten) {
  fw::SeqLock<fw::StatusSnapshot> s;
  fw::StatusSnapshot a;
  a.cycle = 42;
  a.mode = fw::Mode::kWalk;
  a.v_des_mps = 0.63;
  s.write(a);
  const auto b = s.read();
  EXPECT_EQ(b.cycle, 42u);
  EXPECT_EQ(b.mode, fw::Mode::kWalk);
  EXPECT_EQ(b.v_des_mps, 0.63);
}

TEST(Commands, Parse) {
  fw::Command c;
  const char* why = nullptr;
  EXPECT_TRUE(fw::parse_command("start", 5, c, &why));
  EXPECT_EQ(c.kind, fw::CommandKind::kStartWalking);
  EXPECT_TRUE(fw::parse_command("estop\n", 6, c, &why));
  EXPECT_EQ(c.kind, fw::CommandKind::kEStop);
  EXPECT_TRUE(fw::parse_command("vdes 0.25", 9, c, &why));
  EXPECT_EQ(c.kind, fw::CommandKind::kSetVdes);
  EXPECT_DOUBLE_EQ(c.value, 0.25);
  EXPECT_FALSE(fw::parse_command("vdes fast", 9, c, &why));
  EXPECT_FALSE(fw::parse_command("vdes", 4, c, &why));
  EXPECT_FALSE(fw::parse_command("walk", 4, c, &why));
  EXPECT_FALSE(fw::parse_command("stop now", 8, c, &why));
  EXPECT_FALSE(fw::parse_command("startx", 6, c, &why));
}

TEST(Logger, NeverBlocksAndCountsDrops) {
  fw::Logger log(64);
  fw::LogRecord r;
  {
    stride::test::AllocGuard guard;
    for (int i = 0; i < 100; ++i) {
      r.cycle = static_cast<std::uint64_t>(i);
      (void)log.log(r);  // writer not started: the ring fills, the rest is counted
    }
    EXPECT_EQ(guard.allocations(), 0u);
  }
  EXPECT_EQ(log.dropped(), 36u);
  const std::string path = ::testing::TempDir() + "/stride_fw_log_test.log";
  std::string err;
  ASSERT_TRUE(log.start(path, err)) << err;
  log.stop();
  EXPECT_EQ(log.written(), 64u);
  std::FILE* f = std::fopen(path.c_str(), "r");
  ASSERT_NE(f, nullptr);
  char line[4096];
  int c_lines = 0;
  std::string last;
  while (std::fgets(line, sizeof line, f)) {
    if (line[0] == 'C') ++c_lines;
    last = line;
  }
  std::fclose(f);
  EXPECT_EQ(c_lines, 64);
  EXPECT_EQ(last, "# dropped 36 written 64\n");
}

TEST(ControlSocket, CommandsStatusAndEstop) {
  fw::SpscRing<fw::Command> q(16);
  std::atomic<bool> estop{false};
  fw::SeqLock<fw::StatusSnapshot> status;
  fw::StatusSnapshot snap;
  snap.mode = fw::Mode::kStand;
  snap.cycle = 7;
  status.write(snap);
  fw::ControlServer server(q, estop, status);
  const std::string path = "@stride-ctl-test-" + std::to_string(::getpid());
  std::string err;
  ASSERT_TRUE(server.start(path, err)) << err;
  std::string reply;
  EXPECT_TRUE(fw::send_command(path, "vdes 0.5", reply)) << reply;
  EXPECT_TRUE(fw::send_command(path, "start", reply)) << reply;
  EXPECT_FALSE(fw::send_command(path, "jump", reply));
  EXPECT_EQ(reply.rfind("error unknown command", 0), 0u) << reply;
  EXPECT_TRUE(fw::send_command(path, "status", reply)) << reply;
  EXPECT_NE(reply.find("mode=stand"), std::string::npos) << reply;
  EXPECT_NE(reply.find("cycle=7"), std::string::npos) << reply;
  EXPECT_FALSE(estop.load());
  EXPECT_TRUE(fw::send_command(path, "estop", reply)) << reply;
  EXPECT_TRUE(estop.load());
  fw::Command c;
  ASSERT_TRUE(q.pop(c));
  EXPECT_EQ(c.kind, fw::CommandKind::kSetVdes);
  EXPECT_DOUBLE_EQ(c.value, 0.5);
  ASSERT_TRUE(q.pop(c));
  EXPECT_EQ(c.kind, fw::CommandKind::kStartWalking);
  ASSERT_TRUE(q.pop(c));
  EXPECT_EQ(c.kind, fw::CommandKind::kEStop);
  EXPECT_FALSE(q.pop(c));
  server.stop();
  EXPECT_FALSE(fw::send_command(path, "status", reply, 200));
}
