// SocketCAN for real: these tests need a vcan0 interface and can-utils, so
// ctest runs them inside the qemu VM of tests/hal/vm/ (this machine's kernel
// has no CAN). They exchange frames between our sockets, check the kernel
// filters, error frames, the drop counter and reconnection, and let
// can-utils' cansend and candump, which nobody here wrote, talk to our code.
#include <gtest/gtest.h>
#include <net/if.h>
#include <sys/socket.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "lsre/hal/can_error_frame.hpp"
#include "lsre/hal/can_receiver.hpp"
#include "lsre/hal/candump_log.hpp"
#include "lsre/hal/dbc.hpp"
#include "lsre/hal/ego_state.hpp"
#include "lsre/hal/socketcan.hpp"
#include "lsre/rt/monotonic_clock.hpp"
#include "vm/candump_in_background.hpp"

namespace lsre::hal {
namespace {

constexpr const char* kInterface = "vcan0";
constexpr std::int64_t kSecond = 1'000'000'000;

CanFrame classic_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, bool extended = false) {
  CanFrame frame;
  frame.id = id;
  frame.extended = extended;
  frame.length = static_cast<std::uint8_t>(bytes.size());
  std::copy(bytes.begin(), bytes.end(), frame.data.begin());
  return frame;
}

SocketCan open_socket(std::vector<CanIdFilter> filters = {}, bool error_frames = true) {
  return SocketCan({kInterface, std::move(filters), error_frames, true});
}

/// Receives until a timeout of `wait_ns`; every frame that arrived.
std::vector<CanFrame> drain(SocketCan& socket, std::int64_t wait_ns = kSecond / 5) {
  std::vector<CanFrame> frames;
  CanFrame frame;
  while (socket.receive(frame, wait_ns) == CanReceiveStatus::frame) frames.push_back(frame);
  return frames;
}

void run_shell(const std::string& command) { ASSERT_EQ(std::system(command.c_str()), 0) << command; }

TEST(SocketCan, ExchangesClassicExtendedRemoteAndFdFramesWithTheirReceiveTimes) {
  SocketCan sender = open_socket();
  SocketCan receiver = open_socket();
  CanFrame remote = classic_frame(0x1ABCDEF0 & 0x1FFFFFFF, {}, true);
  remote.remote = true;
  remote.length = 3;  // a remote request carries a length but no data
  CanFrame fd = classic_frame(0x321, {});
  fd.fd = true;
  fd.fd_flags = CanFrame::kBitRateSwitch;
  fd.length = 64;
  for (std::uint8_t i = 0; i < 64; ++i) fd.data[i] = static_cast<std::uint8_t>(i * 3 + 1);
  const std::vector<CanFrame> sent = {classic_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}),
                                      classic_frame(0x12345678, {1, 2, 3, 4, 5, 6, 7, 8}, true), remote, fd};

  const std::int64_t before = rt::monotonic_now_ns();
  for (const CanFrame& frame : sent) ASSERT_EQ(sender.send(frame, kSecond / 10), CanSendStatus::sent);
  const std::int64_t sent_by = rt::monotonic_now_ns();
  // Read late: the stamps must be the kernel's receive time, not the time we read.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const std::vector<CanFrame> received = drain(receiver);

  ASSERT_EQ(received.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(received[i].id, sent[i].id);
    EXPECT_EQ(received[i].extended, sent[i].extended);
    EXPECT_EQ(received[i].remote, sent[i].remote);
    EXPECT_EQ(received[i].fd, sent[i].fd);
    EXPECT_EQ(received[i].fd_flags, sent[i].fd_flags);
    EXPECT_EQ(received[i].length, sent[i].length);
    if (!sent[i].remote) {
      EXPECT_EQ(received[i].data, sent[i].data);
    }
    EXPECT_GE(received[i].timestamp_ns, before - kSecond / 100);  // the kernel's stamp, on the monotonic clock
    EXPECT_LE(received[i].timestamp_ns, sent_by + kSecond / 100);
  }
}

