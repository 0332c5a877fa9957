// A reader per device (BlockReader, SampleBuffer; docs/protocols.md §3): the
// block's stream drained by a thread of its own over a real pseudo-terminal,
// a consumer that stalls, several readers at once, and the losses named on
// the sample after them.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/drivers/block_reader.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/drivers/sample_buffer.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/stream_parser.hpp"

using namespace standcal;
using namespace standcal::drivers;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

// A 40-byte frame, the size of the benchmark's: sync, counter, three int32
// channels, temperature, status, 14 bytes the block uses for other things
// (a gyro's rates, say), CRC-32 at the end.
const char* k40 = R"(kind: block-stream
name: test-40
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

BlockFormat Format40() { return BlockFormat::FromYaml(config::Section::LoadString(k40, "test-40.yaml")); }

// A pty whose master side is the block: written without blocking, so a full
// line drops bytes (counted) as a real one would.
struct Pty {
  int master = -1;
  std::string slave;
  uint64_t bytes_refused = 0;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
    REQUIRE(master >= 0);
    REQUIRE(::grantpt(master) == 0);
    REQUIRE(::unlockpt(master) == 0);
    slave = ::ptsname(master);
  }
  ~Pty() { ::close(master); }
  void Write(const std::vector<uint8_t>& b) {
    size_t done = 0;
    while (done < b.size()) {
      const ssize_t n = ::write(master, b.data() + done, b.size() - done);
      if (n <= 0) break;
      done += size_t(n);
    }
    bytes_refused += b.size() - done;
  }
};

// Streams `n` frames from counter `first` at `rate_hz`, paced by the clock
// in 1 ms batches (as a block's UART would), on its own thread.
class Writer {
 public:
  Writer(Pty& pty, const BlockFormat& f, double rate_hz, uint32_t first, uint32_t n)
      : thread_([&pty, f, rate_hz, first, n, this] {
          SampleEncoder enc(f);
          const auto t0 = Clock::now();
          uint32_t sent = 0;
          std::vector<uint8_t> bytes;
          while (sent < n) {
            const auto ms_due = int64_t(1000.0 * sent / rate_hz) + 1;  // the next 1 ms tick with a frame due
            std::this_thread::sleep_until(t0 + std::chrono::milliseconds(ms_due));
            const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
            const auto due = uint32_t(std::min<double>(n, elapsed * rate_hz));
            bytes.clear();
            for (; sent < due; ++sent) {
              SampleValues v;
              v.counter = first + sent;
              v.counts = {double(sent), -9810000, 2000000};
              v.temperature_c = 25;
              enc.Encode(v, bytes);
            }
            pty.Write(bytes);
          }
          done = true;
        }) {}
  ~Writer() { Join(); }
  void Join() {
    if (thread_.joinable()) thread_.join();
  }
  std::atomic<bool> done{false};

 private:
  std::thread thread_;
};

BlockOptions Options(const std::string& device, double rate_hz) {
  BlockOptions o;
  o.serial.device = device;
  o.transport = TransportKind::kTermios;
  o.format = Format40();
  o.sample_rate_hz = rate_hz;
  return o;
}

// Polls `b` until a sample with counter `last` arrived or `deadline` passes.
std::vector<BlockSample> TakeUntil(AccelerometerBlock& b, uint32_t last, std::vector<BlockSample> got = {},
                                   std::chrono::milliseconds deadline = 5000ms) {
  const auto end = Clock::now() + deadline;
  while ((got.empty() || got.back().counter != last) && Clock::now() < end) {
    const Status s = b.Poll(got, 50ms);
    INFO((s.ok() ? "" : s.error().message));
    REQUIRE(s.ok());
  }
  return got;
}

}  // namespace

TEST_CASE("SampleBuffer: full, it drops the oldest and the next sample carries the gap", "[block_reader]") {
  SampleBuffer buffer(4);
  std::vector<BlockSample> in;
  for (uint32_t c = 0; c < 10; ++c) {
    BlockSample s;
    s.counter = c;
    s.time = Clock::now();
    if (c == 3) s.losses.bad_frames = 1;  // lost on the line before it
    in.push_back(s);
  }
  buffer.Push(in);
  CHECK(in.empty());
  std::vector<BlockSample> out;
  REQUIRE(buffer.Take(out, 0ms) == 4);
  REQUIRE(out.size() == 4);
  CHECK(out.front().counter == 6);
  // Samples 0..5 dropped for space; the bad frame before 3 travels with them.
  CHECK(out.front().losses.overflowed == 6);
  CHECK(out.front().losses.bad_frames == 1);
  for (size_t k = 1; k < out.size(); ++k) CHECK_FALSE(out[k].losses.Any());
  CHECK(buffer.delivered_overflow() == 6);
  CHECK(buffer.high_water() == 4);

  // A discard is not a loss: what is dropped by it is not counted, and
  // samples stamped before it (in flight) are not delivered.
  BlockSample late;
  late.counter = 10;
  late.time = Clock::now();
  buffer.Discard();
  BlockSample fresh;
  fresh.counter = 11;
  fresh.time = Clock::now() + 1ms;
  in = {late, fresh};
  buffer.Push(in);
  out.clear();
  REQUIRE(buffer.Take(out, 0ms) == 1);
  CHECK(out[0].counter == 11);
  CHECK_FALSE(out[0].losses.Any());
  CHECK(buffer.delivered_overflow() == 6);
}

