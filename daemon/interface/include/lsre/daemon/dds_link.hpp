// DdsLink: lsred's side of DDS (Cyclone DDS C API): one participant, the risk
// and health topics with the QoS of docs/architecture.md section 7 (reliable, keep-last
// 1, transient-local, a deadline, liveliness manual by topic), a writer for
// each, and a reader for each for subscribers (tests, `lsre monitor`). It is
// the only code in lsre that includes Cyclone's headers.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "lsre/daemon/tick_report.hpp"

namespace lsre::daemon {

/// A DDS call that failed, named with its return code ("dds_create_topic(rt/lsre/health): ...").
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DdsSettings {
  std::uint32_t domain = 0;
  std::string risk_topic = "rt/lsre/semantic_risk";
  std::string health_topic = "rt/lsre/health";
  std::string cyclonedds_config;  ///< CYCLONEDDS_URI-style value; empty: the environment's or Cyclone's defaults
  std::int64_t risk_deadline_ns = 150'000'000;
  std::int64_t risk_lease_ns = 300'000'000;  ///< liveliness lease of the risk writer
  std::int64_t health_deadline_ns = 1'500'000'000;
  std::int64_t health_lease_ns = 3'000'000'000;
  /// Requests to the recorder (RecordRequest.idl); empty: lsred reads none.
  std::string record_request_topic;
};

/// What a subscriber has noticed about the writer (requested-side statuses).
struct DdsReaderStatus {
  std::uint32_t matched_writers = 0;
  std::uint32_t deadline_missed_total = 0;
  std::uint32_t alive_writers = 0;
  std::uint32_t not_alive_writers = 0;  ///< matched writers that lost their liveliness
};

class DdsPublisher {
 public:
  /// Creates the participant, topics and writers. Throws DdsError.
  explicit DdsPublisher(const DdsSettings& settings);
  ~DdsPublisher();
  DdsPublisher(const DdsPublisher&) = delete;
  DdsPublisher& operator=(const DdsPublisher&) = delete;

  /// Writes one sample (publisher thread). False when DDS refused it.
  bool publish(const TickReport& report) noexcept;
  bool publish(const HealthReport& report) noexcept;

  /// The oldest unread recording request and its reason, without waiting
  /// (the recorder's thread); false when there is none or no request topic.
  bool take_record_request(std::string& reason) noexcept;

 private:
  struct Entities;
  std::unique_ptr<Entities> entities_;
};

/// Sends recording requests to lsred (`lsre monitor --request-recording`, tests).
class DdsRecordRequester {
 public:
  /// Creates the participant, the topic `topic` and a writer. Throws DdsError.
  DdsRecordRequester(const DdsSettings& settings, const std::string& topic);
  ~DdsRecordRequester();
  DdsRecordRequester(const DdsRecordRequester&) = delete;
  DdsRecordRequester& operator=(const DdsRecordRequester&) = delete;

  /// Waits up to `timeout` for a reader (lsred) to match, then sends one
  /// request. False when no reader matched or DDS refused the write.
  bool request(const std::string& reason, std::chrono::nanoseconds timeout);

 private:
  struct Entities;
  std::unique_ptr<Entities> entities_;
};

class DdsSubscriber {
 public:
  explicit DdsSubscriber(const DdsSettings& settings);
  ~DdsSubscriber();
  DdsSubscriber(const DdsSubscriber&) = delete;
  DdsSubscriber& operator=(const DdsSubscriber&) = delete;

  /// The next risk report, waiting at most `timeout`.
  std::optional<TickReport> next_report(std::chrono::nanoseconds timeout);
  /// The next health report, waiting at most `timeout`.
  std::optional<HealthReport> next_health(std::chrono::nanoseconds timeout);
  /// Statuses of the risk reader.
  [[nodiscard]] DdsReaderStatus risk_status() const;

 private:
  struct Entities;
  std::unique_ptr<Entities> entities_;
};

}  // namespace lsre::daemon
