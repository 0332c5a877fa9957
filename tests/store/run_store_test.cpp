#include <sqlite3.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/config/section.hpp"
#include "standcal/store/run_store.hpp"
#include "standcal/store/sha256.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::checks;
using namespace standcal::store;
using standcal::daemon::testing::TempDir;
namespace fs = std::filesystem;

namespace {

std::vector<PlannedPosition> Plan3() { return {{0, 2, 68}, {1, 90, 178}, {2, 270, 182}}; }

NewRun Run(const std::string& id) {
  NewRun r;
  r.run_id = id;
  r.config_text = "checks:\n  min_samples: 200\n";
  r.software_version = "0.1.0-test";
  r.block_serial = "BLK-0042";
  r.stand = "stand-A";
  return r;
}

MeasuredPosition Position(int index, int attempt, bool passed) {
  MeasuredPosition m;
  m.index = index;
  m.attempt = attempt;
  m.planned_alpha_deg = 90;
  m.planned_beta_deg = 178;
  m.reached_alpha_deg = 90.0001;
  m.reached_beta_deg = 177.9999;
  m.alpha = {90.00011, 1e-5, 2e-7, 1e-7, 30};
  m.beta = {177.99991, 2e-5, kNaN, kNaN, 30};  // NaN must survive the round trip
  for (int p = 0; p < 3; ++p) {
    m.accel[p].kept = {0.1 * (p + 1), 2e-5, 1e-8, 3e-9, 2500};
    m.accel[p].samples_total = 3000;
    m.accel[p].transient_cut_s = 5.0;
    m.accel[p].reliable_interval_found = true;
  }
  m.temperature_mean_c = 25.5;
  m.passed = passed;
  if (!passed) m.failures = {"accelerometer 2: spread 2e-3 > accel_spread_max 1e-3", "alpha: trend\nsecond line"};
  m.started_utc = "2024-05-01T10:00:00.000Z";
  m.finished_utc = "2024-05-01T10:01:00.000Z";
  return m;
}

RunStoreOptions Options(const TempDir& dir) {
  RunStoreOptions o;
  o.data_dir = dir / "runs";
  return o;
}

}  // namespace

