// The wire part of the fault-injection campaign (tests/e2e/fault_campaign.cpp,
// docs/reliability.md) against the real binaries: faults of the Modbus link
// (TCP, RTU on a pty) and of the block's pty, and the data directory's file
// system, asserting recovery with every estimate inside its bound or a safe
// stop; the store passes integrity_check and holds every position the run
// reported stored. The run loop's policies for the other fault classes are
// tested in-process on the fake backend (runloop_*_test.cpp).
#include <catch2/catch.hpp>

#include <functional>

#include "fault_injection.hpp"
#include "test_skip.hpp"

using namespace e2e;

namespace {

struct Case {
  fs::path dir, config, data;
};

Case Prepare(const std::string& name, const std::function<void(YAML::Node&)>& edit) {
  Case c;
  c.dir = TempDir("faults-" + name);
  YAML::Node y = fi::BaseConfig();
  if (edit) edit(y);
  c.config = fi::Write(y, c.dir / "config.yaml");
  c.data = c.dir / "data";
  return c;
}

fi::Verdict RunAndJudge(const Case& c) {
  const int code = fi::RunStandcal(c.config, c.data, c.dir / "log");
  return fi::Judge(c.data, code, {ReadFile(c.dir / "log")});
}

void ExpectRecovered(const Case& c, int injections) {
  const fi::Verdict v = RunAndJudge(c);
  INFO(v.Brief() << "\n" << ReadFile(c.dir / "log"));
  CHECK(v.injections_fired == injections);
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  CHECK(v.reported_stored >= 52);
  CHECK(v.recovered());
  fs::remove_all(c.dir);
}

}  // namespace

TEST_CASE("faults: Modbus TCP timeouts, exception replies, disconnects and refused reconnects are survived",
          "[e2e][faults][long]") {
  ExpectRecovered(Prepare("modbus",
                          [](YAML::Node& y) {
                            fi::Schedule(y, {{60, "drop_requests", 2},
                                             {250, "exception_replies", 3},
                                             {450, "disconnect_ms", 300},
                                             {700, "disconnect_ms", 2500},
                                             {900, "response_delay_ms", 800},
                                             {905, "response_delay_ms", 0}});
                          }),
                  5);
}

TEST_CASE("faults: Modbus RTU replies with bad CRCs are survived", "[e2e][faults][long]") {
  ExpectRecovered(Prepare("crc",
                          [](YAML::Node& y) {
                            y["hardware"]["simulator"]["modbus"]["transport"] = "rtu";
                            fi::Schedule(y, {{100, "corrupt_crc", 2}, {600, "corrupt_crc", 4}});
                          }),
                  2);
}

TEST_CASE("faults: serial garbage, dropped frames, a frozen stream and the port disappearing are survived",
          "[e2e][faults][long]") {
  ExpectRecovered(Prepare("serial",
                          [](YAML::Node& y) {
                            fi::Schedule(y, {{80, "garbage_bytes_s", 3000},
                                             {120, "garbage_bytes_s", 0},
                                             {300, "drop_frames", 30},
                                             {500, "freeze_ms", 40000},
                                             {750, "block_port_gone_ms", 1500}});
                          }),
                  4);
}

TEST_CASE(
    "faults: a command-set stand's lost, refused and garbled replies and a 24-bit block's bad frames are survived",
    "[e2e][faults][devices][long]") {
  // The same link faults as the Modbus cases, on the command-set server
  // (knobs 100-104 act on it when a command set is served), and corrupted
  // frames and garbage on a length-prefixed CRC-16/MODBUS block stream.
  const std::string devices = std::string(STANDCAL_SOURCE_DIR) + "/config/devices/";
  ExpectRecovered(Prepare("command",
                          [&](YAML::Node& y) {
                            y["turntable"]["protocol"] = "command";
                            y["turntable"].remove("response_timeout_s");
                            y["turntable"]["command"]["description"] = devices + "turntable-addressed-bam32.yaml";
                            y["block"]["format"] = devices + "block-binary24-crc16modbus.yaml";
                            y["hardware"]["simulator"]["block"]["scale"] = 2.0e-6;
                            fi::Schedule(y, {{60, "drop_requests", 2},
                                             {250, "exception_replies", 3},
                                             {350, "corrupt_crc", 2},
                                             {450, "disconnect_ms", 300},
                                             {600, "corrupt_frames", 5},
                                             {650, "garbage_bytes_s", 3000},
                                             {690, "garbage_bytes_s", 0}});
                          }),
                  6);
}

TEST_CASE("faults: a read-only data directory at resume, and a full disk mid-run, stop safely and the run then resumes",
          "[e2e][faults][long]") {
  if (geteuid() != 0) standcal::testing::SkipTest("not root: cannot mount a tmpfs");
  Case c = Prepare("readonly", {});
  c.data = c.dir / "mnt";
  REQUIRE(fi::MountTmpfs(c.data, 8 << 20) == "");
  struct Unmounter {
    fs::path dir;
    ~Unmounter() {
      fi::Unmount(dir);  // the bind mount if a REQUIRE left it, then the tmpfs
      fi::Unmount(dir);
      std::error_code ec;
      fs::remove_all(dir.parent_path(), ec);
    }
  } unmount{c.data};
  std::vector<std::string> logs;
  // An unfinished run...
  pid_t pid = Spawn({"run", "--config", c.config.string(), "--data-dir", c.data.string()}, c.dir / "log0");
  REQUIRE(WaitFor([&] { return fi::ReportedStored(ReadFile(c.dir / "log0")).size() >= 5; }, 60));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  logs.push_back(ReadFile(c.dir / "log0"));
  // ...cannot be resumed on a read-only directory: refused with the reason, nothing touched.
  REQUIRE(fi::BindReadOnly(c.data) == "");
  int code = fi::RunStandcal(c.config, c.data, c.dir / "log1");
  fi::Unmount(c.data);  // the bind mount
  const std::string log1 = ReadFile(c.dir / "log1");
  INFO(log1);
  CHECK(code == 1);
  CHECK(log1.find("not writable") != std::string::npos);
  CHECK(log1.find("read-only") != std::string::npos);
  fi::Verdict v = fi::Judge(c.data, code, logs);
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  // Resumed, the disk fills up mid-run: the store refuses the write, the run stops.
  pid = Spawn({"run", "--config", c.config.string(), "--data-dir", c.data.string()}, c.dir / "log2");
  REQUIRE(WaitFor([&] { return fi::ReportedStored(ReadFile(c.dir / "log2")).size() >= 5; }, 60));
  fi::FillUntilFree(c.data, 0);
  code = WaitExit(pid, 120);
  logs.push_back(ReadFile(c.dir / "log2"));
  INFO(logs.back());
  CHECK(code == 1);
  CHECK(logs.back().find("full") != std::string::npos);
  v = fi::Judge(c.data, code, logs);
  INFO(v.Brief());
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  // Space back: the same run continues and completes.
  fs::remove(c.data / "filler");
  const fs::path first_run = RunDir(c.data);
  const auto before = fi::RunDirs(c.data);
  code = fi::RunStandcal(c.config, c.data, c.dir / "log3");
  logs.push_back(ReadFile(c.dir / "log3"));
  // Resumed (the full disk kept the store from recording the failure), or a
  // new run if it did record it (a failed run is not resumed).
  const fs::path newest = fi::NewRunDir(c.data, before);
  v = newest == first_run ? fi::JudgeRun(newest, code, logs) : fi::JudgeRun(newest, code, {logs.back()});
  INFO(v.Brief() << "\n" << logs.back());
  CHECK(v.recovered());
}
