// bench_block_stream [--rates 1000,2000,4000] [--dwell-s 8] [--delays-ms 0,250,500,1000] [--repeat N]
//                    [--ber-ppb 1000] [--no-before] [--seed N]
//
// A reader per device (docs/protocols.md §3) against a slow turntable: for
// each block rate, standsim serves 40-byte frames over a pty at that rate in
// real time (time_scale 1) and its Modbus turntable on loopback TCP. The
// daemon's own acquisition (daemon/run/src/acquire.cpp: samples and encoder
// reads, on the thread that waits for the turntable) and dwell checks
// (CheckDwell) run dwells of --dwell-s while every turntable reply is delayed
// by each of --delays-ms in turn (knob 100, response_delay_ms). Reported per
// rate and line: samples lost in the dwells, dwells failed (the run loop would
// measure them again), host CPU per 1,000 samples (getrusage of this process:
// the reader thread, the acquisition, the Modbus client), against the
// baseline of the same run — the reader alone, draining the same stream with
// no turntable traffic. Then the same on a line with a bit error rate of
// --ber-ppb × 1e-9 (knob 124): dwells failed for isolated bad frames. And,
// unless --no-before, the same dwells read the way they were before the
// reader (the block polled on the acquisition's thread), for comparison.
// Not a timed test: it prints counts and ratios.
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "acquire.hpp"
#include "run_session.hpp"
#include "standcal/checks/dwell_checks.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/settings/daemon_config.hpp"
#include "standcal/sim/standsim_process.hpp"

using namespace standcal;
namespace fs = std::filesystem;

namespace {

// The benchmark's frame: 40 bytes — sync, counter, three int32 channels,
// temperature, status, 14 bytes of other data (a gyro block's rates, say),
// CRC-32.
const char* kFormat40 = R"(kind: block-stream
name: bench-40
encoding: binary
sync: [0xC3, 0x3C]
size: 40
fields:
  counter: {at: 2, type: uint32}
  a1: {at: 6, type: int32}
  a2: {at: 10, type: int32}
  a3: {at: 14, type: int32}
  temperature: {at: 18, type: int16, scale: 0.01}
  status: {at: 20, type: uint16}
checksum: {type: crc, preset: CRC-32, at: 36, from: 2, to: 36}
)";

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::vector<double> Numbers(const std::string& list) {
  std::vector<double> v;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) v.push_back(std::stod(item));
  return v;
}

struct Options {
  std::vector<double> rates{1000, 2000, 4000};
  double dwell_s = 8;
  std::vector<double> delays_ms{0, 250, 500, 1000};
  int repeat = 1;
  int ber_ppb = 1000;
  bool before = true;
  int seed = 11;
};

// One line of the table.
struct Row {
  Row(double r, std::string l, std::string how) : rate(r), line(std::move(l)), reader(std::move(how)) {}
  double rate = 0;
  std::string line, reader;
  int dwells = 0, failed = 0, failed_bad_frames = 0;
  uint64_t samples = 0, lost_in_dwells = 0, bad_frames = 0, overflowed = 0, missing = 0;
  double cpu_s = 0;
  double CpuPer1000() const { return samples ? 1000.0 * 1e3 * cpu_s / double(samples) : 0; }  // ms
  std::vector<std::string> reasons;
};

std::string ConfigYaml(const Options& o, double rate, const sim::Endpoints& e, const fs::path& format) {
  std::ostringstream c;
  c << "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\n"
    << "sigma: 2.0e-5\n"
    << "run: {dwell_s: " << o.dwell_s << ", angle_read_interval_s: 0.1, g_model: 9.81}\n"
    << "turntable: {tcp: {host: " << e.host << ", port: " << e.tcp_port << "}, response_timeout_s: 2.0}\n"
    << "block:\n  serial: {device: " << e.block_path << ", transport: termios, baud: 2000000}\n"
    << "  format: " << format.string() << "\n  sample_rate_hz: " << rate << "\n  scale: 1.0e-6\n"
    << "checks: {accel_spread_max: 3.0e-3, accel_trend_max: 2.0e-5, accel_mean_stability_max: 3.0e-4, "
       "min_samples: 200}\n"
    << "hardware: {backend: real}\n";
  return c.str();
}

