// The DBC parser and signal codec: a hand-written database with every
// feature lsre reads (both byte orders, signed signals, scaling, ranges, units,
// receivers, extended ids, multiplexing, value tables, skipped sections),
// known bit layouts, encode/decode round trips for every signal, and malformed
// files refused with their line and column.
#include "lsre/hal/dbc.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

namespace lsre::hal {
namespace {

const std::string kVehicleDbc = std::string(LSRE_TEST_DATA_DIR) + "/dbc/vehicle.dbc";

TEST(Dbc, ReadsEveryFeatureOfTheTestDatabase) {
  const DbcDatabase database = load_dbc(kVehicleDbc);
  ASSERT_EQ(database.messages.size(), 4U);

  const DbcMessage* speed_message = database.message(256);
  ASSERT_NE(speed_message, nullptr);
  EXPECT_EQ(speed_message->name, "VehicleSpeed");
  EXPECT_EQ(speed_message->length, 8);
  EXPECT_EQ(speed_message->transmitter, "ECU");
  const DbcSignal* speed = speed_message->signal("Speed");
  ASSERT_NE(speed, nullptr);
  EXPECT_EQ(speed->start_bit, 0);
  EXPECT_EQ(speed->length, 16);
  EXPECT_EQ(speed->byte_order, ByteOrder::little_endian);
  EXPECT_FALSE(speed->is_signed);
  EXPECT_DOUBLE_EQ(speed->factor, 0.01);
  EXPECT_DOUBLE_EQ(speed->maximum, 655.35);
  EXPECT_EQ(speed->unit, "km/h");
  EXPECT_EQ(speed->receivers, (std::vector<std::string>{"LSRE", "Gateway"}));
  EXPECT_TRUE(speed_message->signal("YawRate")->is_signed);
  EXPECT_DOUBLE_EQ(speed_message->signal("YawRate")->minimum, -3.2768);
  EXPECT_EQ(speed_message->signal("Gear")->value_names.at(3), "Drive");

  const DbcSignal* rate = database.message("Steering")->signal("SteeringRate");
  EXPECT_EQ(rate->byte_order, ByteOrder::big_endian);
  EXPECT_DOUBLE_EQ(rate->offset, -1000.0);
  EXPECT_EQ(database.message("Steering")->signal("TurnSignal")->value_names.size(), 4U);

  const DbcMessage* extended = database.message("ExtendedStatus");
  EXPECT_TRUE(extended->extended);
  EXPECT_EQ(extended->id, 2364539904U & 0x1FFFFFFFU);
  EXPECT_EQ(database.message(extended->id, true), extended);
  EXPECT_EQ(database.message(extended->id, false), nullptr);

  const DbcMessage* diagnostics = database.message(768);
  EXPECT_EQ(diagnostics->signal("Page")->multiplexing, Multiplexing::multiplexor);
  EXPECT_EQ(diagnostics->signal("Current")->multiplexing, Multiplexing::multiplexed);
  EXPECT_EQ(diagnostics->signal("Current")->multiplex_value, 1);
  EXPECT_EQ(diagnostics->signal("Always")->multiplexing, Multiplexing::none);
}

TEST(Dbc, ExtractsKnownBitLayouts) {
  DbcSignal intel;
  intel.start_bit = 0;
  intel.length = 16;
  const std::array<std::uint8_t, 2> little = {0x34, 0x12};
  EXPECT_EQ(extract_raw(intel, little), 0x1234);

  DbcSignal motorola;
  motorola.byte_order = ByteOrder::big_endian;
  motorola.start_bit = 7;
  motorola.length = 16;
  const std::array<std::uint8_t, 2> big = {0x12, 0x34};
  EXPECT_EQ(extract_raw(motorola, big), 0x1234);

  motorola.start_bit = 3;  // low nibble of byte 0, then all of byte 1
  motorola.length = 12;
  const std::array<std::uint8_t, 2> nibble = {0xFA, 0xBC};
  EXPECT_EQ(extract_raw(motorola, nibble), 0xABC);

  DbcSignal signed_byte;
  signed_byte.start_bit = 8;
  signed_byte.length = 8;
  signed_byte.is_signed = true;
  const std::array<std::uint8_t, 2> minus_two = {0x00, 0xFE};
  EXPECT_EQ(extract_raw(signed_byte, minus_two), -2);
  signed_byte.factor = 0.5;
  signed_byte.offset = 10.0;
  EXPECT_DOUBLE_EQ(decode(signed_byte, minus_two), 9.0);
}

TEST(Dbc, EveryTestSignalRoundTripsWithoutTouchingItsNeighbours) {
  const DbcDatabase database = load_dbc(kVehicleDbc);
  std::mt19937 random(4);
  for (const DbcMessage& message : database.messages) {
    for (const DbcSignal& signal : message.signals) {
      for (int trial = 0; trial < 50; ++trial) {
        std::array<std::uint8_t, 8> data{};
        for (auto& byte : data) byte = static_cast<std::uint8_t>(random());
        std::vector<std::int64_t> others;
        for (const DbcSignal& other : message.signals) others.push_back(extract_raw(other, data));

        const double low = signal.minimum;
        const double high = (signal.minimum == 0.0 && signal.maximum == 0.0) ? 255.0 : signal.maximum;
        const double value = std::uniform_real_distribution<double>(low, high)(random);
        ASSERT_TRUE(encode(signal, value, data)) << message.name << "." << signal.name << " = " << value;
        EXPECT_NEAR(decode(signal, data), value, signal.factor / 2 + 1e-9) << message.name << "." << signal.name;
        for (std::size_t i = 0; i < message.signals.size(); ++i) {
          const DbcSignal& other = message.signals[i];
          if (other.name == signal.name || other.start_bit == signal.start_bit)
            continue;  // a multiplexed twin shares bits
          EXPECT_EQ(extract_raw(other, data), others[i]) << signal.name << " changed " << other.name;
        }
      }
    }
  }
}

TEST(Dbc, EncodingRefusesWhatDoesNotFitAndLeavesTheFrameAlone) {
  const DbcDatabase database = load_dbc(kVehicleDbc);
  const DbcSignal& speed = *database.message(256)->signal("Speed");
  std::array<std::uint8_t, 8> data{};
  data.fill(0xAA);
  const auto before = data;
  EXPECT_FALSE(encode(speed, 700.0, data)) << "above the maximum";
  EXPECT_FALSE(encode(speed, -1.0, data)) << "below the minimum";
  EXPECT_FALSE(encode(speed, std::nan(""), data));
  EXPECT_EQ(data, before);
  const DbcSignal& always = *database.message(768)->signal("Always");  // [0|0]: unbounded, 8 bits
  EXPECT_FALSE(encode(always, 256.0, data)) << "beyond the 8 raw bits";
  EXPECT_TRUE(encode(always, 255.0, data));
  std::array<std::uint8_t, 2> short_frame{};
  EXPECT_FALSE(encode(speed, 10.0, std::span<std::uint8_t>(short_frame.data(), 1))) << "frame too short";
}

TEST(Dbc, MultiplexedSignalsArePresentOnlyOnTheirPage) {
  const DbcDatabase database = load_dbc(kVehicleDbc);
  const DbcMessage& diagnostics = *database.message(768);
  std::array<std::uint8_t, 8> data{};
  ASSERT_TRUE(encode(*diagnostics.signal("Page"), 1, data));
  EXPECT_TRUE(is_present(diagnostics, *diagnostics.signal("Current"), data));
  EXPECT_FALSE(is_present(diagnostics, *diagnostics.signal("Voltage"), data));
  EXPECT_TRUE(is_present(diagnostics, *diagnostics.signal("Always"), data));
}

/// The message of the DbcError that parsing `text` throws, or "(accepted)".
std::string refusal(const std::string& text) {
  try {
    parse_dbc(text, "bad.dbc");
  } catch (const DbcError& error) {
    return error.what();
  }
  return "(accepted)";
}

TEST(Dbc, MalformedFilesAreRefusedWithLineAndColumn) {
  const std::string message = "BO_ 256 M: 8 ECU\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {message + " SG_ A 0|8@1+ (1,0) [0|1] \"\" X\n", "bad.dbc:2:8: expected ':' after the signal name, got '0'"},
      {message + " SG_ A : 0|8@2+ (1,0) [0|1] \"\" X\n", "bad.dbc:2:14: the byte order (0 Motorola, 1 Intel) must be"},
      {message + " SG_ A : 60|8@1+ (1,0) [0|1] \"\" X\n",
       "bad.dbc:2:6: signal 'A' (start bit 60, 8 bits) does not fit"},
      {message + " SG_ A : 0|8@1* (1,0) [0|1] \"\" X\n", "bad.dbc:2:15: unexpected character '*'"},
      {message + " SG_ A : 0|8@1+ (0,0) [0|1] \"\" X\n", "bad.dbc:2:6: signal 'A' has factor 0"},
      {message + " SG_ A : 0|8@1+ (1,0) [0|1] \"unit X\n", "bad.dbc:2:29: string is not closed"},
      {message + " SG_ A : 0|8@1+ (1,0) [0|1] \"\" X\n SG_ A : 8|8@1+ (1,0) [0|1] \"\" X\n",
       "bad.dbc:3:6: signal 'A' is defined twice"},
      {message + " SG_ B m1 : 0|8@1+ (1,0) [0|1] \"\" X\n",
       "bad.dbc: message 'M' has multiplexed signals but no multiplexor"},
      {" SG_ A : 0|8@1+ (1,0) [0|1] \"\" X\n", "bad.dbc:1:2: SG_ before any BO_"},
      {"FROB_ 1 2;\n", "bad.dbc:1:1: unknown keyword 'FROB_'"},
      {message + " SG_ A X : 0|8@1+ (1,0) [0|1] \"\" X\n", "bad.dbc:2:8: expected ':' or a multiplex indicator"},
      {message + message, "bad.dbc:2:5: message id 256 is defined twice"},
      {"BO_ 4000 M: 8 ECU\n", "bad.dbc:1:5: standard id 4000 exceeds 0x7FF"},
      {message + " SG_ A : 0|16@1+ (1,0) [0|1] \"\" X\nSIG_VALTYPE_ 256 A : 1;\n",
       "bad.dbc:3:14: signal 'A' is 16 bits, but SIG_VALTYPE_ 1 makes it a 32-bit IEEE 754 value"},
      {message + " SG_ A : 0|8@1+ (1,0) [0|1] \"\" X\nSG_MUL_VAL_ 256 A B 1-1;\n",
       "bad.dbc:3:13: SG_MUL_VAL_ for signal 'A', which is not multiplexed (mN)"},
      {message + " SG_ A M : 0|8@1+ (1,0) [0|1] \"\" X\n SG_ B m1 : 8|8@1+ (1,0) [0|1] \"\" X\n"
                 " SG_ C m1 : 16|8@1+ (1,0) [0|1] \"\" X\nSG_MUL_VAL_ 256 B C 1-1;\n",
       "bad.dbc: message 'M': signal 'B' is multiplexed by 'C' (SG_MUL_VAL_), which is not a multiplexor"},
      {message + " SG_ A m1M : 0|8@1+ (1,0) [0|1] \"\" X\n SG_ B m1M : 8|8@1+ (1,0) [0|1] \"\" X\n"
                 "SG_MUL_VAL_ 256 A B 1-1;\nSG_MUL_VAL_ 256 B A 1-1;\n",
       "bad.dbc: message 'M': the multiplexors of signal 'A' form a cycle"},
      {message + " SG_ A M : 0|8@1+ (1,0) [0|1] \"\" X\n SG_ B m1 : 8|8@1+ (1,0) [0|1] \"\" X\n"
                 "SG_MUL_VAL_ 256 B A 3-1;\n",
       "bad.dbc:4:21: multiplex range ends before it starts"},
      {"CM_ \"never closed\"\n", "bad.dbc:2:1: CM_ statement has no closing ';'"},
      {"BO_ 256 M 8 ECU\n", "bad.dbc:1:11: expected ':' after the message name, got '8'"},
      {message + "BA_ GenMsgCycleTime BO_ 256 100;\n", "bad.dbc:2:5: expected the attribute name in quotes"},
      {message + "BA_ \"GenMsgCycleTime\" BO_ 256 ;\n",
       "bad.dbc:2:31: expected the value of attribute \"GenMsgCycleTime\", got ';'"},
      {message + "BA_ \"GenMsgCycleTime\" BO_ 256 100\n", "BA_ statement has no closing ';'"},
      {"BO_ 256 M: 9 ECU\n", "bad.dbc:1:12: message 'M': 9 bytes is not a CAN data length (0..8, or CAN FD's 12"},
      {"BO_ 256 M: 63 ECU\n", "message 'M': 63 bytes is not a CAN data length"},
      {message + " SG_ A : 0|8@1+ (1,0) [10|0] \"\" X\n",
       "bad.dbc:2:6: signal 'A': its minimum 10 is above its maximum 0"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string got = refusal(text);
    EXPECT_NE(got.find(expected), std::string::npos) << "for:\n" << text << "got: " << got;
  }
}

TEST(Dbc, MessageAttributesAreKeptAsWrittenAndOthersReadPast) {
  const DbcDatabase database = parse_dbc(
      "BO_ 256 M: 8 ECU\n SG_ A : 0|8@1+ (1,0) [0|255] \"\" X\nBO_ 2147483904 E: 8 ECU\n"
      "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n"
      "BA_ \"BusType\" \"CAN\";\n"
      "BA_ \"GenSigStartValue\" SG_ 256 A 3;\n"
      "BA_ \"GenMsgCycleTime\" BO_ 256 100;\n"
      "BA_ \"Offset\" BO_ 256 -5;\n"
      "BA_ \"Note\" BO_ 2147483904 \"extended, id 0x100\";\n"
      "BA_ \"GenMsgCycleTime\" BO_ 999 20;\n",
      "attributes.dbc");
  const DbcMessage* standard = database.message(256);
  const DbcMessage* extended = database.message(256, /*extended=*/true);
  ASSERT_NE(standard, nullptr);
  ASSERT_NE(extended, nullptr);
  EXPECT_EQ(standard->attributes, (std::map<std::string, std::string>{{"GenMsgCycleTime", "100"}, {"Offset", "-5"}}));
  EXPECT_EQ(extended->attributes, (std::map<std::string, std::string>{{"Note", "extended, id 0x100"}}));
}

// A file of our own with each construct cantools reads in its normal mode and
// lsre once refused: `//` comments, a node list over several lines, the
// VECTOR__INDEPENDENT_SIG_MSG pseudo-message, value names of an unknown
// signal and of an environment variable, a lower-case 'm' multiplexor,
// SIG_VALTYPE_ float and double signals, extended multiplexing (SG_MUL_VAL_
// with ranges and a multiplexed multiplexor).
TEST(Dbc, WhatCantoolsAcceptsIsReadWithAWarningWhereTheFileIsOdd) {
  const DbcDatabase database = load_dbc(std::string(LSRE_TEST_DATA_DIR) + "/dbc/cantools_constructs.dbc");
  ASSERT_EQ(database.messages.size(), 4U);  // the pseudo-message is not one
  EXPECT_EQ(database.message("VECTOR__INDEPENDENT_SIG_MSG"), nullptr);
  ASSERT_EQ(database.warnings.size(), 3U);
  EXPECT_NE(database.warnings[0].find("cantools_constructs.dbc:14:5: VECTOR__INDEPENDENT_SIG_MSG"), std::string::npos)
      << database.warnings[0];
  EXPECT_NE(database.warnings[1].find(":18:11: signal 'Mode': lower-case 'm' read as the multiplexor"),
            std::string::npos)
      << database.warnings[1];
  EXPECT_NE(database.warnings[2].find(":35:6: VAL_ for unknown signal 'NoSuchSignal' of message 512: read past"),
            std::string::npos)
      << database.warnings[2];

  const DbcMessage& mixed = *database.message(512);
  EXPECT_EQ(mixed.multiplexor(), mixed.signal("Mode"));
  EXPECT_EQ(mixed.signal("Mode")->value_names.at(2), "two");
  const std::array<std::uint8_t, 8> mode2{0x02, 0x50, 0, 0, 0, 0, 0, 0};
  const std::array<std::uint8_t, 8> mode1{0x01, 0x50, 0, 0, 0, 0, 0, 0};
  EXPECT_TRUE(is_present(mixed, *mixed.signal("OnlyInMode2"), mode2));
  EXPECT_FALSE(is_present(mixed, *mixed.signal("OnlyInMode2"), mode1));
  EXPECT_DOUBLE_EQ(decode(*mixed.signal("OnlyInMode2"), mode2), 40.0);

  // IEEE 754: -2.5f is 0xC0200000 and 3.25 is 0x400A000000000000 (little endian here).
  const DbcMessage& floats = *database.message(513);
  const DbcSignal& pressure = *floats.signal("Pressure");
  EXPECT_EQ(pressure.value_type, SignalValueType::float32);
  EXPECT_EQ(floats.signal("Spare")->value_type, SignalValueType::integer);
  const std::array<std::uint8_t, 8> pressure_bytes{0x00, 0x00, 0x20, 0xC0, 0x07, 0, 0, 0};
  EXPECT_EQ(decode(pressure, pressure_bytes), -2.5);
  EXPECT_EQ(decode(*floats.signal("Spare"), pressure_bytes), 7.0);
  std::array<std::uint8_t, 8> encoded{};
  ASSERT_TRUE(encode(pressure, -2.5, encoded));
  EXPECT_EQ(encoded, (std::array<std::uint8_t, 8>{0x00, 0x00, 0x20, 0xC0, 0, 0, 0, 0}));
  const DbcSignal& angle = *database.message(514)->signal("Angle");
  EXPECT_EQ(angle.value_type, SignalValueType::float64);
  const std::array<std::uint8_t, 8> angle_bytes{0, 0, 0, 0, 0, 0, 0x0A, 0x40};
  EXPECT_EQ(decode(angle, angle_bytes), 3.25 * 2 + 1);  // scaled as any signal

  // Extended multiplexing: Leaf is present when Inner is 0 or 10..12 and
  // Inner itself is present (Outer 1 or 5..7); Direct when Outer is 3.
  ASSERT_NE(database.message(0x18FF01FE, true), nullptr);
  const DbcMessage& extended = *database.message(0x18FF01FE, true);
  const DbcSignal& inner = *extended.signal("Inner");
  const DbcSignal& leaf = *extended.signal("Leaf");
  const DbcSignal& direct = *extended.signal("Direct");
  EXPECT_TRUE(inner.also_multiplexor);
  EXPECT_EQ(leaf.multiplexor_name, "Inner");
  ASSERT_EQ(inner.multiplex_ranges.size(), 2U);
  EXPECT_EQ(inner.multiplex_ranges[1].first, 5);
  EXPECT_EQ(inner.multiplex_ranges[1].last, 7);
  auto frame = [](std::uint8_t outer, std::uint8_t inner_value) {
    return std::array<std::uint8_t, 8>{outer, inner_value, 0x11, 0x22, 0, 0, 0, 0};
  };
  EXPECT_TRUE(is_present(extended, inner, frame(6, 0)));
  EXPECT_FALSE(is_present(extended, inner, frame(2, 0)));
  EXPECT_TRUE(is_present(extended, leaf, frame(6, 11)));
  EXPECT_TRUE(is_present(extended, leaf, frame(1, 0)));
  EXPECT_FALSE(is_present(extended, leaf, frame(6, 9)));   // Inner out of Leaf's ranges
  EXPECT_FALSE(is_present(extended, leaf, frame(2, 11)));  // Inner itself absent
  EXPECT_TRUE(is_present(extended, direct, frame(3, 0)));
  EXPECT_FALSE(is_present(extended, direct, frame(1, 0)));
}

TEST(Dbc, AMissingFileIsAClearError) { EXPECT_THROW(load_dbc("/nonexistent/ego.dbc"), DbcError); }

}  // namespace
}  // namespace lsre::hal
