// The parts of the CAN side that need no CAN kernel: error-frame decoding,
// the reconnect back-off, and how opening a socket fails. (The sockets
// themselves are tested for real in the VM: socketcan_test.cpp.)
#include <gtest/gtest.h>

#include <string>

#include "lsre/hal/can_error_frame.hpp"
#include "lsre/hal/reconnect_backoff.hpp"
#include "lsre/hal/socketcan.hpp"

namespace lsre::hal {
namespace {

CanFrame error_frame(std::uint32_t classes, std::array<std::uint8_t, 8> data) {
  CanFrame frame;
  frame.error = true;
  frame.extended = true;
  frame.id = classes;
  frame.length = 8;
  std::copy(data.begin(), data.end(), frame.data.begin());
  return frame;
}

TEST(CanErrorFrame, DecodesClassesControllerStateAndCounters) {
  // controller problem (0x04) with transmit warning (0x08), counters (0x200): tx 97, rx 3
  const CanErrorFrame warning = decode_error_frame(error_frame(0x204, {0, 0x08, 0, 0, 0, 0, 97, 3}));
  EXPECT_TRUE(warning.controller_problem);
  EXPECT_TRUE(warning.error_warning);
  EXPECT_FALSE(warning.error_passive);
  EXPECT_FALSE(warning.bus_off);
  ASSERT_TRUE(warning.has_counters);
  EXPECT_EQ(warning.transmit_errors, 97);
  EXPECT_EQ(warning.receive_errors, 3);

  const CanErrorFrame others = decode_error_frame(error_frame(0x1 | 0x2 | 0x8 | 0x10 | 0x20 | 0x80 | 0x100, {}));
  EXPECT_TRUE(others.transmit_timeout);
  EXPECT_TRUE(others.lost_arbitration);
  EXPECT_TRUE(others.protocol_violation);
  EXPECT_TRUE(others.transceiver_problem);
  EXPECT_TRUE(others.no_acknowledge);
  EXPECT_TRUE(others.bus_error);
  EXPECT_TRUE(others.restarted);
  EXPECT_FALSE(others.controller_problem);
  EXPECT_FALSE(others.has_counters);

  const CanErrorFrame recovered = decode_error_frame(error_frame(0x04, {0, 0x40, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(recovered.back_to_error_active);
  const CanErrorFrame overflow = decode_error_frame(error_frame(0x04, {0, 0x03, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(overflow.receive_overflow);
  EXPECT_TRUE(overflow.transmit_overflow);
}

TEST(CanErrorFrame, ADataFrameWithTheSameIdIsNotAnError) {
  CanFrame data = error_frame(0x40, {});
  data.error = false;
  EXPECT_FALSE(decode_error_frame(data).bus_off);
}

TEST(CanErrorFrame, CountersNeedEightBytes) {
  CanFrame short_frame = error_frame(0x200, {0, 0, 0, 0, 0, 0, 9, 9});
  short_frame.length = 6;
  EXPECT_FALSE(decode_error_frame(short_frame).has_counters);
}

TEST(ReconnectBackoff, DoublesUpToTheCeilingAndStartsOverAfterASuccess) {
  ReconnectBackoff backoff(100, 700);
  EXPECT_EQ(backoff.next_delay_ns(), 100);
  EXPECT_EQ(backoff.next_delay_ns(), 200);
  EXPECT_EQ(backoff.next_delay_ns(), 400);
  EXPECT_EQ(backoff.next_delay_ns(), 700);
  EXPECT_EQ(backoff.next_delay_ns(), 700);
  EXPECT_EQ(backoff.failures(), 5U);
  backoff.reset();
  EXPECT_EQ(backoff.failures(), 0U);
  EXPECT_EQ(backoff.next_delay_ns(), 100);
}

TEST(SocketCan, OpeningAMissingInterfaceNamesItAndTheFailingCall) {
  try {
    SocketCan socket({"lsre_none0", {}, true, true});
    FAIL() << "opened a socket on an interface that does not exist";
  } catch (const CanSocketError& error) {
    // Here the kernel may have no CAN at all (socket() fails) or no such
    // interface (if_nametoindex fails); either way the message says which.
    const std::string message = error.what();
    EXPECT_EQ(message.rfind("lsre_none0: ", 0), 0U) << message;
    EXPECT_TRUE(message.find("socket(") != std::string::npos || message.find("if_nametoindex") != std::string::npos)
        << message;
    EXPECT_NE(error.error_number(), 0);
  }
}

TEST(SocketCan, RefusesAnInterfaceNameTheKernelCannotHold) {
  EXPECT_THROW(SocketCan({"", {}, true, true}), CanSocketError);
  EXPECT_THROW(SocketCan({"a_name_of_16_chars", {}, true, true}), CanSocketError);
}

}  // namespace
}  // namespace lsre::hal
