// A Cyclone DDS subscriber built from the ROS 2 interface package alone: its
// types come from rosidl's translation of daemon/ros2/lsre/msg/*.msg (through
// ros_interfaces.py and idlc), not from daemon/idl. It stands for a ROS 2
// node: if lsred's types differed in name, member or layout, Cyclone would
// not match it with lsred's writer, or it would decode wrong values.
//
// Usage: ros_typed_subscriber DOMAIN CYCLONEDDS_CONFIG_URI REPORTS_CSV HEALTH_TXT
// Writes every risk report it receives as lsred --output writes them, and the
// last health sample's fields, then exits once no report came for 3 s (after
// the first) or after 60 s.
#include <dds/dds.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "lsre/msg/Health.h"
#include "lsre/msg/SemanticRisk.h"

namespace {

dds_entity_t checked(dds_entity_t entity, const char* what) {
  if (entity < 0) {
    std::fprintf(stderr, "ros_typed_subscriber: %s: %s\n", what, dds_strretcode(entity));
    std::exit(1);
  }
  return entity;
}

// The QoS the project documents for a subscriber; the history is deeper than
// the writer's so that a sample is not replaced before it is read.
dds_qos_t* reader_qos(dds_duration_t deadline) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 64);
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_deadline(qos, deadline);
  dds_qset_liveliness(qos, DDS_LIVELINESS_MANUAL_BY_TOPIC, DDS_SECS(3));
  return qos;
}

dds_entity_t reader_of(dds_entity_t participant, const dds_topic_descriptor_t* type, const char* topic_name,
                       dds_duration_t deadline) {
  const dds_entity_t topic = checked(dds_create_topic(participant, type, topic_name, nullptr, nullptr), topic_name);
  dds_qos_t* qos = reader_qos(deadline);
  const dds_entity_t reader = checked(dds_create_reader(participant, topic, qos, nullptr), topic_name);
  dds_delete_qos(qos);
  return reader;
}

void write_report(std::FILE* file, const lsre_msg_dds__SemanticRisk_& report) {
  std::fprintf(file, "%llu,%d,%d,%.9g,%.9g,%.9g,%u,%u,%d\n", static_cast<unsigned long long>(report.tick),
               static_cast<int>(report.state), report.early_warning ? 1 : 0, static_cast<double>(report.margin),
               static_cast<double>(report.value), static_cast<double>(report.risk), report.fault_flags,
               static_cast<unsigned>(report.rollout_steps), report.rollout_cut_short ? 1 : 0);
}

void write_health(const char* path, const lsre_msg_dds__Health_& health) {
  std::FILE* file = std::fopen(path, "w");
  if (file == nullptr) {
    std::fprintf(stderr, "ros_typed_subscriber: cannot write %s\n", path);
    std::exit(1);
  }
  std::fprintf(file, "ticks %llu\nmodel_id %s\nengine %s\nego_age_ms %.9g\nstamp_sec %d\n",
               static_cast<unsigned long long>(health.ticks), health.model_id, health.engine,
               static_cast<double>(health.ego_age_ms), health.stamp.sec);
  std::fclose(file);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: ros_typed_subscriber DOMAIN CYCLONEDDS_CONFIG_URI REPORTS_CSV HEALTH_TXT\n");
    return 2;
  }
  setenv("CYCLONEDDS_URI", argv[2], 1);
  const auto domain = static_cast<dds_domainid_t>(std::strtoul(argv[1], nullptr, 10));
  const dds_entity_t participant = checked(dds_create_participant(domain, nullptr, nullptr), "participant");
  const dds_entity_t risk_reader =
      reader_of(participant, &lsre_msg_dds__SemanticRisk__desc, "rt/lsre/semantic_risk", DDS_MSECS(150));
  const dds_entity_t health_reader =
      reader_of(participant, &lsre_msg_dds__Health__desc, "rt/lsre/health", DDS_MSECS(1500));

  std::FILE* reports = std::fopen(argv[3], "w");
  if (reports == nullptr) {
    std::fprintf(stderr, "ros_typed_subscriber: cannot write %s\n", argv[3]);
    return 1;
  }
  std::fputs("tick,state,early_warning,margin,value,risk,faults,rollout_steps,rollout_cut_short\n", reports);
  std::fflush(reports);

  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  Clock::time_point last_report{};
  bool any_report = false;
  bool any_health = false;
  void* samples[1] = {nullptr};
  dds_sample_info_t info;
  while (Clock::now() - start < std::chrono::seconds(60)) {
    bool got = false;
    // A null buffer asks Cyclone to lend its own; every loan goes back.
    while (dds_take(risk_reader, samples, &info, 1, 1) > 0) {
      if (info.valid_data) {
        write_report(reports, *static_cast<lsre_msg_dds__SemanticRisk_*>(samples[0]));
        got = any_report = true;
        last_report = Clock::now();
      }
      dds_return_loan(risk_reader, samples, 1);
    }
    while (dds_take(health_reader, samples, &info, 1, 1) > 0) {
      if (info.valid_data) {
        write_health(argv[4], *static_cast<lsre_msg_dds__Health_*>(samples[0]));
        any_health = true;
      }
      dds_return_loan(health_reader, samples, 1);
    }
    if (any_report && !got && Clock::now() - last_report > std::chrono::seconds(3)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::fclose(reports);
  dds_delete(participant);
  std::fprintf(stderr, "ros_typed_subscriber: %s reports, %s health\n", any_report ? "received" : "no",
               any_health ? "received" : "no");
  return any_report ? 0 : 1;
}
