// The fault-injection campaign (docs/reliability.md): every fault class injected
// at least 20 times across short simulated runs of the real `standcal run`, at
// random moments (faults.schedule in sim time) with random durations and
// sizes; each run judged by tests/e2e/fault_injection.hpp. Prints the table of
// docs/reliability.md and exits 1 if any data was lost or any run ended
// neither recovered nor stopped safely.
//
//   fault_campaign [--seed N] [--jobs J] [--only CLASS[,CLASS…]] [--scale X] [--keep DIR] [--markdown FILE]
//                  [--no-block-settle]
//
// --scale multiplies the number of runs per class (0.25: a quick look).
// Needs root for the tmpfs classes (mount); they are skipped otherwise.
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <regex>
#include <thread>

#include "fault_injection.hpp"

namespace {

namespace fs = std::filesystem;
using fi::Knob;

struct Tally {
  int runs = 0, injections = 0, recovered = 0, stopped = 0, other = 0, lost = 0;
  std::vector<std::string> notes;  // runs that were neither, or lost data
};

struct Class {
  std::string group, name, what;
  int runs;     // at scale 1
  int per_run;  // injections per run (process classes: see kind)
  enum Kind {
    kKnobs,
    kSigkill,
    kDiskFull,
    kDiskFullMidRun,
    kReadOnly,
    kCorruptStore,
    kMissingStore,
    kPortBusy
  } kind = kKnobs;
  // Edits the config for run `r` with random source `rng`; returns scheduled knobs (may be empty).
  std::function<std::vector<Knob>(YAML::Node&, std::mt19937_64&)> edit;
  // A class that must stop the run: the store's reason must contain this,
  // and the state must be failed (a run left "to be continued" is neither).
  std::string expect_reason;
  // Text the run's output must not contain (e.g. the daemon's link retries).
  std::string forbid_in_log;
};

// --no-block-settle: the warm-up rows without run.block_settle_* (the
// daemon's behaviour before finding 11 was fixed), for comparison.
bool g_block_settle = true;

double Uniform(std::mt19937_64& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
int Int(std::mt19937_64& rng, int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }

// n moments spread over the run: one random moment in each of n equal slices.
std::vector<double> Moments(std::mt19937_64& rng, int n) {
  std::vector<double> t;
  const double slice = (fi::kRunSimSeconds - 5) / n;
  for (int i = 0; i < n; ++i) t.push_back(5 + slice * i + Uniform(rng, 0, slice * 0.8));
  return t;
}

// A knob switched on at a random moment of each slice and off after `dur` sim s.
std::vector<Knob> Windows(std::mt19937_64& rng, int n, const std::string& knob, int lo, int hi, double dmin,
                          double dmax) {
  std::vector<Knob> k;
  for (double t : Moments(rng, n)) {
    k.push_back({t, knob, Int(rng, lo, hi)});
    k.push_back({t + Uniform(rng, dmin, dmax), knob, 0});
  }
  return k;
}
// A counting / one-shot knob at random moments.
std::vector<Knob> Shots(std::mt19937_64& rng, int n, const std::string& knob, int lo, int hi) {
  std::vector<Knob> k;
  for (double t : Moments(rng, n)) k.push_back({t, knob, Int(rng, lo, hi)});
  return k;
}

std::vector<Class> Classes() {
  using K = Class::Kind;
  std::vector<Class> c;
  auto add = [&](std::string g, std::string n, std::string w, int runs, int per_run, K kind,
                 std::function<std::vector<Knob>(YAML::Node&, std::mt19937_64&)> e, std::string expect = "",
                 std::string forbid = "") {
    c.push_back({std::move(g), std::move(n), std::move(w), runs, per_run, kind, std::move(e), std::move(expect),
                 std::move(forbid)});
  };
  auto zaber = [](YAML::Node& y) { fi::UseCommandSet(y, "turntable-zaber-ascii.yaml"); };
  auto scpi = [](YAML::Node& y) { fi::UseCommandSet(y, "turntable-scpi-nr3.yaml"); };
  // ---- Modbus ----
  add("Modbus", "response-timeout", "1–3 requests unanswered (knob 101): response timeouts", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "drop_requests", 1, 3); });
  add("Modbus", "slow-replies", "every reply 0.3–1.5 s late for 2–30 sim s (knob 100; timeout 0.5 s)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 5, "response_delay_ms", 300, 1500, 2, 30); });
  add("Modbus", "exception-replies", "1–4 exception 0x04 replies (knob 102)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "exception_replies", 1, 4); });
  add("Modbus", "rtu-crc", "RTU: 1–4 replies with a bad CRC (knob 103)", 5, 5, K::kKnobs,
      [](YAML::Node& y, std::mt19937_64& r) {
        y["hardware"]["simulator"]["modbus"]["transport"] = "rtu";
        return Shots(r, 5, "corrupt_crc", 1, 4);
      });
  add("Modbus", "tcp-disconnect", "TCP: connections closed, reconnects refused 50–800 ms (knob 104)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "disconnect_ms", 50, 800); });
  add("Modbus", "tcp-refused-long", "TCP: reconnects refused 1.5–8 s (knob 104; back-off 0.2→5 s, 5 tries)", 5, 5,
      K::kKnobs, [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "disconnect_ms", 1500, 8000); });
  // ---- command sets: a command per axis with rejections inline (zaber-ascii), the SCPI error queue (scpi-nr3) ----
  add("command", "cmd-busy", "zaber-ascii: 1–4 'RJ … AGAIN' replies in a row (knob 102): transient, asked again", 5, 5,
      K::kKnobs, [zaber](YAML::Node& y, std::mt19937_64& r) {
        zaber(y);
        return Shots(r, 5, "exception_replies", 1, 4);
      });
  add("command", "cmd-busy-queue",
      "scpi-nr3: 1–4 'axis busy' errors (code 100, transient) in the error queue (knob 102)", 5, 5, K::kKnobs,
      [scpi](YAML::Node& y, std::mt19937_64& r) {
        scpi(y);
        return Shots(r, 5, "exception_replies", 1, 4);
      });
  add("command", "cmd-refused-move", "zaber-ascii: 1–2 moves refused (knob 122): the attempt fails with the text", 5, 5,
      K::kKnobs, [zaber](YAML::Node& y, std::mt19937_64& r) {
        zaber(y);
        return Shots(r, 5, "refuse_moves", 1, 2);
      });
  add("command", "cmd-garbled",
      "scpi-nr3: 1–2 replies in a row with a byte garbled (knob 103; retries: 2): asked again", 5, 5, K::kKnobs,
      [scpi](YAML::Node& y, std::mt19937_64& r) {
        scpi(y);
        return Shots(r, 5, "corrupt_crc", 1, 2);
      });
  add(
      "command", "cmd-refuse-all",
      "zaber-ascii: every move refused from a random moment (knob 122): failed with the controller's text", 20, 1,
      K::kKnobs,
      [zaber](YAML::Node& y, std::mt19937_64& r) {
        zaber(y);
        return Shots(r, 1, "refuse_moves", 65535, 65535);
      },
      "move refused (simulator knob refuse_moves)", "link was lost");
  add(
      "command", "cmd-mismatch",
      "scpi-nr3: every reply garbled from a random moment (knob 103): failed at once naming the description, "
      "no link retries",
      20, 1, K::kKnobs,
      [scpi](YAML::Node& y, std::mt19937_64& r) {
        scpi(y);
        return Shots(r, 1, "corrupt_crc", 65535, 65535);
      },
      "does not match the description", "retrying in");
  add(
      "command", "cmd-fatal", "scpi-nr3: a fatal controller error (knob 123) at a random moment: failed with its text",
      20, 1, K::kKnobs,
      [scpi](YAML::Node& y, std::mt19937_64& r) {
        scpi(y);
        return Shots(r, 1, "fatal_replies", 1, 1);
      },
      "class fatal");
  // ---- serial ----
  add("serial", "garbage", "100–5000 random bytes/s between frames for 5–60 sim s (knob 111)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 5, "garbage_bytes_s", 100, 5000, 5, 60); });
  add("serial", "dropped-frames", "1–50 samples not sent: counter gaps (knob 112)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "drop_frames", 1, 50); });
  add("serial", "frozen-stream", "no samples for 0.5–65 sim s (knob 113)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "freeze_ms", 500, 65000); });
  add("serial", "bit-errors",
      "bit errors on the block's line, 2e-6–2e-5 per bit for 20–200 sim s (knob 124): sporadic bad frames, "
      "tolerated up to checks.max_missing_fraction",
      5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 5, "bit_error_ppb", 2000, 20000, 20, 200); });
  add("serial", "port-gone", "the block's port disappears for 0.1–4 s wall, then comes back (block_port_gone_ms)", 5, 5,
      K::kKnobs, [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "block_port_gone_ms", 100, 4000); });
  // ---- stand ----
  add("stand", "axis-stall", "an axis stops 5–500 m° short of every target for 20–200 sim s (knob 105/106)", 20, 1,
      K::kKnobs, [](YAML::Node&, std::mt19937_64& r) {
        auto k = Windows(r, 1, "stall_mdeg", 5, 500, 20, 200);
        k.insert(k.begin(), Knob{0.0, "stall_axis", Int(r, 0, 1)});
        return k;
      });
  add("stand", "e-stop", "emergency stop at a random moment (knob 107)", 20, 1, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 1, "estop", 1, 1); });
  add("stand", "drive-fault", "drive fault bit at a random moment (knob 108)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Shots(r, 5, "drive_fault", 1, 1); });
  add("stand", "creep", "both axes creep 1–50 m°/s after settling for 10–80 sim s (knob 114)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 5, "creep_mdeg_s", 1, 50, 10, 80); });
  // ---- block ----
  add("block", "vibration", "13.7 Hz vibration of 0.5–5 mg for 5–40 sim s (knob 109)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 5, "vibration_ug", 500, 5000, 5, 40); });
  add("block", "thermal-drift", "extra drift 5–200 µg/s for 5–40 sim s (knob 110)", 5, 5, K::kKnobs,
      [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 5, "extra_drift_ug_s", 5, 200, 5, 40); });
  add("block", "offset-step",
      "a constant offset of 100–1000 µg on all three for 5–20 sim s (knob 115): over a whole dwell only the "
      "consistency check after estimation sees it",
      10, 2, K::kKnobs, [](YAML::Node&, std::mt19937_64& r) { return Windows(r, 2, "offset_ug", 100, 1000, 5, 20); });
  add("block", "warm-up-never-settles", "a warm-up of 5–50 mm/s² (τ 1.5–8 s) re-triggered after every move", 20, 1,
      K::kKnobs, [](YAML::Node& y, std::mt19937_64& r) {
        auto w = y["hardware"]["simulator"]["block"]["warmup"];
        w["amplitude"] = Uniform(r, 5e-3, 5e-2) * (Int(r, 0, 1) ? 1 : -1);
        w["after_move"] = Uniform(r, 5e-3, 5e-2) * (Int(r, 0, 1) ? 1 : -1);
        w["tau_s"] = Uniform(r, 1.5, 8);
        if (g_block_settle) fi::BlockSettleForWarmup(y);
        return std::vector<Knob>{};
      });
  add("block", "slow-warm-up", "the same with τ 8–20 s", 20, 1, K::kKnobs, [](YAML::Node& y, std::mt19937_64& r) {
    auto w = y["hardware"]["simulator"]["block"]["warmup"];
    w["amplitude"] = Uniform(r, 5e-3, 5e-2) * (Int(r, 0, 1) ? 1 : -1);
    w["after_move"] = Uniform(r, 5e-3, 5e-2) * (Int(r, 0, 1) ? 1 : -1);
    w["tau_s"] = Uniform(r, 8, 20);
    if (g_block_settle) fi::BlockSettleForWarmup(y);
    return std::vector<Knob>{};
  });
  // ---- process ----
  add("process", "sigkill", "SIGKILL at a random moment (0.2–2.5 s wall after each start), restart: resume", 12, 3,
      K::kSigkill, {});
  add("process", "port-busy",
      "a second standcal run on the same stand and block port while the first runs: refused at once naming the "
      "first's PID; the first goes on",
      20, 1, K::kPortBusy, {});
  add("process", "disk-full-at-start", "data directory on a small tmpfs with 0–400 kB free at start", 10, 1,
      K::kDiskFull, {});
  add("process", "disk-full-mid-run", "the data directory's tmpfs filled up at a random moment (0.3–6 s)", 10, 1,
      K::kDiskFullMidRun, {});
  add("process", "read-only", "data directory read-only (bind mount) when an unfinished run is resumed", 20, 1,
      K::kReadOnly, {});
  add("process", "corrupt-store", "run.sqlite of an unfinished run damaged before start (truncated, bytes overwritten)",
      20, 1, K::kCorruptStore, {});
  add("process", "missing-store", "run.sqlite (and -wal) of an unfinished run deleted before start", 20, 1,
      K::kMissingStore, {});
  return c;
}

std::mutex g_out;
void Say(const std::string& s) {
  std::lock_guard l(g_out);
  std::fprintf(stderr, "%s\n", s.c_str());
}

// One run of a class; adds to `t`.
void RunOne(const Class& cls, int run, uint64_t seed, const fs::path& work, Tally& t, std::mutex& mu) {
  std::mt19937_64 rng(seed);
  const fs::path dir = work / (cls.name + "-" + std::to_string(run));
  fs::remove_all(dir);
  fs::create_directories(dir);
  YAML::Node y = fi::BaseConfig();
  y["hardware"]["simulator"]["seed"] = int(seed % 100000);
  std::vector<Knob> knobs;
  if (cls.edit) knobs = cls.edit(y, rng);
  if (!knobs.empty()) fi::Schedule(y, knobs);
  const fs::path config = fi::Write(y, dir / "config.yaml");
  fs::path data = dir / "data";
  std::vector<std::string> logs;
  int injections = 0;
  std::string note;
  fi::Verdict v;
  bool forced_safe = false;
  bool forced_lost = false;
  bool forced_neither = false;  // the injection's own expectation failed, whatever the run did
  auto log_of = [&](int i) { return dir / ("log" + std::to_string(i)); };

  switch (cls.kind) {
    case Class::kKnobs: {
      const int code = fi::RunStandcal(config, data, log_of(0));
      logs.push_back(e2e::ReadFile(log_of(0)));
      v = fi::Judge(data, code, logs);
      injections = std::max(v.injections_fired, cls.name.find("warm-up") != std::string::npos ? 1 : 0);
      // Faults told apart: a class that must fail the run must say why in
      // the controller's words, end failed (not "to be continued"), and not
      // have been taken for a lost link.
      if (!cls.expect_reason.empty() && !v.recovered() &&
          (v.reason.find(cls.expect_reason) == std::string::npos || v.state != "failed")) {
        forced_neither = true;
        note += " reason lacks '" + cls.expect_reason + "' or state is not failed";
      }
      if (!cls.forbid_in_log.empty() && logs.back().find(cls.forbid_in_log) != std::string::npos) {
        forced_neither = true;
        note += " the output says '" + cls.forbid_in_log + "'";
      }
      break;
    }
    case Class::kSigkill: {
      // `per_run` kills at random moments, then a run to the end.
      bool finished = false;
      for (int k = 0; k < cls.per_run; ++k) {
        const pid_t pid = e2e::Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log_of(k));
        const double at = Uniform(rng, 0.2, 2.5);
        const bool alive = !e2e::WaitFor([&] { return !e2e::ProcessAlive(pid); }, at);
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
        logs.push_back(e2e::ReadFile(log_of(k)));
        if (!alive) {
          finished = true;  // it completed before the kill: nothing more to resume
          break;
        }
        ++injections;
        // Whatever it reported stored is in the store, intact, after every kill.
        const fi::Verdict mid = fi::Judge(data, 1, logs);
        if (mid.data_lost()) note += " after kill " + std::to_string(k + 1) + ": " + mid.Brief();
      }
      int code = 0;
      if (!finished) {
        code = fi::RunStandcal(config, data, log_of(cls.per_run));
        logs.push_back(e2e::ReadFile(log_of(cls.per_run)));
      }
      v = fi::Judge(data, code, logs);
      break;
    }
    case Class::kPortBusy: {
      // The first run, then, once it is connected, a second one (backend
      // real) on the first's simulator: its turntable and its block's pty.
      const pid_t first = e2e::Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log_of(0));
      // Its simulator's endpoints and "connected:" are events in its store.
      static const std::regex endpoints(R"(modbus-tcp ([0-9.]+):([0-9]+), block (/dev/pts/[0-9]+))");
      std::smatch m;
      std::string events;
      const bool connected = e2e::WaitFor(
          [&] {
            const fs::path run_dir = e2e::RunDir(data);
            if (run_dir.empty()) return false;
            auto store = fi::RunStore::Open(run_dir.string(), fi::RunStore::Mode::kReadOnly);
            if (!store.ok()) return false;
            auto list = store->Events();
            if (!list.ok()) return false;
            events.clear();
            for (const auto& e : *list) events += e.text + "\n";
            return std::regex_search(events, m, endpoints) && events.find("connected:") != std::string::npos;
          },
          60);
      e2e::WaitFor([&] { return !e2e::ProcessAlive(first); }, Uniform(rng, 0.0, 2.0));  // some moment of the run
      if (!connected || !e2e::ProcessAlive(first)) {
        note = " the first run never connected (or ended first)";
      } else {
        injections = 1;
        YAML::Node second = YAML::Clone(y);
        second["hardware"] = YAML::Node(YAML::NodeType::Map);
        second["hardware"]["backend"] = "real";
        second["turntable"]["tcp"]["host"] = m[1].str();
        second["turntable"]["tcp"]["port"] = std::stoi(m[2].str());
        second["block"]["serial"]["device"] = m[3].str();
        second["block"]["serial"]["transport"] = "termios";
        const fs::path config2 = fi::Write(second, dir / "second.yaml");
        const auto t0 = std::chrono::steady_clock::now();
        const int code2 = fi::RunStandcal(config2, dir / "data2", log_of(1), 60);
        const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::string log2 = e2e::ReadFile(log_of(1));
        const std::string named = "is in use by process " + std::to_string(first);
        if (code2 <= 0 || log2.find(named) == std::string::npos) {
          forced_neither = true;
          note += " the second run was not refused naming PID " + std::to_string(first) + " (exit " +
                  std::to_string(code2) + "): " + log2.substr(log2.size() > 600 ? log2.size() - 600 : 0);
        } else {
          Say(cls.name + " #" + std::to_string(run) + ": second run refused in " + std::to_string(took) + " s");
        }
      }
      const int code = e2e::WaitExit(first, 240);
      logs.push_back(e2e::ReadFile(log_of(0)));
      v = fi::Judge(data, code, logs);
      break;
    }
    case Class::kDiskFull:
    case Class::kDiskFullMidRun:
    case Class::kReadOnly: {
      data = dir / "mnt";
      if (auto e = fi::MountTmpfs(data, 8 << 20); !e.empty()) {
        note = "skipped: " + e;
        break;
      }
      int code = -1;
      if (cls.kind == Class::kDiskFull) {
        fi::FillUntilFree(data, uintmax_t(Uniform(rng, 0, 400e3)));
        code = fi::RunStandcal(config, data, log_of(0));
      } else if (cls.kind == Class::kDiskFullMidRun) {
        const pid_t pid = e2e::Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log_of(0));
        e2e::WaitFor([&] { return !e2e::ProcessAlive(pid); }, Uniform(rng, 0.3, 6.0));
        fi::FillUntilFree(data, 0);
        code = e2e::WaitExit(pid, 240);
      } else {
        // An unfinished run (killed at a random moment), then the directory turns read-only.
        const pid_t pid = e2e::Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log_of(9));
        e2e::WaitFor([&] { return !e2e::ProcessAlive(pid); }, Uniform(rng, 0.5, 5.0));
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
        logs.push_back(e2e::ReadFile(log_of(9)));
        if (auto e = fi::BindReadOnly(data); !e.empty()) note += " " + e;
        code = fi::RunStandcal(config, data, log_of(0));
        fi::Unmount(data);  // the bind mount; the tmpfs stays
      }
      logs.push_back(e2e::ReadFile(log_of(0)));
      injections = 1;
      // Judged with the space back: a reader of a WAL store needs to write its -shm file.
      fs::remove(data / "filler");
      v = fi::Judge(data, code, logs);
      const std::string& fault_log = logs.back();
      // Read-only or full: the store may not be able to record the failure
      // itself; the reason is on stderr. Safe = non-zero exit with a reason,
      // nothing reported stored is lost, and once space / write access is back
      // the next `standcal run` ends completed (resuming, or a new run when the
      // first could not even be created or was marked failed).
      // The summary line names the reason: "failed: run …, …; <reason>".
      const size_t summary = fault_log.rfind("failed: run ");
      const bool reason = summary != std::string::npos && fault_log.find("; ", summary) != std::string::npos;
      if (!v.recovered() && code > 0 && code < 128 && reason && !v.data_lost()) {
        fs::remove(data / "filler");
        const auto before = fi::RunDirs(data);
        const int again = fi::RunStandcal(config, data, log_of(1));
        logs.push_back(e2e::ReadFile(log_of(1)));
        const fi::Verdict after = fi::JudgeRun(fi::NewRunDir(data, before), again, {logs.back()});
        const fi::Verdict first = fi::JudgeRun(v.run_dir, 1, std::vector<std::string>(logs.begin(), logs.end() - 1));
        if (after.recovered() && !first.data_lost())
          forced_safe = true;
        else
          note += " after the fault was removed: " + after.Brief() + " / first run: " + first.Brief();
      }
      fi::Unmount(data);
      break;
    }
    case Class::kCorruptStore:
    case Class::kMissingStore: {
      // An unfinished run first (killed after a few positions), then damage.
      const pid_t pid = e2e::Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log_of(0));
      e2e::WaitFor(
          [&] {
            const fs::path found = e2e::RunDir(data);
            return !found.empty() && fi::ReportedStored(e2e::ReadFile(log_of(0))).size() >= 3;
          },
          60);
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
      const fs::path run_dir = e2e::RunDir(data);
      if (run_dir.empty()) {
        note = "no run to damage";
        break;
      }
      const fs::path db = run_dir / "run.sqlite";
      injections = 1;
      if (cls.kind == Class::kMissingStore) {
        for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
        const auto before = fi::RunDirs(data);
        const int code = fi::RunStandcal(config, data, log_of(1));
        // The damaged directory is ignored, a new run starts and completes.
        v = fi::JudgeRun(fi::NewRunDir(data, before), code, {e2e::ReadFile(log_of(1))});
        if (!fs::exists(run_dir / "plan.yaml")) note += " old run directory touched";
        break;
      }
      // Checkpoint the WAL into the main file so the damage hits real pages.
      {
        auto s = fi::RunStore::Open(run_dir.string());
        if (s.ok()) (void)s->IntegrityCheck();
      }
      for (const char* suffix : {"-wal", "-shm"}) fs::remove(db.string() + suffix);
      const auto size = fs::file_size(db);
      const int how = run % 4;
      if (how == 0) {
        fs::resize_file(db, uintmax_t(Uniform(rng, 0, double(size) * 0.9)));
      } else {
        std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
        const long at = how == 1   ? Int(rng, 0, 99)
                        : how == 2 ? Int(rng, 100, int(size) - 64)
                                   : Int(rng, 0, int(size) - 64);
        const int n = how == 3 ? Int(rng, 1, 4096) : Int(rng, 1, 64);
        f.seekp(at);
        for (int i = 0; i < n && at + i < long(size); ++i) f.put(char(Int(rng, 0, 255)));
      }
      const std::string before = fi::Sha(db);
      const int code = fi::RunStandcal(config, data, log_of(1));
      const std::string log = e2e::ReadFile(log_of(1));
      logs.push_back(log);
      int runs = 0;
      for (const auto& e : fs::directory_iterator(data)) runs += e.is_directory();
      // Expected: refused with a message naming the file, no new run, file untouched;
      // or (damage SQLite cannot see) resumed and completed.
      v.exit_code = code;
      if (code > 0 && code < 128 && log.find(db.string()) != std::string::npos && runs == 1 && fi::Sha(db) == before) {
        forced_safe = true;
        v.reason = "refused, naming the damaged file; file untouched";
      } else if (code == 0) {
        v = fi::Judge(data, code, logs);  // damage SQLite cannot see (free pages): resumed
      } else {
        forced_lost = fi::Sha(db) != before;
        note += " unexpected: exit " + std::to_string(code) + ", run directories " + std::to_string(runs) +
                ", log: " + log.substr(0, 300);
      }
      break;
    }
  }
  std::lock_guard l(mu);
  ++t.runs;
  t.injections += injections;
  const bool rec = !forced_neither && v.recovered(),
             safe = !forced_neither && !rec && (forced_safe || v.stopped_safely());
  if (rec)
    t.recovered += injections;
  else if (safe)
    t.stopped += injections;
  else
    t.other += injections;
  const bool lost = forced_lost || (v.data_lost() && cls.kind != Class::kCorruptStore && !forced_safe);
  if (lost) t.lost += std::max(injections, 1);
  if ((!rec && !safe) || !note.empty() || lost) t.notes.push_back(dir.filename().string() + ": " + v.Brief() + note);
  Say(cls.name + " #" + std::to_string(run) + ": " +
      (rec    ? "recovered"
       : safe ? "stopped safely"
              : "NEITHER") +
      " (" + std::to_string(injections) + " injections) — " + v.Brief() + note);
}

}  // namespace