TEST(SocketCan, AClockStepBetweenStampAndReadNeverPutsAStampInTheFuture) {
  SocketCan sender = open_socket();
  SocketCan receiver = open_socket();
  ASSERT_EQ(sender.send(classic_frame(0x124, {1}), kSecond / 10), CanSendStatus::sent);
  run_shell("date -s @$(( $(date +%s) - 3600 )) > /dev/null");  // time sync steps the clock back an hour
  CanFrame frame;
  const CanReceiveStatus status = receiver.receive(frame, kSecond);
  const std::int64_t now = rt::monotonic_now_ns();
  run_shell("date -s @$(( $(date +%s) + 3600 )) > /dev/null");
  ASSERT_EQ(status, CanReceiveStatus::frame);
  EXPECT_LE(frame.timestamp_ns, now) << "a stamp in the future would keep a silent bus from ever going stale";
  EXPECT_GT(frame.timestamp_ns, now - kSecond);
}

TEST(SocketCan, KernelFiltersPassOnlyTheConfiguredIds) {
  SocketCan sender = open_socket();
  SocketCan receiver = open_socket({{0x100, false}, {0x1ABCDE, true}});
  for (const CanFrame& frame : {classic_frame(0x100, {1}), classic_frame(0x101, {2}), classic_frame(0x100, {3}, true),
                                classic_frame(0x1ABCDE, {4}, true), classic_frame(0x1ABCDF, {5}, true)}) {
    ASSERT_EQ(sender.send(frame, kSecond / 10), CanSendStatus::sent);
  }
  const std::vector<CanFrame> received = drain(receiver);
  ASSERT_EQ(received.size(), 2U);
  EXPECT_EQ(received[0].data[0], 1);  // 0x100 standard, not 0x00000100 extended
  EXPECT_EQ(received[1].data[0], 4);
}

TEST(SocketCan, ErrorFramesReachOnlySocketsThatAskForThemAndDecode) {
  SocketCan sender = open_socket();
  SocketCan wants_errors = open_socket({}, true);
  SocketCan no_errors = open_socket({}, false);
  // What a controller reports when it goes bus-off after passing error-passive (linux/can/error.h).
  CanFrame bus_off = classic_frame(0x40 | 0x04 | 0x200, {0, 0x20, 0, 0, 0, 0, 0x80, 0x7F});
  bus_off.error = true;
  bus_off.extended = true;
  ASSERT_EQ(sender.send(bus_off, kSecond / 10), CanSendStatus::sent);

  const std::vector<CanFrame> received = drain(wants_errors);
  ASSERT_EQ(received.size(), 1U);
  const CanErrorFrame error = decode_error_frame(received[0]);
  EXPECT_TRUE(error.bus_off);
  EXPECT_TRUE(error.controller_problem);
  EXPECT_TRUE(error.error_passive);
  EXPECT_FALSE(error.error_warning);
  ASSERT_TRUE(error.has_counters);
  EXPECT_EQ(error.transmit_errors, 0x80);
  EXPECT_EQ(error.receive_errors, 0x7F);
  EXPECT_TRUE(drain(no_errors).empty());
}

TEST(SocketCan, CountsEveryFrameTheKernelDroppedForAFullQueue) {
  SocketCan sender = open_socket();
  SocketCan receiver = open_socket();
  // A tiny receive buffer (the kernel doubles and floors it) overflows long before 2000 frames.
  const int small = 1;
  ASSERT_EQ(setsockopt(receiver.native_handle(), SOL_SOCKET, SO_RCVBUF, &small, sizeof(small)), 0);
  constexpr int kSent = 2000;
  for (int i = 0; i < kSent; ++i) {
    ASSERT_EQ(sender.send(classic_frame(0x200, {static_cast<std::uint8_t>(i)}), kSecond / 10), CanSendStatus::sent);
  }
  std::vector<CanFrame> received = drain(receiver);
  ASSERT_FALSE(received.empty());
  // The kernel reports the count with the next frame it queues after the
  // drops: one more frame, once the queue has room, carries it.
  ASSERT_EQ(sender.send(classic_frame(0x200, {0xFF}), kSecond / 10), CanSendStatus::sent);
  CanFrame last;
  ASSERT_EQ(receiver.receive(last, kSecond), CanReceiveStatus::frame);
  EXPECT_EQ(last.data[0], 0xFF);
  EXPECT_GT(receiver.dropped_frames(), 0U);
  EXPECT_EQ(received.size() + receiver.dropped_frames(), static_cast<std::size_t>(kSent));
}

