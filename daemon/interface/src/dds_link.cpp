// DdsPublisher and DdsSubscriber on the Cyclone DDS C API (see dds_link.hpp).
#include "lsre/daemon/dds_link.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <cstring>

#include "Health.h"
#include "RecordRequest.h"
#include "SemanticRisk.h"

namespace lsre::daemon {
namespace {

constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;

dds_entity_t check(dds_entity_t result, const std::string& call) {
  if (result < 0) throw DdsError(call + " failed: " + dds_strretcode(result));
  return result;
}

/// The participant for `settings.domain`, with lsred's Cyclone config when one is given.
dds_entity_t create_participant(const DdsSettings& settings) {
  if (!settings.cyclonedds_config.empty()) {
    const dds_entity_t domain = dds_create_domain(settings.domain, settings.cyclonedds_config.c_str());
    // Another participant of this process created the domain already: it is shared.
    if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
      check(domain, "dds_create_domain(" + std::to_string(settings.domain) + ")");
    }
  }
  return check(dds_create_participant(settings.domain, nullptr, nullptr),
               "dds_create_participant(domain " + std::to_string(settings.domain) + ")");
}

/// docs/architecture.md section 7: reliable, keep-last 1, transient-local, a deadline, liveliness manual by topic.
dds_qos_t* topic_qos(std::int64_t deadline_ns, std::int64_t lease_ns) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_deadline(qos, deadline_ns);
  dds_qset_liveliness(qos, DDS_LIVELINESS_MANUAL_BY_TOPIC, lease_ns);
  return qos;
}

/// Recording requests: reliable, a few kept, volatile (a late lsred does not act on old ones).
dds_qos_t* request_qos() {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 16);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  return qos;
}

struct QosHolder {
  dds_qos_t* qos;
  ~QosHolder() { dds_delete_qos(qos); }
  explicit QosHolder(dds_qos_t* owned) : qos(owned) {}
  QosHolder(const QosHolder&) = delete;
  QosHolder& operator=(const QosHolder&) = delete;
};

/// Both topics of `settings` on `participant`, with the QoS their readers and writers use too.
struct Topics {
  Topics(dds_entity_t participant, const DdsSettings& settings)
      : risk_qos{topic_qos(settings.risk_deadline_ns, settings.risk_lease_ns)},
        health_qos{topic_qos(settings.health_deadline_ns, settings.health_lease_ns)},
        risk(check(dds_create_topic(participant, &lsre_msg_dds__SemanticRisk__desc, settings.risk_topic.c_str(),
                                    risk_qos.qos, nullptr),
                   "dds_create_topic(" + settings.risk_topic + ")")),
        health(check(dds_create_topic(participant, &lsre_msg_dds__Health__desc, settings.health_topic.c_str(),
                                      health_qos.qos, nullptr),
                     "dds_create_topic(" + settings.health_topic + ")")) {}
  QosHolder risk_qos;
  QosHolder health_qos;
  dds_entity_t risk;
  dds_entity_t health;
};

builtin_interfaces_msg_dds__Time_ to_stamp(std::int64_t ns) {
  return {static_cast<int32_t>(ns / kNanosecondsPerSecond), static_cast<uint32_t>(ns % kNanosecondsPerSecond)};
}

std::int64_t from_stamp(const builtin_interfaces_msg_dds__Time_& stamp) {
  return static_cast<std::int64_t>(stamp.sec) * kNanosecondsPerSecond + stamp.nanosec;
}

lsre_msg_dds__SemanticRisk_ to_message(const TickReport& report) {
  lsre_msg_dds__SemanticRisk_ message{};
  message.stamp = to_stamp(report.stamp_ns);
  message.tick = report.tick;
  message.margin = report.margin;
  message.value = report.value;
  message.risk = report.risk;
  message.state = static_cast<uint8_t>(report.state);
  message.early_warning = report.early_warning;
  message.fault_flags = report.faults;
  message.rollout_steps = report.rollout_steps;
  message.rollout_cut_short = report.rollout_cut_short;
  message.counterfactual_count = report.counterfactual_count;
  std::copy(report.counterfactual_values.begin(), report.counterfactual_values.end(), message.counterfactual_values);
  message.latency_us = report.latency_us;
  message.deadline_misses = report.deadline_misses;
  return message;
}