TEST_CASE("SampleBuffer: Take waits for a sample, and not at all once closed", "[block_reader]") {
  SampleBuffer buffer(8);
  std::vector<BlockSample> out;
  std::thread producer([&] {
    std::vector<BlockSample> one(1);
    one[0].counter = 7;
    one[0].time = Clock::now();
    buffer.Push(one);
  });
  REQUIRE(buffer.Take(out, 5000ms) == 1);  // woken by the push, long before the time-out
  producer.join();
  CHECK(out[0].counter == 7);
  buffer.Close();
  const auto t0 = Clock::now();
  CHECK(buffer.Take(out, 5000ms) == 0);
  CHECK(Clock::now() - t0 < 1000ms);
}

TEST_CASE("a reader at 4 kHz with a consumer stalled for 1 s loses nothing: the thread drains the port",
          "[block_reader][pty]") {
  const double rate = 4000;
  const uint32_t n = 6000;  // 1.5 s of the stream
  Pty pty;
  BlockReader reader(std::make_unique<SerialBlock>(Options(pty.slave, rate)), 40000);
  REQUIRE(reader.Open().ok());
  CHECK(reader.running());
  Writer writer(pty, Format40(), rate, 500, n);
  std::vector<BlockSample> got;
  while (got.size() < 400) REQUIRE(reader.Poll(got, 50ms).ok());
  // The consumer is busy elsewhere (a slow turntable reply): 1 s, 4000 samples
  // = 160 kB, far more than the kernel's tty buffer.
  std::this_thread::sleep_for(1000ms);
  got = TakeUntil(reader, 500 + n - 1, std::move(got));
  writer.Join();
  CHECK(pty.bytes_refused == 0);
  REQUIRE(got.size() == n);
  for (size_t k = 0; k < got.size(); ++k) REQUIRE(got[k].counter == 500 + k);
  const StreamStats st = reader.Stats();
  CHECK(st.samples_missing == 0);
  CHECK(st.samples_overflowed == 0);
  CHECK(st.frames_bad_crc == 0);
  CHECK(reader.high_water() >= 3000);  // the stall was buffered, not dropped
  // Stamped on arrival by the reader, not when the consumer came back.
  CHECK(got[1000].time - got[400].time < 400ms);
}

TEST_CASE("a reader whose buffer overflows counts every sample it dropped, on the sample after the gap",
          "[block_reader][pty]") {
  const double rate = 4000;
  const uint32_t n = 6000;
  Pty pty;
  BlockReader reader(std::make_unique<SerialBlock>(Options(pty.slave, rate)), 1024);
  REQUIRE(reader.Open().ok());
  Writer writer(pty, Format40(), rate, 0, n);
  std::vector<BlockSample> got;
  while (got.size() < 200) REQUIRE(reader.Poll(got, 50ms).ok());
  std::this_thread::sleep_for(1000ms);  // the consumer stalls longer than 1024 samples last
  got = TakeUntil(reader, n - 1, std::move(got));
  writer.Join();
  CHECK(pty.bytes_refused == 0);
  // Every sample written is either delivered or accounted for as overflow,
  // exactly at its gap: nothing is lost silently.
  uint64_t overflowed = 0;
  size_t gaps = 0;
  for (size_t k = 1; k < got.size(); ++k) {
    const uint32_t gap = got[k].counter - got[k - 1].counter - 1;
    REQUIRE(gap == got[k].losses.overflowed);
    overflowed += gap;
    gaps += gap > 0;
  }
  CHECK(got.front().counter == 0);
  CHECK(got.back().counter == n - 1);
  CHECK(gaps >= 1);
  CHECK(overflowed >= 2000);
  CHECK(got.size() + overflowed == n);
  const StreamStats st = reader.Stats();
  CHECK(st.samples_overflowed == overflowed);
  CHECK(st.samples_missing == 0);  // the line lost nothing: the host's buffer did
}

