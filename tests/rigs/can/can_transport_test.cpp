#include "rigs/can/can_transport.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "rigs/can/cia402.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

TEST(SeqPacketTransport, CarriesClassicAndFdFramesWithFilters) {
  auto [a, b] = seqpacket_pair(true);
  CanFrame f = cia402::rpdo1(1, 0x0F, 123);
  ASSERT_TRUE(a->send(f));
  CanFrame fd;
  fd.id = 0x123;
  fd.fd = true;
  fd.fd_flags = CANFD_BRS;
  fd.len = 12;
  fd.data[11] = 0xAB;
  ASSERT_TRUE(a->send(fd));
  ASSERT_TRUE(b->wait(monotonic_ns() + 1'000'000'000));
  CanFrame got;
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.can_id(), 0x201u);
  EXPECT_FALSE(got.fd);
  EXPECT_EQ(got.len, 4);
  ASSERT_TRUE(b->receive(got));
  EXPECT_TRUE(got.fd);
  EXPECT_EQ(got.len, 12);
  EXPECT_EQ(got.data[11], 0xAB);
  EXPECT_FALSE(b->receive(got)) << "non-blocking: nothing more";

  const CanIdFilter only[] = {{0x181, CAN_SFF_MASK}};
  b->set_filters(only);
  ASSERT_TRUE(a->send(CanFrame::classic(0x182, 1)));
  ASSERT_TRUE(a->send(CanFrame::classic(0x181, 1)));
  ASSERT_TRUE(b->wait(monotonic_ns() + 1'000'000'000));
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.can_id(), 0x181u);
  EXPECT_EQ(b->counters().frames_received, 3u);
}

TEST(SeqPacketTransport, ClassicSocketRefusesFdFrames) {
  auto [a, b] = seqpacket_pair(false);
  CanFrame fd;
  fd.fd = true;
  EXPECT_FALSE(a->send(fd));
  EXPECT_EQ(a->counters().send_failures, 1u);
}

TEST(SeqPacketTransport, ErrorFramesReportPassiveAndBusOff) {
  auto [a, b] = seqpacket_pair(false);
  CanFrame e;
  e.id = CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT;
  e.len = CAN_ERR_DLC;
  e.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  e.data[6] = 130;
  e.data[7] = 7;
  ASSERT_TRUE(a->send(e));
  CanFrame got;
  ASSERT_TRUE(b->wait(monotonic_ns() + 1'000'000'000));
  EXPECT_FALSE(b->receive(got)) << "error frames are never returned as data";
  EXPECT_EQ(b->bus_state(), CanBusState::error_passive);
  EXPECT_EQ(b->counters().tx_error_counter, 130);
  e.id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  ASSERT_TRUE(a->send(e));
  ASSERT_TRUE(b->wait(monotonic_ns() + 1'000'000'000));
  EXPECT_FALSE(b->receive(got));
  EXPECT_EQ(b->bus_state(), CanBusState::bus_off);
  EXPECT_FALSE(b->send(CanFrame::classic(0x80, 0))) << "no sending while bus-off";
  EXPECT_EQ(b->counters().bus_off_events, 1u);
}

TEST(SeqPacketTransport, WaitStopsAtTheDeadlineAndPeerLossIsSeen) {
  auto [a, b] = seqpacket_pair(false);
  const std::int64_t t0 = monotonic_ns();
  EXPECT_FALSE(b->wait(t0 + 2'000'000));
  EXPECT_GE(monotonic_ns() - t0, 2'000'000);
  a.reset();
  CanFrame got;
  EXPECT_FALSE(b->receive(got));
  EXPECT_FALSE(b->connected());
}

TEST(SeqPacketTransport, SendReceiveAllocateNothing) {
  auto [a, b] = seqpacket_pair(false);
  CanFrame got;
  const CanFrame f = cia402::sync();
  test::AllocationGuard guard;
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(a->send(f));
    ASSERT_TRUE(b->receive(got));
  }
  EXPECT_FALSE(b->wait(monotonic_ns() + 100'000));
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(SeqPacketTransport, NamedSocketBetweenTwoEnds) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("jointrig_can_" + std::to_string(::getpid())))
          .string();
  SeqPacketListener listener(path);
  std::unique_ptr<SocketCanTransport> client;
  std::thread t([&] { client = connect_seqpacket(path, false, 2.0); });
  auto server = listener.accept(2.0, false);
  t.join();
  ASSERT_TRUE(server);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->send(cia402::sync()));
  ASSERT_TRUE(server->wait(monotonic_ns() + 1'000'000'000));
  CanFrame got;
  ASSERT_TRUE(server->receive(got));
  EXPECT_EQ(got.can_id(), 0x080u);
}

TEST(SocketCanTransport, VcanRoundTrip) {
  if (!socketcan_available()) {
    GTEST_SKIP() << "no PF_CAN in this kernel; to run: modprobe vcan; ip link add dev vcan0 type "
                    "vcan; ip link set up vcan0";
  }
  std::unique_ptr<SocketCanTransport> a;
  std::unique_ptr<SocketCanTransport> b;
  try {
    a = open_socketcan("vcan0", true);
    b = open_socketcan("vcan0", true);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << e.what()
                 << "; to run: modprobe vcan; ip link add dev vcan0 type vcan; ip link "
                    "set up vcan0";
  }
  const CanIdFilter only[] = {{0x201, CAN_SFF_MASK}};
  b->set_filters(only);
  ASSERT_TRUE(a->send(CanFrame::classic(0x202, 1)));
  ASSERT_TRUE(a->send(cia402::rpdo1(1, 0x0F, 5)));
  ASSERT_TRUE(b->wait(monotonic_ns() + 1'000'000'000));
  CanFrame got;
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.can_id(), 0x201u);
  CanFrame fd;
  fd.id = 0x201;
  fd.fd = true;
  fd.len = 16;
  ASSERT_TRUE(a->send(fd));
  ASSERT_TRUE(b->wait(monotonic_ns() + 1'000'000'000));
  ASSERT_TRUE(b->receive(got));
  EXPECT_TRUE(got.fd);
  EXPECT_EQ(got.len, 16);
}

}  // namespace
}  // namespace jointrig
