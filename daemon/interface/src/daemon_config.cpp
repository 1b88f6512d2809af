// Loading lsred.toml (see daemon_config.hpp).
#include "lsre/daemon/daemon_config.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "lsre/config/config_error.hpp"
#include "lsre/config/toml_config_file.hpp"
#include "lsre/config/toml_table_reader.hpp"
#include "lsre/models/model_metadata.hpp"

namespace lsre::daemon {

using config::ConfigError;
using config::TomlTableReader;

namespace {

constexpr std::int64_t kMillisecond = 1'000'000;
const std::vector<std::string> kViews = {"front", "left", "right", "rear"};
const char* const kReplayPrefix = "replay:";

std::int64_t milliseconds(TomlTableReader& table, const std::string& key, std::int64_t minimum, std::int64_t maximum,
                          std::int64_t fallback_ns) {
  return table.integer(key, minimum, maximum, fallback_ns / kMillisecond) * kMillisecond;
}

void read_model(TomlTableReader table, DaemonConfig::Model& model) {
  model.path = table.required_string("path");
  model.sha256 = table.string("sha256", "");
  const bool hex = std::all_of(model.sha256.begin(), model.sha256.end(),
                               [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; });
  if (!model.sha256.empty() && (model.sha256.size() != 64 || !hex)) {
    throw ConfigError(table.where("sha256") + ": expected 64 hex digits (sha256sum's output), got \"" + model.sha256 +
                      "\"");
  }
  std::transform(model.sha256.begin(), model.sha256.end(), model.sha256.begin(),
                 [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); });
  model.engine = table.choice("engine", {"auto", "cpu", "cuda"}, model.engine);
  table.finish();
}

void read_cameras(TomlTableReader table, DaemonConfig& config) {
  hal::CameraHealthLimits& limits = config.camera_health;
  limits.stale_after_ns = milliseconds(table, "stale_after_ms", 1, 10'000, limits.stale_after_ns);
  limits.frozen_after_frames =
      static_cast<int>(table.integer("frozen_after_frames", 2, 1000, limits.frozen_after_frames));
  limits.black_below = static_cast<float>(table.number("black_below", 0.0, 255.0, limits.black_below));
  limits.saturated_above = static_cast<float>(table.number("saturated_above", 0.0, 255.0, limits.saturated_above));
  const std::vector<std::string> limit_keys = {"stale_after_ms", "frozen_after_frames", "black_below",
                                               "saturated_above"};
  for (const std::string& view : table.keys()) {
    if (std::find(limit_keys.begin(), limit_keys.end(), view) != limit_keys.end()) continue;
    if (std::find(kViews.begin(), kViews.end(), view) == kViews.end()) {
      throw ConfigError(table.where(view) + ": unknown key (expected a view: front, left, right, rear; or " +
                        "stale_after_ms, frozen_after_frames, black_below, saturated_above)");
    }
    TomlTableReader camera = table.table(view);
    CameraConfig entry;
    entry.view = view;
    entry.source = camera.required_string("source");
    entry.width = static_cast<int>(camera.integer("width", 1, 8192, 0));
    entry.height = static_cast<int>(camera.integer("height", 1, 8192, 0));
    if (entry.width == 0 || entry.height == 0) {
      throw ConfigError(camera.where(entry.width == 0 ? "width" : "height") + ": is required (an integer in 1..8192)");
    }
    entry.frames_per_second = camera.number("fps", 0.1, 1000.0, entry.frames_per_second);
    entry.horizontal_fov_deg = camera.number("horizontal_fov_deg", 1.0, 179.0, 0.0);
    camera.finish();
    config.cameras.push_back(entry);
  }
  table.finish();
}

/// The hal's refusal of a mapping as a config error at `key` of `table`.
template <typename Parse>
auto naming_key(const TomlTableReader& table, const std::string& key, Parse parse) {
  try {
    return parse();
  } catch (const hal::DbcError& error) {
    throw ConfigError(table.where(key) + ": " + error.what());
  }
}

/// `quantity = "Message.Signal"`, or a table: signal, and optionally unit,
/// scale, sign and negative_when (hal::EgoSignalMapping).
hal::EgoSignalMapping read_ego_entry(TomlTableReader& ego, const std::string& quantity) {
  if (!ego.is_table(quantity)) {
    const std::string signal = ego.required_string(quantity);
    return naming_key(ego, quantity, [&] { return hal::parse_ego_signal(quantity, signal); });
  }
  TomlTableReader entry = ego.table(quantity);
  const std::string signal = entry.required_string("signal");
  hal::EgoSignalMapping mapping = naming_key(entry, "signal", [&] { return hal::parse_ego_signal(quantity, signal); });
  mapping.unit = entry.string("unit", "");
  mapping.scale = entry.optional_number("scale", -1000.0, 1000.0);
  if (mapping.scale.has_value() && *mapping.scale == 0.0) throw ConfigError(entry.where("scale") + ": must not be 0");
  if (entry.has("sign")) {
    const std::string sign = entry.required_string("sign");
    mapping.sign_signal = naming_key(entry, "sign", [&] { return hal::parse_sign_signal(mapping, sign); });
  } else if (entry.has("negative_when")) {
    throw ConfigError(entry.where("negative_when") + ": needs a sign signal (sign = \"Message.Signal\")");
  }
  mapping.negative_when = entry.number("negative_when", -1e9, 1e9, mapping.negative_when);
  entry.finish();
  return mapping;
}

void read_can(TomlTableReader table, DaemonConfig::Can& can) {
  can.interface = table.string("interface", can.interface);
  if (can.interface.empty()) throw ConfigError(table.where("interface") + ": must not be empty");
  can.dbc = table.required_string("dbc");
  can.timeout_ns = milliseconds(table, "timeout_ms", 1, 10'000, can.timeout_ns);
  TomlTableReader ego = table.table("ego");
  for (const std::string& quantity : ego.keys()) can.ego.push_back(read_ego_entry(ego, quantity));
  if (ego.keys().empty()) can.ego = hal::default_ego_mapping();  // config/ego.dbc's signals
  ego.finish();
  table.finish();
}

void read_can_output(TomlTableReader table, DaemonConfig::CanOutput& output) {
  output.enabled = table.boolean("enabled", output.enabled);
  output.interface = table.string("interface", output.interface);
  output.id = static_cast<std::uint32_t>(table.integer("id", 0, 0x1FFFFFFF, output.id));
  output.data_id = static_cast<std::uint16_t>(table.integer("data_id", 0, 0xFFFF, output.data_id));
  output.send_timeout_ns = table.integer("send_timeout_us", 0, 50'000, output.send_timeout_ns / 1000) * 1000;
  table.finish();
}

void read_tick(TomlTableReader table, DaemonConfig::Tick& tick) {
  tick.period_ns = milliseconds(table, "period_ms", 10, 10'000, tick.period_ns);
  tick.budget_ns = milliseconds(table, "budget_ms", 1, 10'000, tick.budget_ns);
  if (tick.budget_ns > tick.period_ns) {
    throw ConfigError(table.where("budget_ms") + ": must not exceed tick.period_ms (" +
                      std::to_string(tick.period_ns / kMillisecond) + ")");
  }
  table.finish();
}

void read_realtime(TomlTableReader table, DaemonConfig::Realtime& realtime) {
  realtime.require = table.boolean("require", realtime.require);
  realtime.lock_memory = table.boolean("lock_memory", realtime.lock_memory);
  realtime.tick_priority = static_cast<int>(table.integer("tick_priority", 0, 99, realtime.tick_priority));
  realtime.tick_cpu = static_cast<int>(table.integer("tick_cpu", -1, 1023, realtime.tick_cpu));
  realtime.heap_reserve_bytes =
      static_cast<std::size_t>(
          table.integer("heap_reserve_mb", 0, 16384, static_cast<std::int64_t>(realtime.heap_reserve_bytes >> 20)))
      << 20;
  table.finish();
}

void read_hysteresis(TomlTableReader table, DaemonConfig::Hysteresis& hysteresis) {
  const auto threshold = [&](const char* key, std::optional<float>& out) {
    if (auto value = table.optional_number(key, -100.0, 100.0)) out = static_cast<float>(*value);
  };
  threshold("state_theta_low", hysteresis.state_theta_low);
  threshold("state_theta_high", hysteresis.state_theta_high);
  threshold("warning_theta_low", hysteresis.warning_theta_low);
  threshold("warning_theta_high", hysteresis.warning_theta_high);
  if (hysteresis.state_theta_low && hysteresis.state_theta_high &&
      *hysteresis.state_theta_low >= *hysteresis.state_theta_high) {
    throw ConfigError(table.where("state_theta_low") + ": must be below hysteresis.state_theta_high");
  }
  if (hysteresis.warning_theta_low && hysteresis.warning_theta_high &&
      *hysteresis.warning_theta_low >= *hysteresis.warning_theta_high) {
    throw ConfigError(table.where("warning_theta_low") + ": must be below hysteresis.warning_theta_high");
  }
  if (table.has("state_window")) {
    hysteresis.state_window = static_cast<int>(table.integer("state_window", 1, models::kMaxStateWindow, 1));
  }
  table.finish();
}

void read_dds(TomlTableReader table, DaemonConfig::Dds& dds) {
  dds.domain = static_cast<std::uint32_t>(table.integer("domain", 0, 232, dds.domain));  // DDSI's domain id range
  dds.risk_topic = table.string("risk_topic", dds.risk_topic);
  dds.health_topic = table.string("health_topic", dds.health_topic);
  for (const char* key : {"risk_topic", "health_topic"}) {
    const std::string& topic = std::string(key) == "risk_topic" ? dds.risk_topic : dds.health_topic;
    if (topic.empty() || topic.find_first_of(" \t#") != std::string::npos) {
      throw ConfigError(table.where(key) + ": not a topic name");
    }
  }
  dds.cyclonedds_config = table.string("cyclonedds_config", dds.cyclonedds_config);
  table.finish();
}

void read_watchdog(TomlTableReader table, DaemonConfig::Watchdog& watchdog, std::int64_t period_ns) {
  watchdog.stall_after_ns = milliseconds(table, "stall_after_ms", 1, 60'000, watchdog.stall_after_ns);
  if (watchdog.stall_after_ns <= period_ns) {
    throw ConfigError(table.where("stall_after_ms") + ": must exceed tick.period_ms, or every tick would stall");
  }
  watchdog.systemd = table.boolean("systemd", watchdog.systemd);
  table.finish();
}

void read_recorder(TomlTableReader table, DaemonConfig::Recorder& recorder) {
  recorder.enabled = table.boolean("enabled", recorder.enabled);
  recorder.spool = table.string("spool", recorder.spool);
  if (recorder.spool.empty()) throw ConfigError(table.where("spool") + ": must not be empty");
  const double mebibytes = table.number("spool_limit_mb", 0.01, 16.0 * 1024 * 1024,
                                        static_cast<double>(recorder.spool_limit_bytes) / (1 << 20));
  recorder.spool_limit_bytes = static_cast<std::uint64_t>(mebibytes * (1 << 20));
  recorder.before_s = table.number("before_s", 0.0, 120.0, recorder.before_s);
  recorder.after_s = table.number("after_s", 0.0, 120.0, recorder.after_s);
  recorder.on_unsafe = table.boolean("on_unsafe", recorder.on_unsafe);
  recorder.on_fault = table.boolean("on_fault", recorder.on_fault);
  recorder.caution_s = table.number("caution_s", 0.0, 3600.0, recorder.caution_s);
  recorder.disagreement_s = table.number("disagreement_s", 0.0, 3600.0, recorder.disagreement_s);
  recorder.near_zero_margin = table.number("near_zero_margin", 0.0, 100.0, recorder.near_zero_margin);
  recorder.near_zero_s = table.number("near_zero_s", 0.0, 3600.0, recorder.near_zero_s);
  recorder.request_topic = table.string("request_topic", recorder.request_topic);
  if (recorder.request_topic.empty() || recorder.request_topic.find_first_of(" \t#") != std::string::npos) {
    throw ConfigError(table.where("request_topic") + ": not a topic name");
  }
  table.finish();
}

/// Relative paths in the config are relative to the config file's folder.
void resolve(std::string& path, const std::filesystem::path& base) {
  const bool replay = path.rfind(kReplayPrefix, 0) == 0;
  std::string file = replay ? path.substr(std::string(kReplayPrefix).size()) : path;
  if (file.empty() || std::filesystem::path(file).is_absolute()) return;
  if (!replay && (file.find('!') != std::string::npos || file.find("://") != std::string::npos)) return;
  if (!replay &&
      std::all_of(file.begin(), file.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
    return;  // a V4L2 device index
  }
  path = (replay ? kReplayPrefix : "") + (base / file).lexically_normal().string();
}

}  // namespace

DaemonConfig parse_daemon_config(std::string_view text, const std::string& file) {
  const toml::table root = config::parse_toml_config(text, file);
  DaemonConfig config;
  config.file = file;
  TomlTableReader reader(root, "", file);
  read_model(reader.table("model"), config.model);
  read_cameras(reader.table("cameras"), config);
  read_can(reader.table("can"), config.can);
  read_can_output(reader.table("can_output"), config.can_output);
  read_tick(reader.table("tick"), config.tick);
  read_realtime(reader.table("realtime"), config.realtime);
  read_hysteresis(reader.table("hysteresis"), config.hysteresis);
  read_dds(reader.table("dds"), config.dds);
  read_watchdog(reader.table("watchdog"), config.watchdog, config.tick.period_ns);
  read_recorder(reader.table("recorder"), config.recorder);
  TomlTableReader logging = reader.table("logging");
  config.logging.level = logging.choice("level", {"debug", "info", "warning", "error"}, config.logging.level);
  logging.finish();
  reader.finish();
  if (config.cameras.empty()) throw ConfigError(file + ": cameras: no camera configured (front, left, right, rear)");
  return config;
}

DaemonConfig load_daemon_config(const std::string& path) {
  DaemonConfig config = parse_daemon_config(config::read_config_file(path), path);
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  resolve(config.model.path, base);
  resolve(config.can.dbc, base);
  if (config.can.interface.rfind(kReplayPrefix, 0) == 0) resolve(config.can.interface, base);
  for (CameraConfig& camera : config.cameras) resolve(camera.source, base);
  resolve(config.recorder.spool, base);
  // A plain file name (not inline XML, not a URL) is a file next to the config.
  std::string& dds = config.dds.cyclonedds_config;
  if (!dds.empty() && dds.front() != '<' && dds.find("://") == std::string::npos) {
    resolve(dds, base);
    dds = "file://" + std::filesystem::absolute(dds).lexically_normal().string();
  }
  return config;
}

}  // namespace lsre::daemon