TEST_CASE("several readers at once: each block's stream whole, with one consumer stalling", "[block_reader][pty]") {
  const double rate = 4000;
  const uint32_t n = 5000;
  constexpr int kBlocks = 3;
  std::vector<std::unique_ptr<Pty>> ptys;
  std::vector<std::unique_ptr<AccelerometerBlock>> blocks;
  for (int b = 0; b < kBlocks; ++b) {
    ptys.push_back(std::make_unique<Pty>());
    blocks.push_back(MakeBlock(Options(ptys.back()->slave, rate)));  // the factory's reader per device
    REQUIRE(blocks.back()->Open().ok());
  }
  std::vector<std::unique_ptr<Writer>> writers;
  for (int b = 0; b < kBlocks; ++b)
    writers.push_back(std::make_unique<Writer>(*ptys[size_t(b)], Format40(), rate, uint32_t(100000 * b), n));
  std::vector<std::vector<BlockSample>> got(kBlocks);
  // One thread serves all three, and twice attends to something else.
  for (int round = 0; round < 3; ++round) {
    for (int b = 0; b < kBlocks; ++b) REQUIRE(blocks[size_t(b)]->Poll(got[size_t(b)], 10ms).ok());
    std::this_thread::sleep_for(300ms);
  }
  for (int b = 0; b < kBlocks; ++b) {
    got[size_t(b)] = TakeUntil(*blocks[size_t(b)], uint32_t(100000 * b) + n - 1, std::move(got[size_t(b)]));
    writers[size_t(b)]->Join();
    INFO("block " << b);
    CHECK(ptys[size_t(b)]->bytes_refused == 0);
    REQUIRE(got[size_t(b)].size() == n);
    for (size_t k = 0; k < n; ++k) REQUIRE(got[size_t(b)][k].counter == uint32_t(100000 * b) + k);
    CHECK(blocks[size_t(b)]->Stats().samples_missing == 0);
    CHECK(blocks[size_t(b)]->Stats().samples_overflowed == 0);
  }
}

TEST_CASE("a reader passes on the port's failure after the samples before it, and reopens", "[block_reader][pty]") {
  auto pty = std::make_unique<Pty>();
  BlockReader reader(std::make_unique<SerialBlock>(Options(pty->slave, 1000)), 4096);
  REQUIRE(reader.Open().ok());
  { Writer writer(*pty, Format40(), 1000, 0, 50); }
  std::vector<BlockSample> got = TakeUntil(reader, 49);
  CHECK(got.size() == 50);
  pty.reset();  // the other end closes: the port hangs up
  Status s = OkStatus();
  const auto end = Clock::now() + 5s;
  while (s.ok() && Clock::now() < end) s = reader.Poll(got, 50ms);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kIo);
  CHECK_FALSE(reader.running());
  reader.Close();
  CHECK(reader.Poll(got, 0ms).error().code == Error::Code::kNotConnected);
  Pty again;
  BlockReader other(std::make_unique<SerialBlock>(Options(again.slave, 1000)), 4096);
  REQUIRE(other.Open().ok());
  { Writer writer(again, Format40(), 1000, 7, 20); }
  CHECK(TakeUntil(other, 26).size() == 20);
}

TEST_CASE("a frame hit by a bit error is counted, and named on the sample after it", "[block_reader]") {
  const BlockFormat f = Format40();
  SampleEncoder enc(f);
  std::vector<uint8_t> bytes;
  for (uint32_t c = 0; c < 10; ++c) {
    SampleValues v;
    v.counter = c;
    v.counts = {1, 2, 3};
    enc.Encode(v, bytes);
  }
  bytes[4 * 40 + 9] ^= 0x10;  // one bit of frame 4's a1
  bytes[7 * 40 + 1] ^= 0x01;  // one bit of frame 7's sync: the frame is not even found
  StreamParser parser(f);
  std::vector<StreamSample> out;
  parser.Feed(bytes.data(), bytes.size(), out);
  REQUIRE(out.size() == 8);
  CHECK(parser.stats().frames_bad_crc == 1);
  CHECK(parser.stats().samples_missing == 2);
  CHECK(parser.stats().counter_gaps == 2);
  for (const auto& s : out) {
    INFO("counter " << s.counter);
    CHECK(s.losses.bad_frames == (s.counter == 5 ? 1u : 0u));
    CHECK((s.losses.garbage_bytes > 0) == (s.counter == 5 || s.counter == 8));
    CHECK(s.losses.overflowed == 0);
  }
}