TickReport from_message(const lsre_msg_dds__SemanticRisk_& message) {
  TickReport report;
  report.stamp_ns = from_stamp(message.stamp);
  report.tick = message.tick;
  report.margin = message.margin;
  report.value = message.value;
  report.risk = message.risk;
  report.state = static_cast<models::RiskState>(std::min<uint8_t>(message.state, 3));
  report.early_warning = message.early_warning;
  report.faults = message.fault_flags;
  report.rollout_steps = message.rollout_steps;
  report.rollout_cut_short = message.rollout_cut_short;
  // From the wire: no more values than the array holds, whatever a writer says.
  report.counterfactual_count = std::min<std::uint8_t>(message.counterfactual_count, models::kMaxCounterfactualPlans);
  std::copy(std::begin(message.counterfactual_values), std::end(message.counterfactual_values),
            report.counterfactual_values.begin());
  report.latency_us = message.latency_us;
  report.deadline_misses = message.deadline_misses;
  return report;
}

HealthReport from_message(const lsre_msg_dds__Health_& message) {
  HealthReport report;
  report.stamp_ns = from_stamp(message.stamp);
  report.ticks = message.ticks;
  report.deadline_misses = message.deadline_misses;
  report.overruns = message.overruns;
  report.rollouts_cut_short = message.rollouts_cut_short;
  report.latency_median_ms = message.latency_median_ms;
  report.latency_p99_ms = message.latency_p99_ms;
  report.latency_max_ms = message.latency_max_ms;
  std::copy(std::begin(message.camera_age_ms), std::end(message.camera_age_ms), report.camera_age_ms.begin());
  std::copy(std::begin(message.camera_faults), std::end(message.camera_faults), report.camera_faults.begin());
  report.ego_age_ms = message.ego_age_ms;
  report.fault_flags = message.fault_flags;
  report.can_frames = message.can_frames;
  report.can_error_frames = message.can_error_frames;
  report.can_bus_off_events = message.can_bus_off_events;
  report.can_dropped_frames = message.can_dropped_frames;
  report.can_reconnects = message.can_reconnects;
  report.watchdog_tripped = message.watchdog_tripped;
  report.recordings_written = message.recordings_written;
  report.recordings_dropped = message.recordings_dropped;
  report.model_id = message.model_id != nullptr ? message.model_id : "";
  report.engine = message.engine != nullptr ? message.engine : "";
  return report;
}

}  // namespace

// ---- publisher ----

struct DdsPublisher::Entities {
  dds_entity_t participant = 0;
  dds_entity_t risk_writer = 0;
  dds_entity_t health_writer = 0;
  dds_entity_t request_reader = 0;  // 0: no request topic
  ~Entities() {
    if (participant > 0) dds_delete(participant);  // deletes its topics and writers with it
  }
};

DdsPublisher::DdsPublisher(const DdsSettings& settings) : entities_(std::make_unique<Entities>()) {
  entities_->participant = create_participant(settings);
  const Topics topics(entities_->participant, settings);
  entities_->risk_writer = check(dds_create_writer(entities_->participant, topics.risk, topics.risk_qos.qos, nullptr),
                                 "dds_create_writer(" + settings.risk_topic + ")");
  entities_->health_writer =
      check(dds_create_writer(entities_->participant, topics.health, topics.health_qos.qos, nullptr),
            "dds_create_writer(" + settings.health_topic + ")");
  if (!settings.record_request_topic.empty()) {
    const QosHolder qos(request_qos());
    const dds_entity_t topic = check(dds_create_topic(entities_->participant, &lsre_msg_dds__RecordRequest__desc,
                                                      settings.record_request_topic.c_str(), qos.qos, nullptr),
                                     "dds_create_topic(" + settings.record_request_topic + ")");
    entities_->request_reader = check(dds_create_reader(entities_->participant, topic, qos.qos, nullptr),
                                      "dds_create_reader(" + settings.record_request_topic + ")");
  }
}

DdsPublisher::~DdsPublisher() = default;