// Dwells through the daemon's Acquire and CheckDwell, every turntable reply
// delayed by each of the delays in turn.
void Dwells(const Options& o, run::RunSession& s, drivers::ModbusTurntable& control, Row& row) {
  const drivers::StreamStats before = s.block().Stats();
  for (int r = 0; r < o.repeat; ++r)
    for (double delay : o.delays_ms) {
      if (Status st = control.WriteRegister(100, uint16_t(delay)); !st.ok())
        std::fprintf(stderr, "knob 100: %s\n", st.error().message.c_str());
      const double cpu0 = CpuSeconds();
      auto acquired = run::Acquire(s, StandSeconds(o.dwell_s), true);
      row.cpu_s += CpuSeconds() - cpu0;
      ++row.dwells;
      if (!acquired.ok()) {
        ++row.failed;
        row.reasons.push_back("acquisition: " + acquired.error().message);
        continue;
      }
      const checks::DwellTiming& t = acquired->timing;
      row.samples += t.counters.size();
      row.lost_in_dwells += t.slots - t.counters.size();
      auto checked =
          checks::CheckDwell(acquired->series, t, s.config.checks, s.config.run.angle_read_interval_s, o.dwell_s);
      if (!checked.ok() || !checked->passed) {
        ++row.failed;
        const std::string why = checked.ok() ? checked->failures.front() : checked.error().message;
        if (why.find("bad checksum") != std::string::npos) ++row.failed_bad_frames;
        char head[64];
        std::snprintf(head, sizeof head, "delay %.0f ms: ", delay);
        row.reasons.push_back(head + why);
      }
    }
  (void)control.WriteRegister(100, 0);
  const drivers::StreamStats after = s.block().Stats();
  row.bad_frames = after.frames_bad_crc - before.frames_bad_crc;
  row.overflowed = after.samples_overflowed - before.samples_overflowed;
  row.missing = after.samples_missing - before.samples_missing;
}

// The reader alone for `seconds`: the same stream, polled as the acquisition
// polls it, with no turntable traffic.
void ReaderAlone(drivers::AccelerometerBlock& block, double seconds, Row& row) {
  block.Flush();
  std::vector<drivers::BlockSample> batch;
  const drivers::StreamStats before = block.Stats();
  const double cpu0 = CpuSeconds();
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    batch.clear();
    if (Status st = block.Poll(batch, std::chrono::milliseconds(5)); !st.ok()) {
      row.reasons.push_back(st.error().message);
      break;
    }
    row.samples += batch.size();
  }
  row.cpu_s = CpuSeconds() - cpu0;
  const drivers::StreamStats after = block.Stats();
  row.bad_frames = after.frames_bad_crc - before.frames_bad_crc;
  row.overflowed = after.samples_overflowed - before.samples_overflowed;
  row.missing = after.samples_missing - before.samples_missing;
}

