// The risk CAN frame: the CRC is CRC-8 SAE J1850, the alive counter runs
// 0..14 as E2E profile 1 wants, every field decodes with
// config/lsre_output.dbc through the DBC decoder (so the file and the code
// agree), the file's cycle time and E2E data id are lsred's defaults, and
// values out of range or not finite saturate or say "not available" instead
// of wrapping.
#include "lsre/daemon/risk_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string_view>

#include "lsre/daemon/crc8_sae_j1850.hpp"
#include "lsre/daemon/daemon_config.hpp"
#include "lsre/daemon/fault_flags.hpp"
#include "lsre/hal/dbc.hpp"

namespace lsre::daemon {
namespace {

constexpr std::uint16_t kDataId = 0x1A0;

TEST(Crc8SaeJ1850, MatchesTheCatalogueCheckValue) {
  constexpr std::string_view check = "123456789";
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(check.data());
  EXPECT_EQ(crc8_sae_j1850({bytes, check.size()}), 0x4B);
  const std::uint8_t zeros[4] = {0, 0, 0, 0};
  EXPECT_NE(crc8_sae_j1850(zeros), crc8_sae_j1850({zeros, 3})) << "length matters";
}

/// AUTOSAR's Crc_CalculateCRC8 as its specification defines it: the
/// register starts at 0xFF on a first call, else at StartValue XOR 0xFF; the
/// result is XORed with 0xFF.
std::uint8_t autosar_crc8(const std::uint8_t* bytes, std::size_t length, std::uint8_t start, bool first_call) {
  std::uint8_t crc = first_call ? 0xFF : static_cast<std::uint8_t>(start ^ 0xFF);
  for (std::size_t i = 0; i < length; ++i) {
    crc ^= bytes[i];
    for (int bit = 0; bit < 8; ++bit) crc = static_cast<std::uint8_t>(crc & 0x80 ? (crc << 1) ^ 0x1D : crc << 1);
  }
  return crc ^ 0xFF;
}

TEST(RiskFrame, TheCrcIsE2eProfile1sAsItsSpecificationComputesIt) {
  // E2E_P01Protect with DataIDMode BOTH: CRC8(low byte, start 0xFF, not first),
  // then the high byte, then the data, each chained; the result XORed with 0xFF.
  RiskFrameEncoder encoder(kDefaultRiskFrameId, 0x1234);
  for (int i = 0; i < 20; ++i) {
    const hal::CanFrame frame = encoder.encode({static_cast<models::RiskState>(i % 4), i % 5 == 0, 0.1F * i, -0.2F * i,
                                                0.05F * i, static_cast<std::uint32_t>(i) << 4, i % 2 == 0, i % 3 == 0});
    const std::uint8_t low = 0x34, high = 0x12;
    std::uint8_t crc = autosar_crc8(&low, 1, 0xFF, false);
    crc = autosar_crc8(&high, 1, crc, false);
    crc = autosar_crc8(frame.data.data() + 1, 7, crc, false);
    crc ^= 0xFF;
    EXPECT_EQ(frame.data[0], crc) << i;
  }
}

TEST(RiskFrame, EveryFieldDecodesWithTheOutputDbc) {
  const hal::DbcDatabase database = hal::load_dbc(LSRE_CONFIG_DIR "/lsre_output.dbc");
  const hal::DbcMessage* message = database.message(kDefaultRiskFrameId);
  ASSERT_NE(message, nullptr);
  RiskFrameEncoder encoder(kDefaultRiskFrameId, kDataId);
  const hal::CanFrame frame = encoder.encode({models::RiskState::unsafe, true, -1.234F, -0.5F, 0.8F,
                                              kFaultEgoStale | kFaultCameraLeft | kFaultCameraStale, true, false});
  EXPECT_EQ(frame.id, kDefaultRiskFrameId);
  EXPECT_EQ(frame.length, 8);
  const std::span<const std::uint8_t> data(frame.data.data(), 8);
  auto signal = [&](const char* name) { return hal::decode(*message->signal(name), data); };
  EXPECT_EQ(signal("State"), 2.0);
  EXPECT_EQ(signal("EarlyWarning"), 1.0);
  EXPECT_NEAR(signal("Margin"), -1.234, 1e-9);
  EXPECT_NEAR(signal("Value"), -0.5, 1e-9);
  EXPECT_NEAR(signal("Risk"), 0.8, 1e-9);
  EXPECT_EQ(signal("RolloutCutShort"), 1.0);
  EXPECT_EQ(signal("DeadlineMissed"), 0.0);
  EXPECT_EQ(signal("FaultSummary"), kSummaryCamera | kSummaryEgoStale);
  EXPECT_EQ(signal("AliveCounter"), 0.0);
  EXPECT_EQ(signal("Crc"), risk_frame_crc(frame.data.data(), kDataId));
  EXPECT_EQ(message->signal("State")->value_names.size(), 4U);
}

TEST(RiskFrame, TheOutputDbcCarriesLsredsCycleTimeAndE2eSettingsAsAttributes) {
  const hal::DbcDatabase database = hal::load_dbc(LSRE_CONFIG_DIR "/lsre_output.dbc");
  const hal::DbcMessage* message = database.message(kDefaultRiskFrameId);
  ASSERT_NE(message, nullptr);
  const DaemonConfig defaults;  // lsred.toml's defaults: tick.period_ms, can_output.data_id
  EXPECT_EQ(message->attributes.at("GenMsgCycleTime"), std::to_string(defaults.tick.period_ns / 1'000'000));
  EXPECT_EQ(message->attributes.at("GenMsgSendType"), "0") << "Cyclic, the first of its ENUM";
  EXPECT_EQ(message->attributes.at("E2EDataID"), std::to_string(defaults.can_output.data_id));
  EXPECT_EQ(message->attributes.at("E2EProfile"), "AUTOSAR E2E profile 1");
  EXPECT_EQ(defaults.can_output.data_id, kDataId);
  EXPECT_EQ(defaults.can_output.id, kDefaultRiskFrameId);
}

TEST(RiskFrame, TheAliveCounterRunsZeroToFourteenAndEveryCrcChecks) {
  RiskFrameEncoder encoder(kDefaultRiskFrameId, kDataId);
  for (int i = 0; i < 40; ++i) {
    const DecodedRiskFrame decoded = decode_risk_frame(encoder.encode({}), kDataId);
    EXPECT_TRUE(decoded.crc_ok) << i;
    EXPECT_EQ(decoded.counter, i % 15) << i;
  }
}

TEST(RiskFrame, ACorruptedByteOrAnotherDataIdFailsTheCrc) {
  RiskFrameEncoder encoder(kDefaultRiskFrameId, kDataId);
  const hal::CanFrame frame = encoder.encode({models::RiskState::safe, false, 2.0F, 1.5F, 0.0F, 0, false, false});
  EXPECT_FALSE(decode_risk_frame(frame, kDataId + 1).crc_ok) << "the data id is part of the CRC";
  for (std::size_t byte = 0; byte < 8; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      hal::CanFrame corrupted = frame;
      corrupted.data[byte] ^= static_cast<std::uint8_t>(1U << bit);
      EXPECT_FALSE(decode_risk_frame(corrupted, kDataId).crc_ok) << "byte " << byte << " bit " << bit;
    }
  }
}

TEST(RiskFrame, AFrameTheSenderNeverSendsIsNotSoundWhateverItsCrc) {
  RiskFrameEncoder encoder(kDefaultRiskFrameId, kDataId);
  const hal::CanFrame sent = encoder.encode({models::RiskState::safe, false, 2.0F, 1.5F, 0.5F, 0, false, false});
  EXPECT_TRUE(decode_risk_frame(sent, kDataId).sound());
  // Each with a CRC recomputed over the changed bytes, as a faulty sender would.
  const auto with_crc = [](hal::CanFrame frame) {
    frame.data[0] = risk_frame_crc(frame.data.data(), kDataId);
    return frame;
  };
  hal::CanFrame counter = sent;
  counter.data[1] = static_cast<std::uint8_t>((counter.data[1] & 0xF0U) | 15U);
  hal::CanFrame risk = sent;
  risk.data[6] = 251;
  hal::CanFrame summary = sent;
  summary.data[7] = 1U << 6;  // no fault maps to bit 6
  hal::CanFrame fd = sent;
  fd.fd = true;
  hal::CanFrame short_frame = sent;
  short_frame.length = 7;
  const std::pair<hal::CanFrame, std::string> cases[] = {
      {with_crc(counter), "alive counter 15, which profile 1 never sends"},
      {with_crc(risk), "risk byte above 250 (1.0)"},
      {with_crc(summary), "a fault summary bit lsred never sets"},
      {fd, "not an 8-byte classic CAN data frame"},
      {short_frame, "not an 8-byte classic CAN data frame"},
  };
  for (const auto& [frame, problem] : cases) {
    const DecodedRiskFrame decoded = decode_risk_frame(frame, kDataId);
    EXPECT_FALSE(decoded.sound()) << problem;
    ASSERT_NE(decoded.problem, nullptr) << problem;
    EXPECT_EQ(std::string(decoded.problem), problem);
  }
  EXPECT_TRUE(decode_risk_frame(with_crc(counter), kDataId).crc_ok) << "the CRC alone would have taken it";
}

TEST(RiskFrame, ValuesSaturateAndNonFiniteOnesAreNotAvailable) {
  RiskFrameEncoder encoder(kDefaultRiskFrameId, kDataId);
  DecodedRiskFrame decoded = decode_risk_frame(
      encoder.encode({models::RiskState::safe, false, 100.0F, -100.0F, 7.0F, 0, false, true}), kDataId);
  EXPECT_FLOAT_EQ(decoded.margin, 16.383F) << "the margin has 15 bits";
  EXPECT_FALSE(decoded.warning) << "a saturated margin does not spill into the warning bit";
  decoded =
      decode_risk_frame(encoder.encode({models::RiskState::safe, true, -100.0F, 0.0F, 0.0F, 0, false, false}), kDataId);
  EXPECT_FLOAT_EQ(decoded.margin, -16.383F);
  EXPECT_TRUE(decoded.warning);
  decoded = decode_risk_frame(encoder.encode({models::RiskState::safe, false, 100.0F, -100.0F, 7.0F, 0, false, true}),
                              kDataId);
  EXPECT_FLOAT_EQ(decoded.value, -32.767F);
  EXPECT_FLOAT_EQ(decoded.risk, 1.0F);
  EXPECT_TRUE(decoded.deadline_missed);
  const float nan = std::nanf("");
  decoded = decode_risk_frame(
      encoder.encode({models::RiskState::fault, true, nan, INFINITY, nan, kFaultTickStalled, false, false}), kDataId);
  EXPECT_TRUE(std::isnan(decoded.margin));
  EXPECT_TRUE(decoded.warning);
  EXPECT_TRUE(std::isnan(decoded.value));
  EXPECT_TRUE(std::isnan(decoded.risk));
  EXPECT_EQ(decoded.state, models::RiskState::fault);
  EXPECT_EQ(decoded.fault_summary, kSummaryTickStalled);
}

TEST(RiskFrame, AnExtendedIdIsSentAsExtended) {
  RiskFrameEncoder encoder(0x18FF1234, kDataId);
  EXPECT_TRUE(encoder.encode({}).extended);
}

}  // namespace
}  // namespace lsre::daemon