bool DdsPublisher::take_record_request(std::string& reason) noexcept {
  if (entities_->request_reader == 0) return false;
  for (;;) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t taken = dds_take(entities_->request_reader, samples, info, 1, 1);
    if (taken <= 0) return false;
    const bool valid = info[0].valid_data;
    if (valid) {
      const auto* message = static_cast<const lsre_msg_dds__RecordRequest_*>(samples[0]);
      try {
        reason = message->reason != nullptr ? message->reason : "";
      } catch (...) {  // no memory for the words: the request still counts
        reason.clear();
      }
    }
    dds_return_loan(entities_->request_reader, samples, taken);
    if (valid) return true;
  }
}

// ---- recording requests ----

struct DdsRecordRequester::Entities {
  dds_entity_t participant = 0;
  dds_entity_t writer = 0;
  ~Entities() {
    if (participant > 0) dds_delete(participant);
  }
};

DdsRecordRequester::DdsRecordRequester(const DdsSettings& settings, const std::string& topic_name)
    : entities_(std::make_unique<Entities>()) {
  entities_->participant = create_participant(settings);
  const QosHolder qos(request_qos());
  const dds_entity_t topic = check(dds_create_topic(entities_->participant, &lsre_msg_dds__RecordRequest__desc,
                                                    topic_name.c_str(), qos.qos, nullptr),
                                   "dds_create_topic(" + topic_name + ")");
  entities_->writer = check(dds_create_writer(entities_->participant, topic, qos.qos, nullptr),
                            "dds_create_writer(" + topic_name + ")");
}

DdsRecordRequester::~DdsRecordRequester() = default;

bool DdsRecordRequester::request(const std::string& reason, std::chrono::nanoseconds timeout) {
  const dds_time_t deadline = dds_time() + timeout.count();
  for (;;) {
    dds_publication_matched_status_t matched{};
    dds_get_publication_matched_status(entities_->writer, &matched);
    if (matched.current_count > 0) break;
    if (dds_time() >= deadline) return false;
    dds_sleepfor(DDS_MSECS(10));
  }
  lsre_msg_dds__RecordRequest_ message{};
  const std::int64_t now = dds_time();
  message.stamp = to_stamp(now);
  message.reason = const_cast<char*>(reason.c_str());  // only read during the write
  if (dds_write(entities_->writer, &message) != DDS_RETCODE_OK) return false;
  // The caller may exit at once: the request must have reached lsred first.
  return dds_wait_for_acks(entities_->writer, std::max<dds_duration_t>(deadline - dds_time(), DDS_MSECS(500))) ==
         DDS_RETCODE_OK;
}

bool DdsPublisher::publish(const TickReport& report) noexcept {
  const lsre_msg_dds__SemanticRisk_ message = to_message(report);
  return dds_write(entities_->risk_writer, &message) == DDS_RETCODE_OK;  // a write asserts liveliness
}

bool DdsPublisher::publish(const HealthReport& report) noexcept {
  lsre_msg_dds__Health_ message{};
  message.stamp = to_stamp(report.stamp_ns);
  message.ticks = report.ticks;
  message.deadline_misses = report.deadline_misses;
  message.overruns = report.overruns;
  message.rollouts_cut_short = report.rollouts_cut_short;
  message.latency_median_ms = report.latency_median_ms;
  message.latency_p99_ms = report.latency_p99_ms;
  message.latency_max_ms = report.latency_max_ms;
  std::copy(report.camera_age_ms.begin(), report.camera_age_ms.end(), message.camera_age_ms);
  std::copy(report.camera_faults.begin(), report.camera_faults.end(), message.camera_faults);
  message.ego_age_ms = report.ego_age_ms;
  message.fault_flags = report.fault_flags;
  message.can_frames = report.can_frames;
  message.can_error_frames = report.can_error_frames;
  message.can_bus_off_events = report.can_bus_off_events;
  message.can_dropped_frames = report.can_dropped_frames;
  message.can_reconnects = report.can_reconnects;
  message.watchdog_tripped = report.watchdog_tripped;
  message.recordings_written = report.recordings_written;
  message.recordings_dropped = report.recordings_dropped;
  // The strings are only read during the write.
  message.model_id = const_cast<char*>(report.model_id.c_str());
  message.engine = const_cast<char*>(report.engine.c_str());
  return dds_write(entities_->health_writer, &message) == DDS_RETCODE_OK;
}