// One standsim at `rate`, `ber_ppb` on its block's line: the rows for it.
std::vector<Row> RunRate(const Options& o, double rate, int ber_ppb, const fs::path& dir) {
  std::vector<Row> rows;
  const fs::path format = dir / "bench-40.yaml";
  std::ofstream(format) << kFormat40;
  const fs::path sim_config = dir / "standsim.yaml";
  std::ofstream(sim_config) << "time_scale: 1\nseed: " << o.seed << "\nmodbus: {transport: tcp, port: 0}\n"
                            << "block:\n  sample_rate_hz: " << rate << "\n  format: " << format.string()
                            << "\n  scale: 1.0e-6\n  warmup: {amplitude: 0}\n  drift: 0\n"
                            << "faults: {bit_error_ppb: " << ber_ppb << "}\n";
  sim::StandsimProcess standsim;
  if (Status st = standsim.Start(STANDSIM_BINARY, {"--config", sim_config.string()}, 20); !st.ok()) {
    std::fprintf(stderr, "standsim: %s\n", st.error().message.c_str());
    return rows;
  }
  const sim::Endpoints& e = standsim.endpoints();
  const settings::DaemonConfig config =
      settings::ParseDaemonConfig(ConfigYaml(o, rate, e, format), (dir / "bench.yaml").string());
  const std::string line = ber_ppb ? "BER " + std::to_string(ber_ppb) + "e-9" : "clean";
  run::RunContext context;
  context.data_dir = dir.string();
  context.foreground = false;
  context.control_socket = false;
  run::RunSession s(config, context);
  s.hardware.clock = std::make_shared<SteadyWallClock>();
  s.hardware.time = TimeBase(1);
  s.hardware.turntable = drivers::MakeTurntable(config.turntable);
  s.hardware.block = drivers::MakeBlock(config.block);
  drivers::TurntableOptions control_options = config.turntable;
  drivers::ModbusTurntable control(control_options);
  if (Status st = s.hardware.block->Open(); !st.ok()) {
    std::fprintf(stderr, "block: %s\n", st.error().message.c_str());
    return rows;
  }
  if (Status st = s.turntable().Connect();
      !st.ok() || !(st = s.turntable().Enable()).ok() || !(st = control.Connect()).ok()) {
    std::fprintf(stderr, "turntable: %s\n", st.error().message.c_str());
    return rows;
  }
  std::fprintf(stderr, "%.0f Hz, %s: block %s\n", rate, line.c_str(), s.block().Describe().c_str());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the stream under way
  Row alone{rate, line, "reader, no turntable traffic"};
  ReaderAlone(s.block(), o.dwell_s, alone);
  rows.push_back(alone);
  Row with{rate, line, "reader + slow turntable"};
  Dwells(o, s, control, with);
  rows.push_back(with);
  if (o.before && ber_ppb == 0) {
    // Before the reader: the block read on the acquisition's thread.
    s.hardware.block->Close();
    s.hardware.block =
        drivers::MakeBlock(config.block, drivers::MakeTransport(drivers::TransportKind::kTermios, config.block.serial));
    if (Status st = s.hardware.block->Open(); st.ok()) {
      Row sync{rate, line, "no reader (before) + slow"};
      Dwells(o, s, control, sync);
      rows.push_back(sync);
    }
  }
  s.hardware.block->Close();
  s.hardware = run::Hardware{};
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string("0"); };
    if (a == "--rates")
      o.rates = Numbers(next());
    else if (a == "--dwell-s")
      o.dwell_s = std::stod(next());
    else if (a == "--delays-ms")
      o.delays_ms = Numbers(next());
    else if (a == "--repeat")
      o.repeat = std::max(1, std::stoi(next()));
    else if (a == "--ber-ppb")
      o.ber_ppb = std::stoi(next());
    else if (a == "--no-before")
      o.before = false;
    else if (a == "--seed")
      o.seed = std::stoi(next());
    else {
      std::fprintf(stderr,
                   "usage: bench_block_stream [--rates 1000,2000,4000] [--dwell-s 8] [--delays-ms 0,250,500,1000] "
                   "[--repeat N] [--ber-ppb 1000] [--no-before] [--seed N]\n");
      return 2;
    }
  }
  spdlog::set_level(spdlog::level::err);  // the acquisition's warnings (slow encoder reads) are expected here
  char tmpl[] = "/tmp/standcal-bench-stream-XXXXXX";
  const fs::path dir = ::mkdtemp(tmpl);
  std::printf(
      "bench_block_stream: 40-byte frames over a pty, standsim in real time; dwells of %g s through the "
      "daemon's Acquire + CheckDwell, turntable replies delayed by",
      o.dwell_s);
  for (double d : o.delays_ms) std::printf(" %g", d);
  std::printf(" ms (x%d); %u hardware threads\n\n", o.repeat, std::thread::hardware_concurrency());
  std::vector<Row> all;
  for (double rate : o.rates)
    for (int ber : {0, o.ber_ppb}) {
      if (ber == 0 || o.ber_ppb > 0) {
        auto rows = RunRate(o, rate, ber, dir);
        all.insert(all.end(), rows.begin(), rows.end());
      }
      if (o.ber_ppb == 0) break;
    }
  std::printf(
      "| rate | line | reading | dwells | failed (re-measured) | failed for bad frames | samples | lost in "
      "dwells | bad frames | host buffer overflow | missing by the counter | CPU ms / 1000 samples | CPU ratio to the "
      "reader alone |\n|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  double baseline = 0;
  for (const Row& r : all) {
    if (r.reader.rfind("reader, no", 0) == 0) baseline = r.CpuPer1000();
    const bool dwells = r.dwells > 0;
    std::printf("| %.0f Hz | %s | %s | %s | %s | %s | %llu | %s | %llu | %llu | %llu | %.3f | %.2f |\n", r.rate,
                r.line.c_str(), r.reader.c_str(), dwells ? std::to_string(r.dwells).c_str() : "-",
                dwells ? std::to_string(r.failed).c_str() : "-",
                dwells ? std::to_string(r.failed_bad_frames).c_str() : "-", (unsigned long long)r.samples,
                dwells ? std::to_string(r.lost_in_dwells).c_str() : "-", (unsigned long long)r.bad_frames,
                (unsigned long long)r.overflowed, (unsigned long long)r.missing, r.CpuPer1000(),
                baseline > 0 ? r.CpuPer1000() / baseline : 0.0);
  }
  std::printf("\n");
  for (const Row& r : all)
    for (const std::string& why : r.reasons)
      std::printf("  %.0f Hz %s, %s: %s\n", r.rate, r.line.c_str(), r.reader.c_str(), why.c_str());
  fs::remove_all(dir);
  return 0;
}