TEST_CASE("Sha256Hex matches the FIPS 180-4 test vectors") {
  CHECK(Sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(Sha256Hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(Sha256Hex(std::string(1000000, 'a')) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("RunStore: create writes run, plan, WAL mode - reopen reads them back") {
  TempDir dir;
  Result<RunStore> created = RunStore::Create(Options(dir), Run("run-1"), Plan3());
  REQUIRE(created.ok());
  CHECK(created.value().file() == dir / "runs/run-1/run.sqlite");
  CHECK(fs::exists(created.value().file()));
  {
    // Checked with SQLite itself, not through our API.
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open_v2(created.value().file().c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &st, nullptr);
    REQUIRE(sqlite3_step(st) == SQLITE_ROW);
    CHECK(std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, 0))) == "wal");
    sqlite3_finalize(st);
    sqlite3_close(db);
  }
  Result<RunStore> reopened = RunStore::Open(dir / "runs/run-1");
  REQUIRE(reopened.ok());
  Result<RunMetadata> meta = reopened.value().Metadata();
  REQUIRE(meta.ok());
  CHECK(meta->run_id == "run-1");
  CHECK(meta->block_serial == "BLK-0042");
  CHECK(meta->stand == "stand-A");
  CHECK(meta->software_version == "0.1.0-test");
  CHECK(meta->config_text == Run("x").config_text);
  CHECK(meta->config_hash == Sha256Hex(Run("x").config_text));
  CHECK(meta->state == RunState::kRunning);
  CHECK(meta->created_utc.size() == 24);  // 2024-05-01T10:15:30.123Z
  Result<std::vector<PlannedPosition>> plan = reopened.value().Plan();
  REQUIRE(plan.ok());
  REQUIRE(plan->size() == 3);
  CHECK((*plan)[2].alpha_deg == 270);
  CHECK((*plan)[2].beta_deg == 182);
  CHECK(reopened.value().IntegrityCheck().ok());
}

TEST_CASE("RunStore: positions round-trip - completed and pending follow the checks") {
  TempDir dir;
  Result<RunStore> store = RunStore::Create(Options(dir), Run("run-2"), Plan3());
  REQUIRE(store.ok());
  REQUIRE(store.value().StorePosition(Position(1, 1, false)).ok());
  REQUIRE(store.value().StorePosition(Position(1, 2, true)).ok());
  REQUIRE(store.value().StorePosition(Position(0, 1, true)).ok());

  Result<std::vector<MeasuredPosition>> all = store.value().MeasuredPositions();
  REQUIRE(all.ok());
  REQUIRE(all->size() == 3);
  const MeasuredPosition& failed = (*all)[1];  // ordered by index, attempt: (0,1) (1,1) (1,2)
  CHECK(failed.index == 1);
  CHECK(failed.attempt == 1);
  CHECK_FALSE(failed.passed);
  REQUIRE(failed.failures.size() == 2);
  CHECK(failed.failures[0] == "accelerometer 2: spread 2e-3 > accel_spread_max 1e-3");
  CHECK(failed.failures[1] == "alpha: trend second line");  // one line each
  CHECK(failed.alpha.mean == 90.00011);
  CHECK(failed.alpha.samples == 30);
  CHECK(std::isnan(failed.beta.trend_per_s));
  CHECK(failed.accel[2].kept.mean == Approx(0.3));
  CHECK(failed.accel[2].samples_total == 3000);
  CHECK(failed.accel[1].reliable_interval_found);
  CHECK(failed.temperature_mean_c == 25.5);
  CHECK(failed.finished_utc == "2024-05-01T10:01:00.000Z");

  Result<std::vector<MeasuredPosition>> done = store.value().CompletedPositions();
  REQUIRE(done.ok());
  REQUIRE(done->size() == 2);
  CHECK((*done)[0].index == 0);
  CHECK((*done)[1].index == 1);
  CHECK((*done)[1].attempt == 2);
  CHECK((*done)[1].failures.empty());

  Result<std::vector<PlannedPosition>> pending = store.value().PendingPositions();
  REQUIRE(pending.ok());
  REQUIRE(pending->size() == 1);
  CHECK((*pending)[0].index == 2);
  CHECK(*store.value().AttemptCount(1) == 2);
  CHECK(*store.value().AttemptCount(2) == 0);
}

TEST_CASE("RunStore: a rejected position leaves nothing behind") {
  TempDir dir;
  Result<RunStore> store = RunStore::Create(Options(dir), Run("run-3"), Plan3());
  REQUIRE(store.ok());
  REQUIRE(store.value().StorePosition(Position(0, 1, true)).ok());
  // Same (index, attempt) again: the primary key refuses it.
  Status dup = store.value().StorePosition(Position(0, 1, false));
  CHECK_FALSE(dup.ok());
  // An index not in the plan: the foreign key refuses it, after the
  // measured_position row would have been written — the transaction must roll back.
  Status unknown = store.value().StorePosition(Position(7, 1, true));
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().code == Error::Code::kIo);
  Result<std::vector<MeasuredPosition>> all = store.value().MeasuredPositions();
  REQUIRE(all.ok());
  REQUIRE(all->size() == 1);
  CHECK(all->front().passed);
  CHECK(store.value().IntegrityCheck().ok());
}

TEST_CASE("RunStore: raw samples are stored in the same transaction and read back") {
  TempDir dir;
  Result<RunStore> store = RunStore::Create(Options(dir), Run("run-raw"), Plan3());
  REQUIRE(store.ok());
  PositionSeries raw;
  raw.angle_t_s = {0, 1};
  raw.alpha_deg = {2, 2.0001};
  raw.beta_deg = {68, 68.0001};
  raw.accel_t_s = {0, 0.01, 0.02};
  raw.accel[0] = {0.1, 0.2, 0.3};
  raw.accel[1] = {1.1, 1.2, 1.3};
  raw.accel[2] = {9.8, 9.81, 9.82};
  raw.temperature_c = {25, 25.01, 25.02};
  REQUIRE(store.value().StorePosition(Position(0, 1, true), &raw).ok());
  Result<PositionSeries> back = store.value().RawSamples(0, 1);
  REQUIRE(back.ok());
  CHECK(back->alpha_deg == raw.alpha_deg);
  CHECK(back->accel_t_s == raw.accel_t_s);
  CHECK(back->accel[2] == raw.accel[2]);
  CHECK(back->temperature_c == raw.temperature_c);
  CHECK(store.value().RawSamples(1, 1)->accel_t_s.empty());
}