TEST(SocketCan, RefusesIdsThatDoNotFitTheirBits) {
  // 0x800 would go out as 0x000; bit 29 would make it an error frame, or a filter inverted.
  EXPECT_THROW(open_socket({{0x800, false}}), CanSocketError);
  EXPECT_THROW(open_socket({{0x20000123, true}}), CanSocketError);
  SocketCan sender = open_socket();
  SocketCan receiver = open_socket();
  EXPECT_EQ(sender.send(classic_frame(0x800, {1}), kSecond / 10), CanSendStatus::failed);
  EXPECT_EQ(sender.send(classic_frame(0x20000123, {1}, true), kSecond / 10), CanSendStatus::failed);
  CanFrame remote_fd = classic_frame(0x10, {});
  remote_fd.fd = true;
  remote_fd.remote = true;
  EXPECT_EQ(sender.send(remote_fd, kSecond / 10), CanSendStatus::failed);
  EXPECT_TRUE(drain(receiver).empty()) << "nothing went out";
}

TEST(SocketCan, RefusesAFdFrameLongerThan64BytesAndAClassicOneLongerThan8) {
  SocketCan sender = open_socket();
  CanFrame classic = classic_frame(0x10, {});
  classic.length = 9;
  EXPECT_EQ(sender.send(classic, kSecond / 10), CanSendStatus::failed);
  CanFrame fd = classic;
  fd.fd = true;
  fd.length = 65;
  EXPECT_EQ(sender.send(fd, kSecond / 10), CanSendStatus::failed);
}

