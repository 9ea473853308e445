// What a live document's actor (Session) tells the parts that watch it besides its clients'
// own sinks: who joined and left, whom they follow, and each new state of the document. The
// frame service is such a listener; it keeps no membership of its own: a client exists for it
// between the ClientJoined and ClientLeft its document published, and follows whom the document
// said (the session checks the target), so there is one list of clients and followers, the
// session's.
//
// The last two (a version named, a comment resolved) are for pipelines: the webhooks
// (webhooks.h) listen to them; the frame service ignores them.
//
// Events of one document arrive in the order the actor produced them, on the actor's thread
// (or the Hub's, for DocumentForgotten, after the actor has gone quiet). A listener must return
// quickly and never call back into the session.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "glint/core/document.h"

namespace glint::server {

class ClientSink;

namespace events {

/// A client joined; `doc` is the document as committed when it did.
struct ClientJoined {
  std::int64_t client = 0;
  std::weak_ptr<ClientSink> sink;
  std::shared_ptr<const Document> doc;
};

/// A client left (its followers follow nobody now).
struct ClientLeft {
  std::int64_t client = 0;
};

/// A client follows `target` (a client of the same document), or nobody when unset.
struct FollowChanged {
  std::int64_t client = 0;
  std::optional<std::int64_t> target;
};

/// An op was applied and its commit is under way: `doc` may be drawn, never shown before the
/// DocumentCommitted of its version (or dropped when an older version is committed instead:
/// the commit failed and was rolled back).
struct DocumentPending {
  std::shared_ptr<const Document> doc;
  /// The ops applied include a step of a pointer drag (an op message's `drag` id,
  /// docs/protocol.md "Drags"): the document is moving, and its frames take the quality ladder
  /// (frame_service.h).
  bool dragging = false;
};

/// The document as committed. `pixels` is false when nothing visible changed (a rename).
struct DocumentCommitted {
  std::shared_ptr<const Document> doc;
  bool pixels = true;
  /// As DocumentPending's: the version committed is a drag's step.
  bool dragging = false;
};

/// The document left memory (evicted or deleted); its clients have left already.
struct DocumentForgotten {};
/// A version was given a name (stored); what the version-named message carries.
struct VersionNamed {
  std::string name;
  std::uint64_t version = 0;
  std::string author;      ///< the author's public id
  std::string authorName;  ///< their display name
  std::int64_t timeMs = 0;
};
/// A comment was resolved (stored): its id, who resolved it and when.
struct CommentResolved {
  std::int64_t comment = 0;
  std::string author;
  std::string authorName;
  std::int64_t timeMs = 0;
};

}  // namespace events

using DocumentEvent =
    std::variant<events::ClientJoined, events::ClientLeft, events::FollowChanged,
                 events::DocumentPending, events::DocumentCommitted, events::DocumentForgotten,
                 events::VersionNamed, events::CommentResolved>;

/// Subscribes to every live document's events (the Hub hands one listener to each session).
class DocumentListener {
 public:
  virtual ~DocumentListener() = default;
  virtual void onDocumentEvent(const std::string& docId, const DocumentEvent& event) = 0;
};

/// Several listeners as one (the frame service and the webhooks), told in the order given.
class DocumentListeners : public DocumentListener {
 public:
  explicit DocumentListeners(std::vector<DocumentListener*> listeners)
      : listeners_(std::move(listeners)) {}
  void onDocumentEvent(const std::string& docId, const DocumentEvent& event) override {
    for (DocumentListener* l : listeners_)
      if (l) l->onDocumentEvent(docId, event);
  }

 private:
  std::vector<DocumentListener*> listeners_;
};

}  // namespace glint::server