TEST_CASE("RunStore: state and events are durable across reopen") {
  TempDir dir;
  {
    Result<RunStore> store = RunStore::Create(Options(dir), Run("run-4"), Plan3());
    REQUIRE(store.ok());
    REQUIRE(store.value().AddEvent(EventLevel::kInfo, "started").ok());
    REQUIRE(store.value().AddEvent(EventLevel::kError, "turntable: e-stop").ok());
    REQUIRE(store.value().MarkState(RunState::kFailed, "e-stop at position 2").ok());
  }
  Result<RunStore> store = RunStore::Open(dir / "runs/run-4/run.sqlite");
  REQUIRE(store.ok());
  Result<RunMetadata> meta = store.value().Metadata();
  REQUIRE(meta.ok());
  CHECK(meta->state == RunState::kFailed);
  CHECK(meta->failure_reason == "e-stop at position 2");
  Result<std::vector<StoredEvent>> events = store.value().Events();
  REQUIRE(events.ok());
  REQUIRE(events->size() == 2);
  CHECK((*events)[1].level == EventLevel::kError);
  CHECK((*events)[1].text == "turntable: e-stop");
  CHECK((*events)[0].id < (*events)[1].id);
}

TEST_CASE("RunStore: an existing store is never overwritten") {
  TempDir dir;
  {
    Result<RunStore> store = RunStore::Create(Options(dir), Run("run-5"), Plan3());
    REQUIRE(store.ok());
    REQUIRE(store.value().StorePosition(Position(0, 1, true)).ok());
  }
  Result<RunStore> again = RunStore::Create(Options(dir), Run("run-5"), Plan3());
  REQUIRE_FALSE(again.ok());
  CHECK(again.error().message.find("already exists") != std::string::npos);
  Result<RunStore> store = RunStore::Open(dir / "runs/run-5");
  REQUIRE(store.ok());
  CHECK(store.value().MeasuredPositions()->size() == 1);
}

