#include "standcal/drivers/command_link.hpp"

#include <algorithm>

#include "standcal/drivers/command_template.hpp"

namespace standcal::drivers {

using Clock = std::chrono::steady_clock;

CommandLink::CommandLink(std::unique_ptr<ByteTransport> transport, std::string send_terminator,
                         std::string reply_terminator, size_t max_reply_bytes)
    : transport_(std::move(transport)),
      send_term_(std::move(send_terminator)),
      reply_term_(std::move(reply_terminator)),
      max_reply_(max_reply_bytes) {}

void CommandLink::Close() {
  transport_->Close();
  pending_.clear();
}

void CommandLink::Drain(std::chrono::milliseconds quiet, std::chrono::milliseconds limit) {
  stale_bytes_ += pending_.size();
  pending_.clear();
  if (!transport_->IsOpen()) return;
  const auto end = Clock::now() + limit;
  uint8_t sink[512];
  while (Clock::now() < end) {
    auto r = transport_->Read(sink, sizeof sink, quiet);
    if (!r.ok() || *r == 0) return;
    stale_bytes_ += *r;
  }
}

Status CommandLink::DiscardUnasked() {
  // Anything already here was not asked for by this request.
  uint8_t buf[512];
  stale_bytes_ += pending_.size();
  pending_.clear();
  while (true) {
    auto r = transport_->Read(buf, sizeof buf, std::chrono::milliseconds(0));
    if (!r.ok()) return r.error();
    if (*r == 0) return OkStatus();
    stale_bytes_ += *r;
  }
}

Status CommandLink::Send(const std::string& request, bool terminate, std::chrono::milliseconds timeout) {
  if (!transport_->IsOpen()) return MakeError(Error::Code::kNotConnected, Describe() + " is not open");
  if (auto s = DiscardUnasked(); !s.ok()) return s;
  const std::string out = terminate ? request + send_term_ : request;
  return transport_->Write(reinterpret_cast<const uint8_t*>(out.data()), out.size(), timeout);
}

Result<std::string> CommandLink::Transact(const std::string& request, std::chrono::milliseconds timeout) {
  if (auto s = Send(request, true, timeout); !s.ok()) return s.error();
  return ReadLine(request, Clock::now() + timeout, timeout, {});
}

Result<std::string> CommandLink::ReadLine(const std::string& request, Clock::time_point deadline,
                                          std::chrono::milliseconds timeout, const std::function<bool()>& interrupted) {
  std::string line = std::move(pending_);
  pending_.clear();
  size_t scanned = 0;
  uint8_t buf[512];
  while (true) {
    const size_t at = line.find(reply_term_, scanned > reply_term_.size() ? scanned - reply_term_.size() : 0);
    if (at != std::string::npos) {
      pending_ = line.substr(at + reply_term_.size());
      line.resize(at);
      return line;
    }
    scanned = line.size();
    if (line.size() > max_reply_ + reply_term_.size())
      return MakeError(Error::Code::kProtocol, Describe() + ": reply to '" + ShowBytes(request) + "' longer than " +
                                                   std::to_string(max_reply_) + " bytes without a terminator: '" +
                                                   ShowBytes(line) + "'");
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0)
      return MakeError(Error::Code::kTimeout,
                       Describe() + ": no reply to '" + ShowBytes(request) + "' within " +
                           std::to_string(timeout.count()) + " ms" +
                           (line.empty() ? "" : " (got '" + ShowBytes(line) + "' without the terminator)"));
    if (interrupted && interrupted())
      return MakeError(Error::Code::kCancelled,
                       Describe() + ": waiting for the reply to '" + ShowBytes(request) + "' was interrupted");
    const auto slice = interrupted ? std::min(left, std::chrono::milliseconds(50)) : left;
    auto r = transport_->Read(buf, sizeof buf, slice);
    if (!r.ok()) return r.error();
    line.append(reinterpret_cast<const char*>(buf), *r);
  }
}

}  // namespace standcal::drivers
