// Faults told apart on command-set stands, against the real binaries
// (standcal run with standsim serving the description, docs/protocols.md §5
// "Faults told apart"): a transient "busy" passes, a refused move fails that
// attempt and, refused for good, the run with the controller's own text; a
// reply that never matches the description fails the run at once, naming the
// description and the bytes, without reconnecting for run.io_recovery_s; a
// fatal error stops it. Only a lost link leaves a run to be continued.
#include <catch2/catch.hpp>

#include <chrono>
#include <functional>

#include "fault_injection.hpp"

using namespace e2e;

namespace {

struct Outcome {
  int code = -1;
  fi::Verdict v;
  std::string log;
  double wall_s = 0;
  fs::path dir;
};

Outcome RunWith(const std::string& name, const std::string& description, const std::function<void(YAML::Node&)>& edit) {
  Outcome o;
  o.dir = TempDir("cmd-faults-" + name);
  YAML::Node y = fi::BaseConfig();
  fi::UseCommandSet(y, description);
  if (edit) edit(y);
  const fs::path config = fi::Write(y, o.dir / "config.yaml");
  const auto t0 = std::chrono::steady_clock::now();
  o.code = fi::RunStandcal(config, o.dir / "data", o.dir / "log");
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.log = ReadFile(o.dir / "log");
  o.v = fi::Judge(o.dir / "data", o.code, {o.log});
  return o;
}

}  // namespace

TEST_CASE("command sets: transient 'busy' replies, a few refused moves and garbled replies are survived",
          "[e2e][faults][command][long]") {
  for (const char* description : {"turntable-zaber-ascii.yaml", "turntable-scpi-nr3.yaml"}) {
    INFO(description);
    const Outcome o = RunWith("survived", description, [](YAML::Node& y) {
      fi::Schedule(y, {{60, "exception_replies", 3},
                       {300, "refuse_moves", 1},
                       {550, "corrupt_crc", 1},
                       {750, "exception_replies", 2}});
    });
    INFO(o.v.Brief() << "\n" << o.log);
    CHECK(o.v.injections_fired == 4);
    CHECK(o.v.recovered());
    // The refused move failed its attempt with the controller's own text, and was measured again.
    CHECK(fi::CountOf(o.log, "move refused (simulator knob refuse_moves)") >= 1);
    CHECK(fi::CountOf(o.log, "link was lost") == 0);
    fs::remove_all(o.dir);
  }
}

TEST_CASE("command sets: a controller that refuses every move fails the run with its text, not 'link lost'",
          "[e2e][faults][command][long]") {
  const Outcome o = RunWith("refuse-all", "turntable-zaber-ascii.yaml", [](YAML::Node& y) {
    fi::Schedule(y, {{100, "refuse_moves", 65535}});
  });
  INFO(o.v.Brief() << "\n" << o.log);
  CHECK(o.code == 1);
  CHECK(o.v.stopped_safely());
  CHECK(o.v.state == "failed");  // not left running "to be continued"
  CHECK_THAT(o.v.reason, Catch::Contains("rejected: move refused (simulator knob refuse_moves)") &&
                             Catch::Contains("run.max_consecutive_failed"));
  CHECK_THAT(o.v.reason, !Catch::Contains("link was lost") && !Catch::Contains("to continue it"));
  fs::remove_all(o.dir);
}

TEST_CASE("command sets: replies that never match the description fail the run at once, naming file and bytes",
          "[e2e][faults][command][long]") {
  const Outcome o = RunWith("mismatch", "turntable-scpi-nr3.yaml", [](YAML::Node& y) {
    y["run"]["io_recovery_s"] = 30;
    fi::Schedule(y, {{200, "corrupt_crc", 65535}});
  });
  INFO(o.v.Brief() << "\n" << o.log);
  CHECK(o.code == 1);
  CHECK(o.v.stopped_safely());  // the stop is a silent command: it still gets through
  CHECK(o.v.state == "failed");
  CHECK_THAT(o.v.reason, Catch::Contains("does not match the description") &&
                             Catch::Contains("config/devices/turntable-scpi-nr3.yaml") && Catch::Contains("<0xFF>"));
  CHECK_THAT(o.v.reason, !Catch::Contains("run.io_recovery_s"));
  // No reconnect storm: the daemon did not back off and retry the link.
  CHECK(fi::CountOf(o.log, "retrying in") == 0);
  CHECK(o.wall_s < 60);
  fs::remove_all(o.dir);
}

TEST_CASE("command sets: a fatal controller error stops the run failed, with the controller's text",
          "[e2e][faults][command][long]") {
  const Outcome o = RunWith("fatal", "turntable-scpi-nr3.yaml", [](YAML::Node& y) {
    fi::Schedule(y, {{300, "fatal_replies", 1}});
  });
  INFO(o.v.Brief() << "\n" << o.log);
  CHECK(o.code == 1);
  CHECK(o.v.stopped_safely());
  CHECK_THAT(o.v.reason, Catch::Contains("device-specific error") && Catch::Contains("class fatal"));
  fs::remove_all(o.dir);
}

TEST_CASE(
    "command sets: a link lost longer than run.io_recovery_s is the one fault that leaves the run to be continued",
    "[e2e][faults][command][long]") {
  const Outcome o = RunWith("link-lost", "turntable-zaber-ascii.yaml", [](YAML::Node& y) {
    y["run"]["io_recovery_s"] = 2;
    y["turntable"]["reconnect"]["attempts"] = 2;
    y["turntable"]["reconnect"]["initial_ms"] = 100;
    fi::Schedule(y, {{300, "disconnect_ms", 15000}});
  });
  INFO(o.v.Brief() << "\n" << o.log);
  CHECK(o.code == 1);
  CHECK(o.v.state == "running");  // kept: the next start continues it
  CHECK_THAT(o.v.reason, Catch::Contains("link was lost for more than run.io_recovery_s"));
  fs::remove_all(o.dir);
}