TEST_CASE("RunStore: Open waits out a lock for busy_timeout_ms and then says locked, not corrupt") {
  TempDir dir;
  { REQUIRE(RunStore::Create(Options(dir), Run("run-lock"), Plan3()).ok()); }
  const fs::path file = dir / "runs/run-lock/run.sqlite";
  // Another connection holds the store exclusively (WAL with exclusive
  // locking mode: no reader gets in until it closes), as WAL recovery after
  // a crash does for a moment.
  sqlite3* holder = nullptr;
  REQUIRE(sqlite3_open_v2(file.c_str(), &holder, SQLITE_OPEN_READWRITE, nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_exec(holder, "PRAGMA locking_mode=EXCLUSIVE; BEGIN EXCLUSIVE; COMMIT;", nullptr, nullptr, nullptr) ==
          SQLITE_OK);
  const auto t0 = std::chrono::steady_clock::now();
  Result<RunStore> locked = RunStore::Open(file.string(), RunStore::Mode::kReadOnly, 300);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE_FALSE(locked.ok());
  INFO(locked.error().message);
  CHECK(locked.error().message.find("locked") != std::string::npos);
  CHECK(locked.error().message.find("corrupt") == std::string::npos);
  // The busy timeout applies to the very first read (a lower bound only:
  // without it the open fails at once).
  CHECK(waited >= 0.25);
  sqlite3_close(holder);
  Result<RunStore> free = RunStore::Open(file.string(), RunStore::Mode::kReadOnly, 300);
  REQUIRE(free.ok());
  CHECK(free.value().Plan()->size() == 3);
}

TEST_CASE("RunStore: corrupt, foreign, empty or missing files are clear errors") {
  TempDir dir;
  fs::create_directories(dir / "runs/garbage");
  {
    std::ofstream f(dir / "runs/garbage/run.sqlite");
    f << std::string(8192, 'x');
  }
  Result<RunStore> garbage = RunStore::Open(dir / "runs/garbage");
  REQUIRE_FALSE(garbage.ok());
  CHECK(garbage.error().message.find("garbage/run.sqlite") != std::string::npos);
  CHECK(fs::file_size(dir / "runs/garbage/run.sqlite") == 8192);  // untouched

  fs::create_directories(dir / "runs/empty");
  { std::ofstream f(dir / "runs/empty/run.sqlite"); }
  Result<RunStore> empty = RunStore::Open(dir / "runs/empty");
  REQUIRE_FALSE(empty.ok());
  CHECK(empty.error().message.find("not a standcal run store") != std::string::npos);

  // A valid SQLite file that is not ours.
  fs::create_directories(dir / "runs/foreign");
  {
    sqlite3* db = nullptr;
    const std::string path = dir / "runs/foreign/run.sqlite";
    REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
    sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  CHECK_FALSE(RunStore::Open(dir / "runs/foreign").ok());

  Result<RunStore> missing = RunStore::Open(dir / "runs/nothing-here");
  REQUIRE_FALSE(missing.ok());
  CHECK_FALSE(fs::exists(dir / "runs/nothing-here/run.sqlite"));  // not created by Open
}

TEST_CASE("RunStore: damage inside the file is reported by Open or IntegrityCheck") {
  TempDir dir;
  std::string file;
  {
    Result<RunStore> store = RunStore::Create(Options(dir), Run("run-6"), Plan3());
    REQUIRE(store.ok());
    file = store.value().file();
    for (int i = 0; i < 40; ++i) REQUIRE(store.value().AddEvent(EventLevel::kInfo, std::string(300, 'e')).ok());
  }
  // Closing the last connection checkpoints the WAL into the main file. Now
  // overwrite the last page (a b-tree page of the event table) entirely,
  // keeping the file header on page 1 intact.
  const auto size = fs::file_size(file);
  REQUIRE(size > 3 * 4096);
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size - 4096));
    const std::string junk(4096, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  Result<RunStore> store = RunStore::Open(file);
  if (store.ok()) {
    Status integrity = store.value().IntegrityCheck();
    CHECK_FALSE(integrity.ok());
  } else {
    CHECK(store.error().message.find(file) != std::string::npos);
  }
}

TEST_CASE("FindUnfinishedRun: newest running or paused run - finished runs are skipped") {
  TempDir dir;
  RunStoreOptions o = Options(dir);
  Result<std::optional<std::string>> none = FindUnfinishedRun(o.data_dir);
  REQUIRE(none.ok());
  CHECK_FALSE(none->has_value());  // data dir does not even exist yet
  {
    Result<RunStore> done = RunStore::Create(o, Run("a-done"), Plan3());
    REQUIRE(done.ok());
    REQUIRE(done.value().MarkState(RunState::kCompleted).ok());
  }
  none = FindUnfinishedRun(o.data_dir);
  REQUIRE(none.ok());
  CHECK_FALSE(none->has_value());
  {
    Result<RunStore> paused = RunStore::Create(o, Run("b-paused"), Plan3());
    REQUIRE(paused.ok());
    REQUIRE(paused.value().MarkState(RunState::kPaused).ok());
  }
  fs::create_directories(o.data_dir + "/not-a-run");  // no run.sqlite: ignored
  Result<std::optional<std::string>> found = FindUnfinishedRun(o.data_dir);
  REQUIRE(found.ok());
  REQUIRE(found->has_value());
  CHECK(**found == o.data_dir + "/b-paused");

  // A damaged run directory must stop the search: resuming or starting over
  // could lose what it holds.
  fs::create_directories(o.data_dir + "/c-broken");
  {
    std::ofstream f(o.data_dir + "/c-broken/run.sqlite");
    f << "not a database at all, definitely not";
  }
  Result<std::optional<std::string>> broken = FindUnfinishedRun(o.data_dir);
  REQUIRE_FALSE(broken.ok());
  CHECK(broken.error().message.find("c-broken") != std::string::npos);
}

TEST_CASE("MakeMeasuredPosition copies the check result") {
  PositionCheckResult checks;
  checks.alpha.mean = 2.0001;
  checks.alpha.count = 12;
  checks.accel[1].cut.kept.mean = -9.8;
  checks.accel[1].cut.kept.count = 2000;
  checks.accel[1].cut.cut_s = 4.5;
  checks.accel[1].cut.found = true;
  checks.accel[1].full.count = 3000;
  checks.passed = false;
  checks.failures = {"x"};
  MeasuredPosition m = MakeMeasuredPosition({3, 2, 68}, 2, {2.0001, 67.9999}, checks, "s", "f");
  CHECK(m.index == 3);
  CHECK(m.attempt == 2);
  CHECK(m.planned_beta_deg == 68);
  CHECK(m.reached_beta_deg == 67.9999);
  CHECK(m.alpha.samples == 12);
  CHECK(m.accel[1].kept.mean == -9.8);
  CHECK(m.accel[1].kept.samples == 2000);
  CHECK(m.accel[1].samples_total == 3000);
  CHECK(m.accel[1].transient_cut_s == 4.5);
  CHECK(m.accel[1].reliable_interval_found);
  CHECK(m.failures == std::vector<std::string>{"x"});
}

TEST_CASE("RunStoreOptions from YAML") {
  auto root = config::Section::LoadString("store:\n  data_dir: /tmp/x\n  store_raw_samples: true\n");
  RunStoreOptions o = RunStoreOptions::FromYaml(root.Child("store"));
  CHECK(o.data_dir == "/tmp/x");
  CHECK(o.store_raw_samples);
  auto bad = config::Section::LoadString("store:\n  dir: /tmp/x\n");
  CHECK_THROWS_AS(RunStoreOptions::FromYaml(bad.Child("store")), config::ConfigError);
}
