#include "standcal/service/queue_requests.hpp"

#include <exception>

#include "standcal/settings/daemon_config.hpp"

namespace standcal::service {

namespace {

std::string Key(int k, const char* field) { return "item" + std::to_string(k) + "_" + field; }

const control::JsonValue* Field(const control::FlatJsonObject& o, const std::string& key,
                                control::JsonValue::Type type) {
  const control::JsonValue* v = o.Find(key);
  return v && v->type == type ? v : nullptr;
}
std::string TextOf(const control::FlatJsonObject& o, const std::string& key) {
  const control::JsonValue* v = Field(o, key, control::JsonValue::Type::kString);
  return v ? v->string : "";
}
int64_t NumberOf(const control::FlatJsonObject& o, const std::string& key) {
  const control::JsonValue* v = Field(o, key, control::JsonValue::Type::kNumber);
  return v ? static_cast<int64_t>(v->number) : 0;
}

}  // namespace

std::string ValidateByLoading(const std::string& path) {
  try {
    (void)settings::LoadDaemonConfig(path);
    return "";
  } catch (const config::ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return path + ": " + e.what();
  }
}

QueueRequestHandler::QueueRequestHandler(LockedRunQueue& queue, control::CommandQueue& run_commands,
                                         ConfigValidator validate)
    : queue_(queue), run_commands_(run_commands), validate_(std::move(validate)) {}

std::optional<std::string> QueueRequestHandler::Handle(const control::ControlRequest& r,
                                                       const control::PeerCredentials& peer) {
  switch (r.kind) {
    case control::ControlCommandKind::kSubmit:
      return Submit(r);
    case control::ControlCommandKind::kQueue:
      return List();
    case control::ControlCommandKind::kCancel:
      return Cancel(r, peer);
    case control::ControlCommandKind::kQueuePause:
      return SetPaused(true, r.reason);
    case control::ControlCommandKind::kQueueResume:
      return SetPaused(false, "");
    case control::ControlCommandKind::kStatus:
      return std::nullopt;
    case control::ControlCommandKind::kPause:
    case control::ControlCommandKind::kResume:
    case control::ControlCommandKind::kAbort:
    case control::ControlCommandKind::kReport:
      break;
  }
  // A run command: only while an item runs (then the run handles it).
  auto running = queue_.With([](store::RunQueue& q) { return q.Running(); });
  if (!running) return control::FormatErrorReply(running.error().message);
  if (*running) return std::nullopt;
  return control::FormatErrorReply(std::string(ToString(r.kind)) +
                                   ": no run in progress (the queue is idle; `standcal queue` lists it)");
}

std::string QueueRequestHandler::Submit(const control::ControlRequest& r) {
  // Loaded now, so a bad file is refused while the operator is there, with
  // the loader's message; it is loaded again when its turn comes.
  if (std::string why = validate_(r.config_path); !why.empty())
    return control::FormatErrorReply("submit refused: configuration error: " + why);
  auto ids = queue_.With([&](store::RunQueue& q) { return q.Submit(r.config_path, r.repeat); });
  if (!ids) return control::FormatErrorReply("submit: " + ids.error().message);
  queue_.Changed();
  control::FlatJsonWriter w;
  w.Add("ok", true).Add("cmd", "submit").Add("config", r.config_path).Add("repeat", r.repeat);
  w.Add("first_id", ids->front()).Add("last_id", ids->back());
  return w.str();
}

std::string QueueRequestHandler::List() {
  auto listed =
      queue_.With([](store::RunQueue& q) -> Result<std::pair<std::vector<store::QueueItem>, store::QueueFlags>> {
        auto items = q.List();
        if (!items) return items.error();
        auto flags = q.Flags();
        if (!flags) return flags.error();
        return std::make_pair(std::move(items).value(), flags.value());
      });
  if (!listed) return control::FormatErrorReply("queue: " + listed.error().message);
  return FormatQueueReply(listed->first, listed->second);
}

std::string QueueRequestHandler::Cancel(const control::ControlRequest& r, const control::PeerCredentials& peer) {
  // Under the queue's lock: the loop starts the next item (and clears a
  // stale abort) under the same lock, so this abort reaches the item found
  // running here.
  auto state = queue_.With([&](store::RunQueue& q) -> Result<store::QueueItemState> {
    auto s = q.Cancel(r.item_id, "cancelled before it started");
    if (s && *s == store::QueueItemState::kRunning) {
      control::ControlCommand abort;
      abort.kind = control::ControlCommandKind::kAbort;
      abort.reason = "cancelled";
      abort.peer_uid = peer.uid;
      abort.peer_pid = peer.pid;
      abort.received = std::chrono::steady_clock::now();
      if (!run_commands_.Push(std::move(abort)))
        return MakeError(Error::Code::kInvalidArgument, "busy: too many commands waiting for the run loop");
    }
    return s;
  });
  if (!state) return control::FormatErrorReply("cancel: " + state.error().message);
  queue_.Changed();
  control::FlatJsonWriter w;
  w.Add("ok", true).Add("cmd", "cancel").Add("id", r.item_id);
  w.Add("was", ToString(*state)).Add("now", *state == store::QueueItemState::kRunning ? "aborting" : "cancelled");
  return w.str();
}

std::string QueueRequestHandler::SetPaused(bool paused, const std::string& reason) {
  auto st = queue_.With(
      [&](store::RunQueue& q) { return q.SetPaused(paused, reason.empty() && paused ? "by the operator" : reason); });
  if (!st) return control::FormatErrorReply(st.error().message);
  queue_.Changed();
  return control::FlatJsonWriter()
      .Add("ok", true)
      .Add("cmd", paused ? "queue_pause" : "queue_resume")
      .Add("paused", paused)
      .str();
}

std::string FormatQueueReply(const std::vector<store::QueueItem>& items, const store::QueueFlags& flags) {
  int pending = 0, finished = 0;
  for (const store::QueueItem& q : items) {
    pending += q.state == store::QueueItemState::kPending;
    finished += store::IsFinished(q.state);
  }
  control::FlatJsonWriter w;
  w.Add("ok", true).Add("cmd", "queue").Add("paused", flags.paused).Add("pause_reason", flags.pause_reason);
  w.Add("pending", pending);
  // The latest finished, everything running, the earliest pending; id order.
  std::vector<const store::QueueItem*> shown;
  int finished_seen = 0, pending_seen = 0;
  for (const store::QueueItem& q : items) {
    if (store::IsFinished(q.state) && ++finished_seen <= finished - kQueueListMaxFinished) continue;
    if (q.state == store::QueueItemState::kPending && ++pending_seen > kQueueListMaxPending) continue;
    shown.push_back(&q);
  }
  w.Add("items", static_cast<int>(shown.size()));
  for (std::size_t i = 0; i < shown.size(); ++i) {
    const store::QueueItem& q = *shown[i];
    const int k = static_cast<int>(i) + 1;
    w.Add(Key(k, "id"), q.id).Add(Key(k, "state"), ToString(q.state)).Add(Key(k, "config"), q.config_path);
    w.Add(Key(k, "repeat_index"), q.repeat_index).Add(Key(k, "repeat_total"), q.repeat_total);
    w.Add(Key(k, "run_id"), q.run_id).Add(Key(k, "submitted_utc"), q.submitted_utc);
    w.Add(Key(k, "started_utc"), q.started_utc).Add(Key(k, "ended_utc"), q.ended_utc).Add(Key(k, "reason"), q.reason);
  }
  w.Add("pending_omitted", std::max(0, pending - kQueueListMaxPending));
  w.Add("finished_omitted", std::max(0, finished - kQueueListMaxFinished));
  return w.str();
}

Result<QueueListing> ParseQueueReply(const control::FlatJsonObject& o) {
  QueueListing l;
  const control::JsonValue* n = Field(o, "items", control::JsonValue::Type::kNumber);
  const control::JsonValue* paused = Field(o, "paused", control::JsonValue::Type::kBool);
  if (!n || !paused) return MakeError(Error::Code::kProtocol, "not a queue reply (no \"items\" / \"paused\")");
  l.flags.paused = paused->boolean;
  l.flags.pause_reason = TextOf(o, "pause_reason");
  l.pending = static_cast<int>(NumberOf(o, "pending"));
  l.pending_omitted = static_cast<int>(NumberOf(o, "pending_omitted"));
  l.finished_omitted = static_cast<int>(NumberOf(o, "finished_omitted"));
  for (int k = 1; k <= static_cast<int>(n->number); ++k) {
    store::QueueItem q;
    q.id = NumberOf(o, Key(k, "id"));
    auto state = store::QueueItemStateFromString(TextOf(o, Key(k, "state")));
    if (q.id == 0 || !state)
      return MakeError(Error::Code::kProtocol, "queue reply: item " + std::to_string(k) + " lacks an id or a state");
    q.state = *state;
    q.config_path = TextOf(o, Key(k, "config"));
    q.repeat_index = static_cast<int>(NumberOf(o, Key(k, "repeat_index")));
    q.repeat_total = static_cast<int>(NumberOf(o, Key(k, "repeat_total")));
    q.run_id = TextOf(o, Key(k, "run_id"));
    q.submitted_utc = TextOf(o, Key(k, "submitted_utc"));
    q.started_utc = TextOf(o, Key(k, "started_utc"));
    q.ended_utc = TextOf(o, Key(k, "ended_utc"));
    q.reason = TextOf(o, Key(k, "reason"));
    l.items.push_back(std::move(q));
  }
  return l;
}

}  // namespace standcal::service
