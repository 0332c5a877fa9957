// standsim: the simulated stand and accelerometer blocks, served over the real
// wire protocols (docs/protocols.md, docs/simulator.md).
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "standcal/config/section.hpp"
#include "standcal/sim/simulator.hpp"

namespace {
void Usage(std::FILE* out) {
  std::fprintf(out,
               "usage: standsim [--config FILE] [--truth-out FILE] [--seed N] [--time-scale X]\n"
               "                [--port N] [--die-with-parent] [--verbose]\n"
               "Serves a simulated two-axis stand (Modbus TCP/RTU) and its accelerometer blocks\n"
               "(a framed serial stream on a pty each). Prints one endpoint a line before serving:\n"
               "  modbus-tcp 127.0.0.1:PORT | modbus-rtu /dev/pts/N\n"
               "  block-serial-I /dev/pts/J   (with several blocks: block I >= 1 of blocks:)\n"
               "  block-serial /dev/pts/M     (the first block; always the last line)\n"
               "Without --config a built-in default is served (docs/simulator.md).\n");
}
}  // namespace

int main(int argc, char** argv) {
  using namespace standcal;
  std::string config_file, truth_out;
  std::optional<uint64_t> seed;
  std::optional<double> time_scale;
  std::optional<int> port;
  bool die_with_parent = false, verbose = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "standsim: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    try {
      if (a == "--config")
        config_file = value("--config");
      else if (a == "--truth-out")
        truth_out = value("--truth-out");
      else if (a == "--seed")
        seed = std::stoull(value("--seed"));
      else if (a == "--time-scale")
        time_scale = std::stod(value("--time-scale"));
      else if (a == "--port")
        port = std::stoi(value("--port"));
      else if (a == "--die-with-parent")
        die_with_parent = true;
      else if (a == "--verbose" || a == "-v")
        verbose = true;
      else if (a == "--help" || a == "-h") {
        Usage(stdout);
        return 0;
      } else {
        std::fprintf(stderr, "standsim: unknown argument '%s'\n", a.c_str());
        Usage(stderr);
        return 2;
      }
    } catch (const std::exception&) {
      std::fprintf(stderr, "standsim: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  if (die_with_parent) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() == 1) return 0;  // the parent is already gone
  }
  // Log to stderr; stdout carries only the endpoint lines.
  spdlog::set_default_logger(spdlog::stderr_color_mt("standsim"));
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::warn);

  sim::SimOptions options;
  try {
    if (!config_file.empty()) options = sim::LoadSimOptionsFile(config_file);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "standsim: %s\n", e.what());
    return 2;
  }
  if (seed) options.seed = *seed;
  if (time_scale) options.time_scale = *time_scale;
  if (port) options.modbus.port = *port;
  if (Status s = options.Validate(); !s) {
    std::fprintf(stderr, "standsim: invalid options: %s\n", s.error().message.c_str());
    return 2;
  }

  // Signals go to sigwait() below; block them before any thread starts.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  signal(SIGPIPE, SIG_IGN);

  sim::Simulator simulator(options);
  if (!truth_out.empty()) {
    std::ofstream out(truth_out);
    out << sim::TruthFileYaml(options);
    if (!out) {
      std::fprintf(stderr, "standsim: cannot write %s\n", truth_out.c_str());
      return 1;
    }
  }
  if (auto started = simulator.Start(); !started.ok()) {
    std::fprintf(stderr, "standsim: %s\n", started.error().message.c_str());
    return 1;
  }
  for (const auto& line : simulator.endpoints().Lines()) std::printf("%s\n", line.c_str());
  std::fflush(stdout);

  int sig = 0;
  sigwait(&set, &sig);
  simulator.Stop();
  const auto s = simulator.Snapshot();
  spdlog::info("standsim: stopped on signal {} after {:.3f} s sim time, {} requests, {} frames, {} block bytes lost",
               sig, s.sim_time_s, s.server.requests, s.block.frames_sent, s.server.block_bytes_lost);
  return 0;
}