// ---- subscriber ----

struct DdsSubscriber::Entities {
  dds_entity_t participant = 0;
  dds_entity_t risk_reader = 0;
  dds_entity_t health_reader = 0;
  dds_entity_t risk_waitset = 0;
  dds_entity_t health_waitset = 0;
  ~Entities() {
    if (participant > 0) dds_delete(participant);
  }
};

namespace {

dds_entity_t waitset_for(dds_entity_t participant, dds_entity_t reader, const std::string& topic) {
  const dds_entity_t waitset = check(dds_create_waitset(participant), "dds_create_waitset(" + topic + ")");
  const dds_entity_t condition =
      check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition(" + topic + ")");
  check(dds_waitset_attach(waitset, condition, reader), "dds_waitset_attach(" + topic + ")");
  return waitset;
}

/// Takes one sample (a loan from the reader), waiting up to `timeout`; calls `use` on it.
template <typename Message, typename Use>
bool take_one(dds_entity_t reader, dds_entity_t waitset, std::chrono::nanoseconds timeout, Use&& use) {
  const dds_time_t deadline = dds_time() + timeout.count();
  for (;;) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t taken = dds_take(reader, samples, info, 1, 1);
    if (taken > 0) {
      const bool valid = info[0].valid_data;
      if (valid) use(*static_cast<const Message*>(samples[0]));
      dds_return_loan(reader, samples, taken);
      if (valid) return true;
      continue;  // a state change without data (writer gone): look again
    }
    const dds_time_t now = dds_time();
    if (now >= deadline) return false;
    dds_waitset_wait(waitset, nullptr, 0, deadline - now);
  }
}

}  // namespace

DdsSubscriber::DdsSubscriber(const DdsSettings& settings) : entities_(std::make_unique<Entities>()) {
  entities_->participant = create_participant(settings);
  const Topics topics(entities_->participant, settings);
  entities_->risk_reader = check(dds_create_reader(entities_->participant, topics.risk, topics.risk_qos.qos, nullptr),
                                 "dds_create_reader(" + settings.risk_topic + ")");
  entities_->health_reader =
      check(dds_create_reader(entities_->participant, topics.health, topics.health_qos.qos, nullptr),
            "dds_create_reader(" + settings.health_topic + ")");
  entities_->risk_waitset = waitset_for(entities_->participant, entities_->risk_reader, settings.risk_topic);
  entities_->health_waitset = waitset_for(entities_->participant, entities_->health_reader, settings.health_topic);
}

DdsSubscriber::~DdsSubscriber() = default;

std::optional<TickReport> DdsSubscriber::next_report(std::chrono::nanoseconds timeout) {
  std::optional<TickReport> report;
  take_one<lsre_msg_dds__SemanticRisk_>(
      entities_->risk_reader, entities_->risk_waitset, timeout,
      [&](const lsre_msg_dds__SemanticRisk_& message) { report = from_message(message); });
  return report;
}

std::optional<HealthReport> DdsSubscriber::next_health(std::chrono::nanoseconds timeout) {
  std::optional<HealthReport> report;
  take_one<lsre_msg_dds__Health_>(entities_->health_reader, entities_->health_waitset, timeout,
                                  [&](const lsre_msg_dds__Health_& message) { report = from_message(message); });
  return report;
}

DdsReaderStatus DdsSubscriber::risk_status() const {
  DdsReaderStatus status;
  dds_subscription_matched_status_t matched{};
  dds_get_subscription_matched_status(entities_->risk_reader, &matched);
  status.matched_writers = matched.current_count;
  dds_requested_deadline_missed_status_t deadline{};
  dds_get_requested_deadline_missed_status(entities_->risk_reader, &deadline);
  status.deadline_missed_total = deadline.total_count;
  dds_liveliness_changed_status_t liveliness{};
  dds_get_liveliness_changed_status(entities_->risk_reader, &liveliness);
  status.alive_writers = liveliness.alive_count;
  status.not_alive_writers = liveliness.not_alive_count;
  return status;
}

}  // namespace lsre::daemon