int main(int argc, char** argv) {
  uint64_t seed = 20251214;
  int jobs = 2;
  double scale = 1;
  std::string only, keep, markdown;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--seed")
      seed = std::stoull(next());
    else if (a == "--jobs")
      jobs = std::max(1, std::stoi(next()));
    else if (a == "--only")
      only = "," + next() + ",";
    else if (a == "--scale")
      scale = std::stod(next());
    else if (a == "--keep")
      keep = next();
    else if (a == "--markdown")
      markdown = next();
    else if (a == "--no-block-settle")
      g_block_settle = false;
    else {
      std::fprintf(stderr,
                   "usage: fault_campaign [--seed N] [--jobs J] [--only CLASS,…] [--scale X] [--keep DIR] "
                   "[--markdown FILE] [--no-block-settle]\n");
      return 2;
    }
  }
  const fs::path work = keep.empty() ? e2e::TempDir("campaign") : fs::path(keep);
  fs::create_directories(work);
  std::vector<Class> classes = Classes();
  std::vector<Tally> tallies(classes.size());
  struct Job {
    size_t cls;
    int run;
  };
  std::vector<Job> queue;
  for (size_t c = 0; c < classes.size(); ++c) {
    if (!only.empty() && only.find("," + classes[c].name + ",") == std::string::npos &&
        only.find("," + classes[c].group + ",") == std::string::npos)
      continue;
    const int runs = std::max(1, int(std::lround(classes[c].runs * scale)));
    for (int r = 0; r < runs; ++r) queue.push_back({c, r});
  }
  const bool root = geteuid() == 0;
  std::atomic<size_t> next{0};
  std::mutex mu;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> workers;
  for (int w = 0; w < jobs; ++w)
    workers.emplace_back([&] {
      for (size_t j; (j = next++) < queue.size();) {
        const Class& cls = classes[queue[j].cls];
        if (!root &&
            (cls.kind == Class::kDiskFull || cls.kind == Class::kDiskFullMidRun || cls.kind == Class::kReadOnly))
          continue;
        RunOne(cls, queue[j].run, seed * 1000003 + queue[j].cls * 1000 + uint64_t(queue[j].run), work,
               tallies[queue[j].cls], mu);
      }
    });
  for (auto& w : workers) w.join();
  const double minutes = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 60;

  std::ostringstream table;
  table << "| class | fault | runs | injections | recovered | stopped safely | neither | data lost |\n"
        << "|---|---|---:|---:|---:|---:|---:|---:|\n";
  int lost = 0, neither = 0;
  for (size_t c = 0; c < classes.size(); ++c) {
    const Tally& t = tallies[c];
    if (t.runs == 0) continue;
    table << "| " << classes[c].group << " | " << classes[c].name << ": " << classes[c].what << " | " << t.runs << " | "
          << t.injections << " | " << t.recovered << " | " << t.stopped << " | " << t.other << " | " << t.lost
          << " |\n";
    lost += t.lost;
    neither += t.other;
  }
  char footer[200];
  std::snprintf(footer, sizeof footer, "\nseed %llu, %d jobs, %.1f min wall\n", (unsigned long long)seed, jobs,
                minutes);
  std::cout << table.str() << footer;
  for (size_t c = 0; c < classes.size(); ++c)
    for (const auto& n : tallies[c].notes) std::cout << "  " << n << "\n";
  if (!markdown.empty()) std::ofstream(markdown) << table.str() << footer;
  if (keep.empty()) fs::remove_all(work);
  return lost == 0 && neither == 0 ? 0 : 1;
}
