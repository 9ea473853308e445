// A ClientSink for tests without sockets (with the small helpers the server tests share): records
// the JSON texts, the binary frames (with the document version from their header) and the close
// code a client would receive.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "glint/server/session.h"
#include "test_dirs.h"

namespace glint::server {

/// A one-dab red brush stroke at (x, y) on the colour layer of configuration 0.
inline BrushStrokeOp brushAt(double x, double y) {
  BrushStrokeOp op;
  op.points = {{x, y}};
  op.radius = 0.03;
  op.color = {1, 0, 0};
  return op;
}

struct SentFrame {
  int view = 0;
  std::uint64_t version = 0;
  std::vector<std::uint8_t> bytes;  ///< the whole message, header included
};

class RecordingSink : public ClientSink {
 public:
  void sendText(std::shared_ptr<const std::string> text) override {
    std::lock_guard lock(mutex);
    texts.push_back(nlohmann::json::parse(*text));
  }
  void sendFrame(int view, std::shared_ptr<const std::vector<std::uint8_t>> frame) override {
    std::uint64_t version = 0;
    std::memcpy(&version, frame->data() + 8, sizeof version);  // header: documentVersion
    std::lock_guard lock(mutex);
    frames.push_back({view, version, *frame});
  }
  bool frameSlotFree(int) const override { return !slotBusy; }
  void close(int code, std::string) override {
    std::lock_guard lock(mutex);
    closed = code;
  }

  std::vector<nlohmann::json> ofType(const std::string& type) {
    std::lock_guard lock(mutex);
    std::vector<nlohmann::json> out;
    for (const nlohmann::json& t : texts)
      if (t["type"] == type) out.push_back(t);
    return out;
  }
  std::vector<SentFrame> framesOf(std::uint64_t version) {
    std::lock_guard lock(mutex);
    std::vector<SentFrame> out;
    for (const SentFrame& f : frames)
      if (f.version == version) out.push_back(f);
    return out;
  }

  std::mutex mutex;
  std::vector<nlohmann::json> texts;
  std::vector<SentFrame> frames;
  int closed = 0;
  /// True: a frame still waits to be sent (the scheduler draws nothing only for this sink).
  std::atomic<bool> slotBusy{false};
};

}  // namespace glint::server
