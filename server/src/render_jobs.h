// Render jobs (POST /api/jobs): a review render (turntable, contact sheet, compare, still) asked
// for now and collected later, so that a pipeline's long render holds no HTTP connection or
// worker while it is drawn. A job is the GET it stands for, run later on the jobs' own thread by
// the same route code, its answer kept until collected (docs/protocol.md, "Jobs").
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace glint::server {

struct RenderJob {
  enum class State { Queued, Running, Done, Failed };
  std::string id;      ///< 32 random base64url characters (tokens.h randomToken)
  std::string target;  ///< the GET it runs, path and query
  std::string token;   ///< the submitter's token, the one that may read the job
  State state = State::Queued;
  int httpStatus = 0;                          ///< the GET's status once run
  std::string contentType;                     ///< its Content-Type
  std::map<std::string, std::string> headers;  ///< its X-Glint-* headers
  std::shared_ptr<const std::string> body;     ///< its body
  std::int64_t createdMs = 0, finishedMs = 0;
};

const char* jobStateName(RenderJob::State state);

/// The jobs of one server: at most kMaxUnfinishedPerToken queued or running per token, at most
/// kMaxKept finished ones and maxKeptBytes (kMaxKeptBytes) of their answers kept (the oldest
/// finished go first; the newest is kept whatever its size).
class RenderJobs {
 public:
  static constexpr int kMaxUnfinishedPerToken = 4;
  static constexpr std::size_t kMaxKept = 64;
  static constexpr std::size_t kMaxKeptBytes = std::size_t{256} << 20;

  RenderJobs() : RenderJobs(kMaxKeptBytes) {}
  explicit RenderJobs(std::size_t maxKeptBytes) : maxKeptBytes_(maxKeptBytes) {}

  /// A new queued job, or nullopt when the token has kMaxUnfinishedPerToken unfinished.
  std::optional<RenderJob> add(std::string id, std::string target, std::string token,
                               std::int64_t nowMs) {
    std::lock_guard lock(mutex_);
    int unfinished = 0;
    for (const auto& [_, job] : jobs_)
      unfinished += job.token == token && (job.state == RenderJob::State::Queued ||
                                           job.state == RenderJob::State::Running);
    if (unfinished >= kMaxUnfinishedPerToken) return std::nullopt;
    RenderJob job;
    job.id = id;
    job.target = std::move(target);
    job.token = std::move(token);
    job.createdMs = nowMs;
    jobs_[id] = job;
    return job;
  }

  std::optional<RenderJob> find(const std::string& id) const {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return std::nullopt;
    return it->second;
  }

  void start(const std::string& id) {
    std::lock_guard lock(mutex_);
    if (const auto it = jobs_.find(id); it != jobs_.end())
      it->second.state = RenderJob::State::Running;
  }

  /// Records the GET's answer; a job is Done on a 2xx answer and Failed otherwise.
  void finish(const std::string& id, int status, std::string contentType,
              std::map<std::string, std::string> headers, std::shared_ptr<const std::string> body,
              std::int64_t nowMs) {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return;
    RenderJob& job = it->second;
    job.state = status >= 200 && status < 300 ? RenderJob::State::Done : RenderJob::State::Failed;
    job.httpStatus = status;
    job.contentType = std::move(contentType);
    job.headers = std::move(headers);
    job.body = std::move(body);
    job.finishedMs = nowMs;
    keptBytes_ += job.body ? job.body->size() : 0;
    finished_.push_back(id);
    while (finished_.size() > kMaxKept || (finished_.size() > 1 && keptBytes_ > maxKeptBytes_)) {
      const auto oldest = jobs_.find(finished_.front());
      if (oldest->second.body) keptBytes_ -= oldest->second.body->size();
      jobs_.erase(oldest);
      finished_.pop_front();
    }
  }

  /// Bytes of the finished jobs' answers kept.
  std::size_t keptBytes() const {
    std::lock_guard lock(mutex_);
    return keptBytes_;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, RenderJob> jobs_;
  std::deque<std::string> finished_;  // oldest first
  std::size_t keptBytes_ = 0;
  const std::size_t maxKeptBytes_;
};

inline const char* jobStateName(RenderJob::State state) {
  switch (state) {
    case RenderJob::State::Queued:
      return "queued";
    case RenderJob::State::Running:
      return "running";
    case RenderJob::State::Done:
      return "done";
    case RenderJob::State::Failed:
      return "failed";
  }
  return "?";
}

}  // namespace glint::server
