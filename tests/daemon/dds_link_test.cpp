// DDS for real: a Cyclone DDS publisher and subscriber on the loopback
// interface (config/cyclonedds.xml), each test on its own domain. Reports
// and health cross intact with the declared QoS: a late subscriber still
// gets the last report (transient-local, keep-last 1), and a writer that
// stops writing is seen missing its deadline and losing its liveliness.
#include "lsre/daemon/dds_link.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <thread>

namespace lsre::daemon {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

DdsSettings settings_for_test(std::uint32_t domain_offset) {
  DdsSettings settings;
  // Unique per test and per process (domains 0..59), so parallel test runs do not meet.
  settings.domain = (static_cast<std::uint32_t>(getpid()) % 15) * 4 + domain_offset;
  settings.cyclonedds_config = "file://" LSRE_CONFIG_DIR "/cyclonedds.xml";
  return settings;
}

TickReport report(std::uint64_t tick) {
  TickReport result;
  result.stamp_ns = 1'700'000'000'123'456'789LL + static_cast<std::int64_t>(tick) * 100'000'000;
  result.tick = tick;
  result.margin = -0.25F;
  result.value = -0.5F;
  result.risk = 0.625F;
  result.state = models::RiskState::unsafe;
  result.early_warning = false;  // not the default: a field lost on the way would read true
  result.faults = 0x12345;
  result.rollout_steps = 37;
  result.rollout_cut_short = true;
  result.counterfactual_count = 3;
  result.counterfactual_values = {0.1F, 0.2F, 0.3F};
  result.latency_us = 1800;
  result.deadline_misses = 2;
  return result;
}

bool wait_for_match(const DdsSubscriber& subscriber) {
  for (int i = 0; i < 500; ++i) {
    if (subscriber.risk_status().matched_writers > 0) return true;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return false;
}

TEST(DdsLink, ReportsAndHealthCrossIntact) {
  const DdsSettings settings = settings_for_test(0);
  DdsPublisher publisher(settings);
  DdsSubscriber subscriber(settings);
  ASSERT_TRUE(wait_for_match(subscriber));
  ASSERT_TRUE(publisher.publish(report(7)));
  const std::optional<TickReport> received = subscriber.next_report(seconds(5));
  ASSERT_TRUE(received.has_value());
  const TickReport expected = report(7);
  EXPECT_EQ(received->stamp_ns, expected.stamp_ns);
  EXPECT_EQ(received->tick, 7U);
  EXPECT_EQ(received->margin, expected.margin);
  EXPECT_EQ(received->value, expected.value);
  EXPECT_EQ(received->risk, expected.risk);
  EXPECT_EQ(received->state, models::RiskState::unsafe);
  EXPECT_FALSE(received->early_warning);
  EXPECT_EQ(received->faults, expected.faults);
  EXPECT_EQ(received->rollout_steps, 37);
  EXPECT_TRUE(received->rollout_cut_short);
  EXPECT_EQ(received->counterfactual_count, 3);
  EXPECT_EQ(received->counterfactual_values, expected.counterfactual_values);
  EXPECT_EQ(received->latency_us, 1800U);
  EXPECT_EQ(received->deadline_misses, 2U);

  HealthReport health;
  health.ticks = 1234;
  health.latency_p99_ms = 2.5F;
  health.camera_age_ms = {10.0F, 20.0F, 30.0F, -1.0F};
  health.camera_faults = {0, 2, 0, 1};
  health.model_id = "lsre-v1 sha256:abcd";
  health.engine = "cpu";
  health.watchdog_tripped = true;
  health.recordings_written = 7;
  health.recordings_dropped = 2;
  ASSERT_TRUE(publisher.publish(health));
  const std::optional<HealthReport> health_received = subscriber.next_health(seconds(5));
  ASSERT_TRUE(health_received.has_value());
  EXPECT_EQ(health_received->ticks, 1234U);
  EXPECT_EQ(health_received->latency_p99_ms, 2.5F);
  EXPECT_EQ(health_received->camera_age_ms, health.camera_age_ms);
  EXPECT_EQ(health_received->camera_faults, health.camera_faults);
  EXPECT_EQ(health_received->model_id, health.model_id);
  EXPECT_EQ(health_received->engine, "cpu");
  EXPECT_TRUE(health_received->watchdog_tripped);
  EXPECT_EQ(health_received->recordings_written, 7U);
  EXPECT_EQ(health_received->recordings_dropped, 2U);
}

TEST(DdsLink, ARecordingRequestReachesTheDaemonsReaderWithItsReason) {
  DdsSettings settings = settings_for_test(3);
  settings.record_request_topic = "rt/lsre/record_request_test";
  DdsPublisher publisher(settings);
  std::string reason;
  EXPECT_FALSE(publisher.take_record_request(reason)) << "nothing requested yet";
  DdsRecordRequester requester(settings, settings.record_request_topic);
  ASSERT_TRUE(requester.request("driver pressed record", seconds(5)));
  ASSERT_TRUE(requester.request("", seconds(5)));
  const auto deadline = std::chrono::steady_clock::now() + seconds(5);
  while (!publisher.take_record_request(reason) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(10));
  }
  EXPECT_EQ(reason, "driver pressed record");
  ASSERT_TRUE(publisher.take_record_request(reason)) << "the second request, acknowledged before request() returned";
  EXPECT_EQ(reason, "");
  EXPECT_FALSE(publisher.take_record_request(reason));

  DdsSettings without = settings_for_test(3);  // no request topic: nothing to read
  without.record_request_topic.clear();
  DdsPublisher deaf(without);
  EXPECT_FALSE(deaf.take_record_request(reason));
  DdsRecordRequester unheard(without, "rt/lsre/record_request_nobody_reads");
  EXPECT_FALSE(unheard.request("anyone?", milliseconds(300)));
}

TEST(DdsLink, ALateSubscriberGetsTheLastReportOnly) {
  const DdsSettings settings = settings_for_test(1);
  DdsPublisher publisher(settings);
  for (std::uint64_t tick = 1; tick <= 5; ++tick) ASSERT_TRUE(publisher.publish(report(tick)));
  DdsSubscriber subscriber(settings);  // joins after the writes: transient-local, keep-last 1
  const std::optional<TickReport> received = subscriber.next_report(seconds(5));
  ASSERT_TRUE(received.has_value());
  EXPECT_EQ(received->tick, 5U);
  EXPECT_FALSE(subscriber.next_report(milliseconds(300)).has_value()) << "only the last one is kept";
}

TEST(DdsLink, AWriterThatFallsSilentMissesItsDeadlineAndLosesLiveliness) {
  const DdsSettings settings = settings_for_test(2);
  DdsPublisher publisher(settings);
  DdsSubscriber subscriber(settings);
  ASSERT_TRUE(wait_for_match(subscriber));
  for (std::uint64_t tick = 1; tick <= 5; ++tick) {
    ASSERT_TRUE(publisher.publish(report(tick)));
    ASSERT_TRUE(subscriber.next_report(seconds(5)).has_value());
    std::this_thread::sleep_for(milliseconds(50));
  }
  EXPECT_EQ(subscriber.risk_status().alive_writers, 1U);
  // Silence: 150 ms deadline and 300 ms lease pass with nothing written.
  bool missed = false;
  bool lost = false;
  for (int i = 0; i < 300 && !(missed && lost); ++i) {
    std::this_thread::sleep_for(milliseconds(10));
    const DdsReaderStatus status = subscriber.risk_status();
    missed = missed || status.deadline_missed_total > 0;
    lost = lost || status.not_alive_writers > 0;
  }
  EXPECT_TRUE(missed) << "requested deadline missed";
  EXPECT_TRUE(lost) << "liveliness lost";
  ASSERT_TRUE(publisher.publish(report(6)));  // writing again makes it alive again
  ASSERT_TRUE(subscriber.next_report(seconds(5)).has_value());
  EXPECT_EQ(subscriber.risk_status().alive_writers, 1U);
}

TEST(DdsLink, ABadCycloneConfigIsAClearError) {
  DdsSettings settings = settings_for_test(3);
  settings.cyclonedds_config = "<CycloneDDS><Domain><General><NoSuchElement/></General></Domain></CycloneDDS>";
  try {
    DdsPublisher publisher(settings);
    FAIL() << "accepted a bad config";
  } catch (const DdsError& error) {
    EXPECT_NE(std::string(error.what()).find("dds_create_domain"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace lsre::daemon
