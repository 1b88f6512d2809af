// scripted-vlm-server: ScriptedVlmServer as a process, for the end-to-end
// test of `lsre label --config` (check-vlm-labelling.sh). It answers "unsafe,
// school_bus" from 1.0 s into a clip and "safe" before, after `--delay`
// seconds, and keeps a JSON file of what it saw (requests, the most in flight
// at once, schema violations) up to date until SIGTERM.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <fstream>

#include "scripted_vlm_server.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;

void on_signal(int) { g_stop = 1; }

double time_in_drive(const std::string& text) {
  const std::string marker = "Time in the drive: ";
  const auto at = text.find(marker);
  return at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + marker.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("A scripted OpenAI-compatible endpoint on 127.0.0.1 for tests");
  std::string model = "scripted-vl-1", key, port_file, report_file;
  int image_size = 48;
  double delay_s = 0.0;
  app.add_option("--model", model);
  app.add_option("--key", key, "The bearer key every request must carry");
  app.add_option("--image-size", image_size);
  app.add_option("--delay", delay_s, "Seconds before each answer");
  app.add_option("--port-file", port_file)->required();
  app.add_option("--report", report_file)->required();
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  lsre::test::ScriptedVlmServer server(model, key, image_size);
  server.respond_with([delay_s](const lsre::test::SeenRequest& request) {
    lsre::test::ScriptedReply reply = time_in_drive(request.text) >= 1.0
                                          ? lsre::test::ScriptedReply::answer(true, 0.9, "school_bus")
                                          : lsre::test::ScriptedReply::safe();
    reply.delay_s = delay_s;
    return reply;
  });
  {
    std::ofstream port(port_file + ".partial");
    port << server.port() << "\n";
  }
  std::rename((port_file + ".partial").c_str(), port_file.c_str());
  while (g_stop == 0) {
    const nlohmann::json report = {{"requests", server.requests().size()},
                                   {"most_in_flight", server.most_in_flight()},
                                   {"violations", server.violations()}};
    {
      std::ofstream file(report_file + ".partial");
      file << report.dump() << "\n";
    }
    std::rename((report_file + ".partial").c_str(), report_file.c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}