/// A CanReceiver on its own thread, collecting what it hands on.
class RunningReceiver {
 public:
  explicit RunningReceiver(std::vector<CanIdFilter> filters = {})
      : receiver_({{kInterface, std::move(filters), true, true}, 20'000'000, 200'000'000, 10'000'000},
                  [this](const CanFrame& frame) {
                    const std::lock_guard<std::mutex> lock(mutex_);
                    frames_.push_back(frame);
                  }),
        thread_([this] { receiver_.run(); }) {}
  ~RunningReceiver() {
    receiver_.request_stop();
    thread_.join();
  }
  const CanBusHealth& health() const { return receiver_.health(); }
  std::vector<CanFrame> frames() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return frames_;
  }
  bool wait_for_frames(std::size_t count) {
    for (int i = 0; i < 500; ++i) {
      if (frames().size() >= count) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

 private:
  std::mutex mutex_;
  std::vector<CanFrame> frames_;
  CanReceiver receiver_;
  std::thread thread_;
};

template <typename Predicate>
bool eventually(Predicate predicate) {
  for (int i = 0; i < 500; ++i) {
    if (predicate()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(CanReceiver, ReconnectsWhenTheInterfaceGoesDownAndWhenItIsRecreated) {
  RunningReceiver receiver;
  SocketCan sender = open_socket();
  ASSERT_EQ(sender.send(classic_frame(0x300, {1}), kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(receiver.wait_for_frames(1));
  EXPECT_TRUE(receiver.health().connected.load());

  run_shell("ip link set vcan0 down");
  ASSERT_TRUE(eventually([&] { return !receiver.health().connected.load(); }));
  run_shell("ip link set vcan0 up");
  ASSERT_TRUE(eventually([&] { return receiver.health().connected.load(); }));
  EXPECT_EQ(receiver.health().reconnects.load(), 1U);
  ASSERT_EQ(sender.send(classic_frame(0x300, {2}), kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(receiver.wait_for_frames(2));

  // Deleting the interface unbinds every socket; a new vcan0 has a new index.
  run_shell("ip link del vcan0");
  ASSERT_TRUE(eventually([&] { return !receiver.health().connected.load(); }));
  EXPECT_EQ(sender.send(classic_frame(0x300, {3}), kSecond / 10), CanSendStatus::interface_down)
      << std::strerror(sender.error_number());
  run_shell("ip link add dev vcan0 type vcan && ip link set vcan0 up");
  ASSERT_TRUE(eventually([&] { return receiver.health().reconnects.load() == 2; }));
  SocketCan new_sender = open_socket();
  ASSERT_EQ(new_sender.send(classic_frame(0x300, {4}), kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(receiver.wait_for_frames(3));
  const std::vector<CanFrame> frames = receiver.frames();
  EXPECT_EQ(frames[0].data[0], 1);
  EXPECT_EQ(frames[1].data[0], 2);
  EXPECT_EQ(frames[2].data[0], 4);
}

TEST(CanReceiver, LosesNoFrameSentRightAfterTheInterfaceComesBackUp) {
  RunningReceiver receiver;
  SocketCan sender = open_socket();
  run_shell("ip link set vcan0 down");
  ASSERT_TRUE(eventually([&] { return !receiver.health().connected.load(); }));
  run_shell("ip link set vcan0 up");
  // No waiting for the receiver: the socket's binding survived, so nothing sent now may be lost.
  for (std::uint8_t i = 0; i < 10; ++i)
    ASSERT_EQ(sender.send(classic_frame(0x301, {i}), kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(receiver.wait_for_frames(10));
  EXPECT_EQ(receiver.frames().size(), 10U);
}

TEST(CanReceiver, AHandlerThatThrowsCostsTheFrameNotTheThread) {
  std::atomic<int> calls{0};
  CanReceiver receiver({{kInterface, {}, true, true}, 20'000'000, 200'000'000, 10'000'000}, [&](const CanFrame& frame) {
    calls.fetch_add(1);
    if (frame.data[0] == 1) throw std::runtime_error("disk full");
  });
  std::thread thread([&] { receiver.run(); });
  SocketCan sender = open_socket();
  ASSERT_EQ(sender.send(classic_frame(0x302, {1}), kSecond / 10), CanSendStatus::sent);
  ASSERT_EQ(sender.send(classic_frame(0x302, {2}), kSecond / 10), CanSendStatus::sent);
  const bool both = eventually([&] { return calls.load() == 2; });
  receiver.request_stop();
  thread.join();
  EXPECT_TRUE(both);
  EXPECT_EQ(receiver.health().handler_failures.load(), 1U);
  EXPECT_EQ(receiver.health().frames.load(), 2U);
  EXPECT_THROW(CanReceiver({{kInterface, {}, true, true}}, nullptr), std::invalid_argument);
}

TEST(CanReceiver, TracksBusOffUntilTheControllerRestarts) {
  RunningReceiver receiver;
  SocketCan sender = open_socket();
  CanFrame bus_off = classic_frame(0x40, {0, 0, 0, 0, 0, 0, 0, 0});
  bus_off.error = true;
  CanFrame restarted = classic_frame(0x100, {0, 0, 0, 0, 0, 0, 0, 0});
  restarted.error = true;
  ASSERT_EQ(sender.send(bus_off, kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(eventually([&] { return receiver.health().bus_off.load(); }));
  ASSERT_EQ(sender.send(restarted, kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(eventually([&] { return !receiver.health().bus_off.load(); }));
  EXPECT_EQ(receiver.health().bus_off_events.load(), 1U);
  EXPECT_EQ(receiver.health().controller_restarts.load(), 1U);
  EXPECT_EQ(receiver.health().error_frames.load(), 2U);
  EXPECT_EQ(receiver.health().frames.load(), 0U);

  // Taking the interface down and up restarts a real controller without a restart frame.
  ASSERT_EQ(sender.send(bus_off, kSecond / 10), CanSendStatus::sent);
  ASSERT_TRUE(eventually([&] { return receiver.health().bus_off.load(); }));
  run_shell("ip link set vcan0 down");
  ASSERT_TRUE(eventually([&] { return !receiver.health().connected.load(); }));
  run_shell("ip link set vcan0 up");
  ASSERT_TRUE(eventually([&] { return receiver.health().connected.load(); }));
  EXPECT_FALSE(receiver.health().bus_off.load());
}

// ---- can-utils against our code ----

TEST(CanUtils, CansendFramesReachOurSocket) {
  SocketCan receiver = open_socket();
  run_shell("cansend vcan0 5A1#11.2233.44556677.88");
  run_shell("cansend vcan0 1F334455#R3");
  run_shell("cansend vcan0 213##311223344");
  const std::vector<CanFrame> received = drain(receiver);
  ASSERT_EQ(received.size(), 3U);
  EXPECT_EQ(received[0].id, 0x5A1U);
  EXPECT_EQ(received[0].length, 8);
  EXPECT_EQ(received[0].data, (classic_frame(0, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88}).data));
  EXPECT_TRUE(received[1].extended);
  EXPECT_TRUE(received[1].remote);
  EXPECT_EQ(received[1].id, 0x1F334455U);
  EXPECT_EQ(received[1].length, 3);
  EXPECT_TRUE(received[2].fd);
  EXPECT_EQ(received[2].fd_flags, CanFrame::kBitRateSwitch | CanFrame::kErrorStateIndicator);
  EXPECT_EQ(received[2].length, 4);
  EXPECT_EQ(received[2].data[3], 0x44);
}

TEST(CanUtils, CandumpLogsOurFramesAndOurLogReaderReadsThemBack) {
  const std::string path = "/tmp/candump-ours.log";
  ASSERT_TRUE(test::start_candump("-n 3 vcan0,0:0,#FFFFFFFF", path)) << "candump did not bind to vcan0";
  SocketCan sender = open_socket();
  CanFrame fd = classic_frame(0x7FF, {});
  fd.fd = true;
  fd.length = 12;
  for (std::uint8_t i = 0; i < 12; ++i) fd.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  CanFrame error = classic_frame(0x40, {0, 0, 0, 0, 0, 0, 0, 0});
  error.error = true;
  error.extended = true;
  const std::vector<CanFrame> sent = {classic_frame(0x0C4, {0x01, 0x02, 0x03}), fd, error};
  for (const CanFrame& frame : sent) ASSERT_EQ(sender.send(frame, kSecond / 10), CanSendStatus::sent);

  const std::vector<CandumpRecord> logged = test::read_log_when_complete(path, sent.size());
  ASSERT_EQ(logged.size(), sent.size()) << "candump wrote:\n" << std::ifstream(path).rdbuf();
  for (std::size_t i = 0; i < sent.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(logged[i].interface, kInterface);
    EXPECT_EQ(logged[i].frame.id, sent[i].id);
    EXPECT_EQ(logged[i].frame.error, sent[i].error);
    EXPECT_EQ(logged[i].frame.fd, sent[i].fd);
    EXPECT_EQ(logged[i].frame.length, sent[i].length);
    EXPECT_EQ(logged[i].frame.data, sent[i].data);
  }
}

TEST(CanUtils, EgoStateDecodesWhatCansendPutsOnTheBus) {
  const DbcDatabase database = load_dbc(LSRE_CONFIG_DIR "/ego.dbc");
  EgoStateDecoder decoder(database, default_ego_mapping());
  RunningReceiver receiver(decoder.filters());
  // Frames written by our encoder, sent by cansend, decoded by our receiver.
  const DbcMessage& motion = *database.message("EgoMotion");
  std::array<std::uint8_t, 8> data{};
  ASSERT_TRUE(encode(*motion.signal("Speed"), 13.5, data));
  ASSERT_TRUE(encode(*motion.signal("YawRate"), -0.25, data));
  char command[96];
  std::snprintf(command, sizeof(command), "cansend vcan0 %03X#%02X%02X%02X%02X%02X%02X%02X%02X", motion.id, data[0],
                data[1], data[2], data[3], data[4], data[5], data[6], data[7]);
  run_shell(command);
  run_shell("cansend vcan0 7FF#0102");  // not an ego id: the kernel filter keeps it out
  ASSERT_TRUE(receiver.wait_for_frames(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const std::vector<CanFrame> frames = receiver.frames();
  ASSERT_EQ(frames.size(), 1U);
  decoder.on_frame(frames[0]);
  const EgoState state = decoder.state().load();
  EXPECT_NEAR(state.values[static_cast<std::size_t>(EgoQuantity::speed)], 13.5, 0.01);
  EXPECT_NEAR(state.values[static_cast<std::size_t>(EgoQuantity::yaw_rate)], -0.25, 0.001);
  EXPECT_EQ(state.received_ns[static_cast<std::size_t>(EgoQuantity::speed)], frames[0].timestamp_ns);
}

}  // namespace
}  // namespace lsre::hal
