// The store's blobs (texels stored once by hash, compressed), its log of results (effects) and
// the loader that applies them, its migration of a first-schema database, and reads of the
// log's metadata that leave the payloads on disk.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/core/memory.h"
#include "glint/core/ops.h"
#include "glint/protocol/base64.h"
#include "glint/protocol/codec.h"
#include "glint/renderer/image.h"
#include "glint/server/blob_codec.h"
#include "glint/server/blob_text.h"
#include "glint/server/document_load.h"
#include "glint/server/exports.h"
#include "glint/server/store.h"

#include "test_dirs.h"
#include "test_stores.h"

namespace glint::server {
namespace {

using Clock = std::chrono::steady_clock;

std::string freshDir(const std::string& name) {
  return freshTestDir("blobs-" + name);
}

std::unique_ptr<Store> openStore(const std::string& dir) {
  Result<std::unique_ptr<Store>> store = Store::open(dir);
  EXPECT_TRUE(store.ok()) << store.error();
  return store ? std::move(store.value()) : nullptr;
}

using BlobStoreSuite = StoreTest;
using LoadDocumentSuite = StoreTest;

DocumentRecord record(const std::string& id, std::uint64_t version = 0) {
  return {id, "name " + id, "edit-" + id, "view-" + id, version, 0, 0};
}

std::string dump(const Op& op) {
  return protocol::dumpJson(protocol::encodeOp(op));
}
std::string dump(const Document& doc) {
  return protocol::dumpJson(protocol::encodeDocument(doc));
}

/// Deterministic noise in [0, 1): a 64-bit LCG's high bits.
struct Noise {
  std::uint64_t state;
  explicit Noise(std::uint64_t seed) : state(seed * 2862933555777941757ull + 3037000493ull) {}
  float next() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>(state >> 40) / static_cast<float>(1u << 24);
  }
};

std::vector<float> noiseFloats(std::size_t count, std::uint64_t seed) {
  Noise noise(seed);
  std::vector<float> out(count);
  for (float& v : out) v = noise.next();
  return out;
}

/// Bytes in MB (10^6), for printing.
double mb(std::size_t bytes) {
  return static_cast<double>(bytes) / 1e6;
}

std::vector<std::uint8_t> bytesOf(const std::vector<float>& values) {
  std::vector<std::uint8_t> out(values.size() * sizeof(float));
  std::memcpy(out.data(), values.data(), out.size());
  return out;
}

/// An op's JSON with one large base64 payload (the store does not judge the text).
std::string payloadJson(const std::string& kind, const std::vector<float>& values) {
  return R"({"kind":")" + kind + R"(","pixels":")" + protocol::encodeFloats(values) + R"("})";
}

/// The bytes this process has read through read(2)/pread(2) so far (Linux /proc/self/io).
std::uint64_t bytesRead() {
  std::ifstream io("/proc/self/io");
  std::string key;
  std::uint64_t value = 0;
  while (io >> key >> value)
    if (key == "rchar:") return value;
  return 0;
}

/// A document whose layers are `side` x `side` and uniform.
Document documentWithLayers(int side) {
  Document doc = makeDefaultDocument();
  doc.highlight.layerSize = side;
  for (Configuration& c : doc.highlight.configs) {
    c.color = ColorLayer(side, side, glm::vec3(0.2f, 0.3f, 0.4f));
    c.intensity = IntensityLayer(side, side, 0.5f);
  }
  return doc;
}

/// What an imported photograph becomes on its way into a layer: a `side` x `side` 8-bit sRGB
/// picture (smooth colour fields, hard-edged shapes, sensor noise of a few levels), decoded to
/// linear light and area-averaged to the layer, as the server's import does (rest_server.cpp:
/// toLinear via readImage, resizeImage, layerFromImage).
SetLayerOp importedLayer(int side, int layerSide) {
  renderer::ImageRgba8 image;
  image.width = image.height = side;
  image.pixels.resize(static_cast<std::size_t>(side) * side * 4);
  Noise noise(11);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const double fx = static_cast<double>(x) / side;
      const double fy = static_cast<double>(y) / side;
      std::uint8_t* p = &image.pixels[(static_cast<std::size_t>(y) * side + x) * 4];
      for (int c = 0; c < 3; ++c) {
        double v = 0.5 + 0.3 * std::sin(6.28 * (1.3 * fx + 0.2 * c)) * std::cos(5.0 * fy) +
                   0.1 * std::sin(40.0 * fx * fy + c);
        if ((fx - 0.6) * (fx - 0.6) + (fy - 0.4) * (fy - 0.4) < 0.04) v = 0.9 - 0.1 * c;
        if (fx > 0.1 && fx < 0.3 && fy > 0.6 && fy < 0.9) v = 0.15 + 0.05 * c;
        const double level = v * 255 + (noise.next() + noise.next() - 1) * 4;
        p[c] = static_cast<std::uint8_t>(std::clamp(level, 0.0, 255.0));
      }
      p[3] = 255;
    }
  Result<renderer::ImageRgbaF> sized =
      renderer::resizeImage(renderer::toLinear(image), layerSide, layerSide);
  EXPECT_TRUE(sized.ok());
  Result<SetLayerOp> op = layerFromImage(sized.value(), 0, LayerKind::Color);
  EXPECT_TRUE(op.ok());
  return op.value();
}

LogEntry logRow(std::uint64_t version, const Op& op, const Op& inverse, const Op& effect) {
  LogEntry e;
  e.version = version;
  e.author = "id-ann";
  e.authorName = "Ann";
  e.clientSeq = static_cast<std::int64_t>(version);
  e.op = dump(op);
  e.inverse = dump(inverse);
  e.effect = dump(effect);
  e.footprint = R"({"curves":true})";
  return e;
}

/// Applies `op` to `doc` and returns its log row (op, inverse and effect as the session writes
/// them).
LogEntry applyAndLog(Document& doc, const Op& op, const FitOptions& fit = {}) {
  Result<AppliedOp> applied = applyOp(doc, op, fit);
  EXPECT_TRUE(applied.ok()) << applied.error();
  return logRow(doc.version, op, applied->inverse, effectOf(doc, op, applied->inverse));
}

// ---- the text scanner ----------------------------------------------------------------------

TEST(BlobText, CutsLongCanonicalBase64ValuesOnlyAndPutsThemBack) {
  const std::string big = protocol::encodeFloats(noiseFloats(400, 1));  // 2,136 characters
  const std::string small = protocol::encodeFloats(noiseFloats(10, 2));
  // Not canonical: the last character's unused bits are not zero ('B' is 000001).
  std::string loose = big;
  loose[loose.size() - 3] = 'B';
  loose.replace(loose.size() - 2, 2, "==");
  const std::string text = R"({")" + big + R"(":1,"a":")" + big + R"(","b":[")" + small + R"(",")" +
                           big + R"("],"c":")" + loose + R"(","d":"x\")" + big + R"("})";
  std::vector<blob::CutBlob> blobs;
  const std::string cut = blob::cutBlobs(text, blobs);
  ASSERT_EQ(blobs.size(), 1u);  // "a" and the array's second member, the same bytes
  EXPECT_EQ(blobs[0].bytes, bytesOf(noiseFloats(400, 1)));
  EXPECT_EQ(blobs[0].hash, blob::sha256(blobs[0].bytes));
  const std::string ref = blob::blobRefText(blobs[0].hash, 1600);
  // The key, the short string, the non-canonical one and the escaped one stay as they are.
  EXPECT_EQ(cut, R"({")" + big + R"(":1,"a":)" + ref + R"(,"b":[")" + small + R"(",)" + ref +
                     R"(],"c":")" + loose + R"(","d":"x\")" + big + R"("})");
  const std::vector<blob::BlobRef> refs = blob::findBlobRefs(cut);
  ASSERT_EQ(refs.size(), 2u);
  EXPECT_EQ(cut.substr(refs[0].begin, refs[0].end - refs[0].begin), ref);
  EXPECT_EQ(refs[1].bytes, 1600u);
  // A reference's characters inside a string are not a reference.
  EXPECT_TRUE(blob::findBlobRefs(protocol::dumpJson(nlohmann::json{{"s", ref}})).empty());
  // The codec's own base64 is the protocol's, both ways.
  std::vector<std::uint8_t> decoded;
  for (std::size_t n : {0u, 1u, 2u, 3u, 4u, 5u, 1600u}) {
    const std::vector<std::uint8_t> bytes(blobs[0].bytes.begin(), blobs[0].bytes.begin() + n);
    EXPECT_EQ(blob::encodeBase64(bytes), protocol::encodeBase64(bytes));
    ASSERT_TRUE(blob::decodeBase64(blob::encodeBase64(bytes), decoded));
    EXPECT_EQ(decoded, bytes);
  }
  EXPECT_FALSE(blob::decodeBase64(loose, decoded));
  EXPECT_FALSE(blob::decodeBase64("AAA", decoded));
  EXPECT_FALSE(blob::decodeBase64("A===", decoded));
  EXPECT_FALSE(blob::decodeBase64("AA=A", decoded));
}

TEST(BlobCodec, EveryCodecGivesBackTheBytes) {
  std::vector<std::uint8_t> bytes = bytesOf(noiseFloats(10001, 3));
  bytes.push_back(7);  // not a whole number of floats
  for (blob::Codec codec : {blob::Codec::Raw, blob::Codec::Zstd, blob::Codec::ZstdShuffle,
                            blob::Codec::Zlib, blob::Codec::ZlibShuffle}) {
    const std::vector<std::uint8_t> packed = blob::compress(bytes, codec, 3);
    std::optional<std::vector<std::uint8_t>> back = blob::decompress(packed, codec, bytes.size());
    ASSERT_TRUE(back) << blob::codecName(codec);
    EXPECT_EQ(*back, bytes) << blob::codecName(codec);
    EXPECT_FALSE(blob::decompress(packed, codec, bytes.size() + 1)) << blob::codecName(codec);
  }
  EXPECT_EQ(blob::unshuffle4(blob::shuffle4(bytes)), bytes);
  EXPECT_EQ(blob::toHex(blob::sha256({})),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(blob::fromHex(blob::toHex(blob::sha256(bytes))), blob::sha256(bytes));
}

/// The 16 x 16 tiles of a row-major layer with `channels` floats per texel, as paint ops' inverses
/// and effects carry them.
std::vector<std::vector<std::uint8_t>> tilesOf(const std::vector<float>& layer, int side,
                                               int channels) {
  std::vector<std::vector<std::uint8_t>> out;
  for (int ty = 0; ty < side / kTileSize; ++ty)
    for (int tx = 0; tx < side / kTileSize; ++tx) {
      std::vector<float> tile;
      for (int y = 0; y < kTileSize; ++y)
        for (int x = 0; x < kTileSize; ++x)
          for (int c = 0; c < channels; ++c)
            tile.push_back(
                layer[((static_cast<std::size_t>(ty) * kTileSize + y) * side + tx * kTileSize + x) *
                          channels +
                      c]);
      out.push_back(bytesOf(tile));
    }
  return out;
}

// The measurements of docs/storage.md (run with --gtest_also_run_disabled_tests): each codec's
// ratio and speed on the payloads the store keeps, whole layers and their tiles. Speeds are the
// best of five runs.
TEST(BlobCodec, DISABLED_MeasureCodecs) {
  constexpr int kSide = 1024;
  const SetLayerOp imported = importedLayer(4000, kSide);
  std::vector<float> grey(static_cast<std::size_t>(kSide) * kSide);
  for (std::size_t i = 0; i < grey.size(); ++i)
    grey[i] = 0.2126f * imported.pixels[3 * i] + 0.7152f * imported.pixels[3 * i + 1] +
              0.0722f * imported.pixels[3 * i + 2];
  Document doc = documentWithLayers(kSide);
  for (int i = 0; i < 40; ++i) {  // soft brush stamps on a uniform layer
    Noise noise(100 + i);
    BrushStrokeOp brush;
    brush.points = {{noise.next(), noise.next()}, {noise.next(), noise.next()}};
    brush.radius = 0.02 + 0.05 * noise.next();
    brush.color = {noise.next(), noise.next(), noise.next()};
    brush.opacity = 0.8;
    ASSERT_TRUE(applyOp(doc, brush).ok());
  }
  std::vector<float> painted;
  for (const ColorTexel& t : std::as_const(doc.highlight.configs[0].color).texels()) {
    painted.push_back(t.r);
    painted.push_back(t.g);
    painted.push_back(t.b);
  }
  const std::vector<std::pair<std::string, std::vector<std::vector<std::uint8_t>>>> sets = {
      {"imported 4000^2 picture, 1024^2 colour layer", {bytesOf(imported.pixels)}},
      {"  the same as 16x16 tiles", tilesOf(imported.pixels, kSide, 3)},
      {"imported, 1024^2 intensity layer", {bytesOf(grey)}},
      {"  the same as 16x16 tiles", tilesOf(grey, kSide, 1)},
      {"painted: 40 soft strokes on a uniform colour layer", {bytesOf(painted)}},
      {"  the same as 16x16 tiles", tilesOf(painted, kSide, 3)},
      {"uniform noise in [0, 1), 1024^2 x 3", {bytesOf(noiseFloats(3u << 20, 1))}}};
  struct Choice {
    blob::Codec codec;
    int level;
  };
  const Choice choices[] = {{blob::Codec::Zlib, 1},        {blob::Codec::Zlib, 6},
                            {blob::Codec::ZlibShuffle, 1}, {blob::Codec::ZlibShuffle, 6},
                            {blob::Codec::Zstd, 1},        {blob::Codec::Zstd, 3},
                            {blob::Codec::Zstd, 9},        {blob::Codec::ZstdShuffle, 1},
                            {blob::Codec::ZstdShuffle, 3}, {blob::Codec::ZstdShuffle, 9}};
  for (const auto& [name, blobs] : sets) {
    std::size_t raw = 0;
    for (const auto& b : blobs) raw += b.size();
    double hash = 1e9;
    for (int run = 0; run < 5; ++run) {
      auto t0 = Clock::now();
      for (const auto& b : blobs) (void)blob::sha256(b);
      hash = std::min(hash, std::chrono::duration<double>(Clock::now() - t0).count());
    }
    std::printf("\n%s: %zu blob(s), %.2f MB, SHA-256 at %.0f MB/s\n", name.c_str(), blobs.size(),
                mb(raw), mb(raw) / hash);
    for (const Choice& c : choices) {
      double pack = 1e9, unpack = 1e9;
      std::size_t stored = 0;
      for (int run = 0; run < 5; ++run) {
        std::vector<std::vector<std::uint8_t>> packed;
        auto t0 = Clock::now();
        for (const auto& b : blobs) packed.push_back(blob::compress(b, c.codec, c.level));
        auto t1 = Clock::now();
        stored = 0;
        for (std::size_t i = 0; i < blobs.size(); ++i) {
          ASSERT_EQ(blob::decompress(packed[i], c.codec, blobs[i].size()), blobs[i]);
          stored += packed[i].size();
        }
        auto t2 = Clock::now();
        pack = std::min(pack, std::chrono::duration<double>(t1 - t0).count());
        unpack = std::min(unpack, std::chrono::duration<double>(t2 - t1).count());
      }
      std::printf("  %-13s %d  ratio %5.3f  pack %5.0f MB/s  unpack %5.0f MB/s\n",
                  blob::codecName(c.codec), c.level, mb(raw) / mb(stored), mb(raw) / pack,
                  mb(raw) / unpack);
    }
  }
}

// ---- blobs in the store -------------------------------------------------------------------

TEST_P(BlobStoreSuite, RoundTripsEveryFloatBitForBit) {
  // Signed zeros, denormals, the extremes, infinities and NaNs with payloads: the store keeps
  // bytes, whatever they mean.
  std::vector<float> values = noiseFloats(3000, 4);
  const float special[] = {-0.0f,
                           0.0f,
                           std::numeric_limits<float>::denorm_min(),
                           -std::numeric_limits<float>::denorm_min(),
                           1e-40f,
                           std::numeric_limits<float>::min(),
                           std::numeric_limits<float>::max(),
                           -std::numeric_limits<float>::infinity(),
                           std::bit_cast<float>(0x7fc00001u),
                           std::bit_cast<float>(0xffbfffffu)};
  for (std::size_t i = 0; i < std::size(special); ++i) values[i * 97] = special[i];
  const std::string dir = freshLocation("round-trip");
  const std::string op = payloadJson("set-layer", values);
  const std::string snapshot = R"({"layers":[")" + protocol::encodeFloats(values) + R"("]})";
  {
    auto store = openAt(dir);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), snapshot).ok());
    LogEntry e = logRow(1, SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
    e.op = op;
    e.effect = op;
    ASSERT_TRUE(store->appendLog("a", {e}).ok());
    EXPECT_EQ(store->blobStats().blobs, 1u);
  }
  auto store = openAt(dir);
  ASSERT_TRUE(store);
  const std::vector<LogEntry> log = store->log("a");
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].op, op);
  EXPECT_EQ(log[0].effect, op);
  EXPECT_EQ(store->latestSnapshot("a")->document, snapshot);
  const std::string data = nlohmann::json::parse(log[0].op)["pixels"].get<std::string>();
  Result<std::vector<float>> back = protocol::decodeFloats(data);
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), values.size());
  EXPECT_EQ(std::memcmp(back->data(), values.data(), values.size() * sizeof(float)), 0);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

TEST_P(BlobStoreSuite, TheSameLayerWrittenTwiceIsOneBlob) {
  auto store = openFresh("dedup");
  ASSERT_TRUE(store);
  const std::vector<float> values = noiseFloats(128 * 128 * 3, 5);
  const std::string op = payloadJson("set-layer", values);
  ASSERT_TRUE(store->createDocument(record("a"), op).ok());
  LogEntry e = logRow(1, SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
  e.op = e.effect = op;
  ASSERT_TRUE(store->appendLog("a", {e}).ok());
  ASSERT_TRUE(store->writeSnapshot("a", {1, op}).ok());
  ASSERT_TRUE(store->createDocument(record("b"), op).ok());  // another document, too
  const BlobStats stats = store->blobStats();
  EXPECT_EQ(stats.blobs, 1u);
  EXPECT_EQ(stats.rawBytes, values.size() * sizeof(float));
  EXPECT_LT(stats.storedBytes, stats.rawBytes);
  // Each row holds a reference, not the texels (SQLite's pages; PostgreSQL's tables start at a
  // page per table and index).
  if (GetParam() == Backend::Sqlite) EXPECT_LT(store->usedBytes(), 64u * 4096 + stats.storedBytes);
}

TEST_P(BlobStoreSuite, DeletingADocumentFreesTheBlobsNoOtherDocumentUses) {
  auto store = openFresh("delete");
  ASSERT_TRUE(store);
  const std::string shared = payloadJson("set-layer", noiseFloats(4096, 6));
  const std::string own = payloadJson("set-layer", noiseFloats(4096, 7));
  ASSERT_TRUE(store->createDocument(record("a"), shared).ok());
  ASSERT_TRUE(store->createDocument(record("b"), shared).ok());
  LogEntry e = logRow(1, SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
  e.op = own;
  ASSERT_TRUE(store->appendLog("a", {e}).ok());
  EXPECT_EQ(store->blobStats().blobs, 2u);
  ASSERT_TRUE(store->deleteDocument("a").ok());
  EXPECT_EQ(store->blobStats().blobs, 1u);  // b still uses the shared one
  EXPECT_EQ(store->latestSnapshot("b")->document, shared);
  ASSERT_TRUE(store->deleteDocument("b").ok());
  EXPECT_EQ(store->blobStats().blobs, 0u);
  EXPECT_EQ(store->blobStats().storedBytes, 0u);
  EXPECT_EQ(store->integrityCheck(), "ok");
  // A later document that writes the same bytes stores them again.
  ASSERT_TRUE(store->createDocument(record("c"), own).ok());
  EXPECT_EQ(store->latestSnapshot("c")->document, own);
  EXPECT_EQ(store->blobStats().blobs, 1u);
}

TEST_P(BlobStoreSuite, AnImportGrowsTheDatabaseByAtMostFourTimesTheLayersCompressedSize) {
  // The issue's case: a 4000x4000 picture imported into a 1024x1024 colour layer. The op, its
  // inverse (the old tiles), its effect (the new tiles) and the snapshot after it share blobs.
  constexpr int kSide = 1024;
  Document doc = documentWithLayers(kSide);
  const SetLayerOp op = importedLayer(4000, kSide);
  auto store = openFresh("import");
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createDocument(record("a"), dump(doc)).ok());
  const std::uint64_t before = store->usedBytes();

  const std::vector<LogEntry> rows = {applyAndLog(doc, op)};
  const LogEntry& row = rows.front();
  const std::string snapshot = dump(doc);
  auto t0 = Clock::now();
  ASSERT_TRUE(store->appendLog("a", rows).ok());
  auto t1 = Clock::now();
  ASSERT_TRUE(store->writeSnapshot("a", {doc.version, snapshot}).ok());
  auto t2 = Clock::now();
  const std::uint64_t growth = store->usedBytes() - before;

  const std::size_t compressed =
      blob::compress(bytesOf(op.pixels), blob::kStoreCodec, blob::kStoreLevel).size();
  const std::size_t text = row.op.size() + row.inverse.size() + row.effect.size() + snapshot.size();
  std::cout << "import: " << mb(text) << " MB of JSON text; layer " << mb(op.pixels.size() * 4)
            << " MB raw, " << mb(compressed) << " MB compressed; database grew " << mb(growth)
            << " MB (" << mb(growth) / mb(compressed) << "x the compressed layer); appendLog "
            << std::chrono::duration<double, std::milli>(t1 - t0).count() << " ms, writeSnapshot "
            << std::chrono::duration<double, std::milli>(t2 - t1).count() << " ms\n";
  EXPECT_LE(growth, 4 * compressed);

  // Read back, whole and exact.
  auto t3 = Clock::now();
  std::optional<LogEntry> back = store->logEntry("a", doc.version);
  auto t4 = Clock::now();
  std::optional<Snapshot> snap = store->latestSnapshot("a");
  auto t5 = Clock::now();
  ASSERT_TRUE(back && snap);
  EXPECT_EQ(back->op, row.op);
  EXPECT_EQ(back->inverse, row.inverse);
  EXPECT_EQ(back->effect, row.effect);
  EXPECT_EQ(snap->document, snapshot);
  std::cout << "import: logEntry " << std::chrono::duration<double, std::milli>(t4 - t3).count()
            << " ms, latestSnapshot " << std::chrono::duration<double, std::milli>(t5 - t4).count()
            << " ms\n";
}

TEST_P(BlobStoreSuite, ReadsLogMetadataWithoutReadingPayloads) {
  const std::string dir = freshLocation("metadata");
  {
    auto store = openAt(dir);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createDocument(record("a"), "{}").ok());
    std::vector<LogEntry> rows;
    for (std::uint64_t v = 1; v <= 3; ++v) {
      // 4 MB of incompressible floats in each payload: 36 MB in all.
      LogEntry e = logRow(v, SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
      e.op = payloadJson("set-layer", noiseFloats(1 << 20, 10 * v));
      e.inverse = payloadJson("restore-tiles", noiseFloats(1 << 20, 10 * v + 1));
      e.effect = payloadJson("restore-tiles", noiseFloats(1 << 20, 10 * v + 2));
      e.kind = v == 2 ? LogKind::Undo : LogKind::Op;
      rows.push_back(e);
    }
    ASSERT_TRUE(store->appendLog("a", rows).ok());
  }
  auto store = openAt(dir);  // a cold page cache of its own
  ASSERT_TRUE(store);
  const std::uint64_t start = bytesRead();
  const std::vector<LogEntry> meta = store->log("a", 0, UINT64_MAX, SIZE_MAX, LogColumns::Metadata);
  const std::uint64_t read = bytesRead() - start;
  ASSERT_EQ(meta.size(), 3u);
  // This process reads SQLite's file itself (PostgreSQL's server reads its own).
  if (GetParam() == Backend::Sqlite)
    EXPECT_LT(read, 256u << 10) << "reading the metadata of 3 rows read " << read << " bytes";
  EXPECT_EQ(meta[1].version, 2u);
  EXPECT_EQ(meta[1].kind, LogKind::Undo);
  EXPECT_EQ(meta[1].author, "id-ann");
  EXPECT_EQ(meta[1].authorName, "Ann");
  EXPECT_EQ(meta[1].clientSeq, 2);
  EXPECT_EQ(meta[1].footprint, R"({"curves":true})");
  EXPECT_GT(meta[1].timeMs, 0);
  for (const LogEntry& e : meta) EXPECT_TRUE(e.op.empty() && e.inverse.empty() && e.effect.empty());

  // One payload at a time, and one whole row.
  const std::vector<LogEntry> effects = store->log("a", 1, 2, SIZE_MAX, LogColumns::Effect);
  ASSERT_EQ(effects.size(), 1u);
  EXPECT_EQ(effects[0].effect, payloadJson("restore-tiles", noiseFloats(1 << 20, 22)));
  EXPECT_TRUE(effects[0].op.empty() && effects[0].inverse.empty());
  std::optional<LogEntry> whole = store->logEntry("a", 3);
  ASSERT_TRUE(whole);
  EXPECT_EQ(whole->op, payloadJson("set-layer", noiseFloats(1 << 20, 30)));
  EXPECT_EQ(whole->inverse, payloadJson("restore-tiles", noiseFloats(1 << 20, 31)));
  EXPECT_EQ(whole->effect, payloadJson("restore-tiles", noiseFloats(1 << 20, 32)));
  EXPECT_FALSE(store->logEntry("a", 4));
  // What a replay reads: the effect, and no op where there is one.
  const std::vector<LogEntry> replay = store->log("a", 0, UINT64_MAX, SIZE_MAX, LogColumns::Replay);
  ASSERT_EQ(replay.size(), 3u);
  EXPECT_TRUE(replay[0].op.empty());
  EXPECT_FALSE(replay[0].effect.empty());
}

TEST_P(BlobStoreSuite, WritersOnSeveralThreadsShareBlobsSafely) {
  auto store = openFresh("threads");
  ASSERT_TRUE(store);
  const std::string shared = payloadJson("set-layer", noiseFloats(20000, 8));
  constexpr int kThreads = 4;
  constexpr int kOps = 20;
  for (int t = 0; t < kThreads; ++t)
    ASSERT_TRUE(store->createDocument(record("d" + std::to_string(t)), shared).ok());
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int v = 1; v <= kOps; ++v) {
        LogEntry e =
            logRow(static_cast<std::uint64_t>(v), SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
        e.op = shared;
        e.effect = payloadJson("restore-tiles", noiseFloats(2000, 100 * t + v));
        EXPECT_TRUE(store->appendLog("d" + std::to_string(t), {e}).ok());
        // Meanwhile another document that links the shared blob comes and goes.
        if (t == 0 && v % 5 == 0) {
          EXPECT_TRUE(store->deleteDocument("tmp").ok());
          EXPECT_TRUE(store->createDocument(record("tmp"), shared).ok());
        }
      }
    });
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < kThreads; ++t) {
    const std::vector<LogEntry> log = store->log("d" + std::to_string(t));
    ASSERT_EQ(log.size(), static_cast<std::size_t>(kOps));
    for (const LogEntry& e : log) EXPECT_EQ(e.op, shared);
    EXPECT_EQ(log.back().effect, payloadJson("restore-tiles", noiseFloats(2000, 100 * t + kOps)));
  }
  EXPECT_EQ(store->blobStats().blobs, 1u + kThreads * kOps);
  EXPECT_EQ(store->integrityCheck(), "ok");
}

// ---- migration ----------------------------------------------------------------------------

/// Runs SQL statements one after another, binding ?N to params[N - 1].
void runSql(sqlite3* db, const std::string& sql, const std::vector<std::string>& params = {}) {
  const char* rest = sql.c_str();
  while (*rest) {
    sqlite3_stmt* stmt = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, rest, -1, &stmt, &rest), SQLITE_OK) << sqlite3_errmsg(db);
    if (!stmt) break;
    for (int i = 1; i <= sqlite3_bind_parameter_count(stmt); ++i)
      sqlite3_bind_text(stmt, i, params.at(i - 1).c_str(), -1, SQLITE_TRANSIENT);
    const int rc = sqlite3_step(stmt);
    EXPECT_TRUE(rc == SQLITE_ROW || rc == SQLITE_DONE) << sqlite3_errmsg(db);
    sqlite3_finalize(stmt);
  }
}

std::int64_t queryInt(const std::string& dbPath, const char* sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(dbPath.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  std::int64_t out = -1;
  if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW)
    out = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

TEST(BlobStore, MigratesADatabaseOfTheFirstSchema) {
  const std::string dir = freshDir("migrate");
  std::filesystem::create_directories(dir);
  const std::string dbPath = dir + "/glint.db";
  // An old document with a painted layer: its snapshot and its rows hold the texels inline.
  Document doc = documentWithLayers(256);
  const std::string snapshot = dump(doc);
  std::vector<LogEntry> rows;
  BrushStrokeOp brush;
  brush.points = {{0.1, 0.1}, {0.9, 0.9}};
  rows.push_back(applyAndLog(doc, brush));
  rows.push_back(applyAndLog(doc, SetDiffuseOp{{0.25, 0.25, 0.25}}));
  const std::string big = payloadJson("set-layer", noiseFloats(1 << 20, 9));  // 5.6 MB inline
  {
    // The schema and rows exactly as the first store wrote them.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(dbPath.c_str(), &db), SQLITE_OK);
    runSql(db, R"sql(
      PRAGMA journal_mode=WAL;
      CREATE TABLE documents (id TEXT PRIMARY KEY, name TEXT NOT NULL, edit_token TEXT NOT NULL,
        view_token TEXT NOT NULL, version INTEGER NOT NULL, created_ms INTEGER NOT NULL,
        updated_ms INTEGER NOT NULL);
      CREATE TABLE ops (doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
        version INTEGER NOT NULL, author TEXT NOT NULL, client_seq INTEGER NOT NULL,
        kind TEXT NOT NULL, op TEXT NOT NULL, inverse TEXT NOT NULL, time_ms INTEGER NOT NULL,
        PRIMARY KEY (doc_id, version)) WITHOUT ROWID;
      CREATE TABLE snapshots (doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE,
        version INTEGER NOT NULL, document TEXT NOT NULL, PRIMARY KEY (doc_id, version))
        WITHOUT ROWID;
      CREATE TABLE images (id INTEGER PRIMARY KEY,
        doc_id TEXT NOT NULL REFERENCES documents(id) ON DELETE CASCADE, name TEXT NOT NULL,
        format TEXT NOT NULL, bytes BLOB NOT NULL, time_ms INTEGER NOT NULL);
      INSERT INTO documents VALUES ('old', 'Old', 'e', 'v', 2, 1, 1);
      INSERT INTO documents VALUES ('fat', 'Fat', 'e', 'v', 3, 1, 1);
      INSERT INTO snapshots VALUES ('old', 0, ?1);
      INSERT INTO ops VALUES ('old', 1, 'bob', 7, 'op', ?2, ?3, 1000);
      INSERT INTO ops VALUES ('old', 2, 'bob', 8, 'op', ?4, ?5, 2000);
      INSERT INTO snapshots VALUES ('fat', 0, '{}');
      INSERT INTO ops VALUES ('fat', 1, 'cy', 1, 'op', ?6, ?6, 3000);
      INSERT INTO ops VALUES ('fat', 2, 'cy', 2, 'undo', ?6, ?6, 3000);
      INSERT INTO snapshots VALUES ('fat', 2, ?6);
      INSERT INTO ops VALUES ('gone', 1, 'cy', 1, 'op', '{}', '{}', 3000);
      INSERT INTO images VALUES (1, 'old', 'color', 'png', x'0102', 5);
    )sql",
           {snapshot, rows[0].op, rows[0].inverse, rows[1].op, rows[1].inverse, big});
    sqlite3_close(db);
  }
  for (int reopen = 0; reopen < 2; ++reopen) {  // migrating twice changes nothing
    auto store = openStore(dir);
    ASSERT_TRUE(store);
    const std::vector<LogEntry> log = store->log("old");
    ASSERT_EQ(log.size(), 2u + reopen);
    EXPECT_EQ(log[0].author, "bob");
    EXPECT_EQ(log[0].authorName, "bob");  // rows from before display names
    EXPECT_EQ(log[0].effect, "");
    EXPECT_EQ(log[0].footprint, "");
    EXPECT_EQ(log[0].op, rows[0].op);
    EXPECT_EQ(log[0].inverse, rows[0].inverse);
    EXPECT_EQ(log[1].clientSeq, 8);
    EXPECT_EQ(log[1].timeMs, 2000);
    const std::vector<LogEntry> fat = store->log("fat");
    ASSERT_EQ(fat.size(), 2u);
    EXPECT_EQ(fat[1].kind, LogKind::Undo);
    EXPECT_EQ(fat[1].op, big);
    EXPECT_EQ(store->latestSnapshot("fat")->document, big);
    EXPECT_EQ(store->image(1)->bytes, (std::vector<std::uint8_t>{1, 2}));
    // The inline texels became blobs: the brush's tiles and the big payload, once.
    EXPECT_GE(store->blobStats().blobs, 2u);
    // Old rows have no effect: the loader applies their ops.
    Result<Document> loaded = loadDocument(*store, "old", 2, nullptr);
    ASSERT_TRUE(loaded.ok()) << loaded.error();
    EXPECT_EQ(dump(loaded.value()), dump(doc));
    if (reopen == 0) {
      Document next = doc;
      ASSERT_TRUE(
          store->appendLog("old", {applyAndLog(next, SetBackgroundOp{{0.1, 0.2, 0.3}})}).ok());
      EXPECT_EQ(store->log("old", 2).front().authorName, "Ann");
    }
    EXPECT_EQ(store->integrityCheck(), "ok");
  }
  EXPECT_EQ(queryInt(dbPath, "PRAGMA user_version"), 7);
  EXPECT_EQ(queryInt(dbPath, "SELECT parts FROM images WHERE id = 1"), 0);
  EXPECT_EQ(queryInt(dbPath, "SELECT COUNT(*) FROM named_versions"), 0);
  EXPECT_EQ(queryInt(dbPath, "SELECT COUNT(*) FROM comments"), 0);
  EXPECT_EQ(queryInt(dbPath, "SELECT COUNT(*) FROM comment_replies"), 0);
  EXPECT_EQ(queryInt(dbPath, "SELECT COUNT(*) FROM webhooks"), 0);
  EXPECT_EQ(queryInt(dbPath, "SELECT COUNT(*) FROM sqlite_schema WHERE name LIKE '%_v0'"), 0);
  // An op on one document no longer reads another's layers (the first schema's B-trees
  // compared keys against whole rows: every op read the fat document's rows).
  auto store = openStore(dir);
  const std::uint64_t start = bytesRead();
  LogEntry small = logRow(4, SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
  ASSERT_TRUE(store->appendLog("old", {small}).ok());
  EXPECT_LT(bytesRead() - start, 256u << 10);
}

// ---- loading applies effects --------------------------------------------------------------

std::vector<Vec2> wobblyCircle(double radius, int count, std::uint64_t seed) {
  Noise noise(seed);
  std::vector<Vec2> out;
  for (int i = 0; i < count; ++i) {
    const double a = 2 * M_PI * i / count;
    const double r = radius * (1 + 0.15 * std::sin(3 * a)) + 0.01 * (noise.next() - 0.5);
    out.push_back({r * std::cos(a), r * std::sin(a)});
  }
  return out;
}

TEST_P(LoadDocumentSuite, AppliesTheStoredEffectsAndNeverFitsAgain) {
  auto store = openFresh("load-effects");
  ASSERT_TRUE(store);
  Document doc = makeDefaultDocument();
  ASSERT_TRUE(store->createDocument(record("a"), dump(doc)).ok());
  // Fitted with options a server of another build might have used: one Gauss-Newton step and
  // a stiffer continuity term. Fitting the same strokes again with today's defaults gives other
  // curves, so only applying the stored effects can give these back.
  FitOptions other;
  other.maxIterations = 1;
  other.continuityWeight = 1.0;
  const Document start = doc;
  std::vector<LogEntry> rows;
  rows.push_back(applyAndLog(doc, SketchFitOp{0, wobblyCircle(0.3, 400, 1), {}, true}, other));
  BrushStrokeOp brush;
  brush.points = {{0.2, 0.2}, {0.8, 0.7}};
  brush.color = {1, 0.5, 0};
  rows.push_back(applyAndLog(doc, brush));
  rows.push_back(applyAndLog(doc, SketchFitOp{0, wobblyCircle(0.25, 300, 2), {}, true}, other));
  ASSERT_TRUE(store->appendLog("a", rows).ok());

  std::uint64_t from = 99;
  Result<Document> loaded = loadDocument(*store, "a", UINT64_MAX, &from);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  EXPECT_EQ(from, 0u);
  EXPECT_EQ(loaded->version, 3u);
  EXPECT_TRUE(loaded.value() == doc);
  EXPECT_EQ(dump(loaded.value()), dump(doc));  // every double, -0.0 included
  // The control: replaying the commands would not have given these curves.
  Document replayed = start;
  for (const LogEntry& e : rows) {
    Result<Op> op = protocol::decodeOp(nlohmann::json::parse(e.op));
    ASSERT_TRUE(op.ok());
    ASSERT_TRUE(applyOp(replayed, op.value()).ok());
  }
  EXPECT_NE(replayed.highlight.configs[0].points, doc.highlight.configs[0].points);

  // An earlier version, and an effect that would mean fitting is refused.
  Result<Document> first = loadDocument(*store, "a", 1, nullptr);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->version, 1u);
  LogEntry bad =
      logRow(4, SetDiffuseOp{}, SetDiffuseOp{}, SketchFitOp{0, wobblyCircle(0.3, 50, 3), {}, true});
  ASSERT_TRUE(store->appendLog("a", {bad}).ok());
  Result<Document> refused = loadDocument(*store, "a", UINT64_MAX, nullptr);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("log entry 4"), std::string::npos) << refused.error();
}

TEST_P(LoadDocumentSuite, ReadsTheNewestSnapshotAndTheLogAfterIt) {
  auto store = openFresh("load-tail");
  ASSERT_TRUE(store);
  Document doc = documentWithLayers(256);
  ASSERT_TRUE(store->createDocument(record("a"), dump(doc)).ok());
  std::vector<LogEntry> rows;
  for (int i = 0; i < 30; ++i) {
    BrushStrokeOp brush;
    brush.points = {{0.03 * i, 0.5}, {0.5, 0.03 * i}};
    brush.color = {0.1 * (i % 10), 0.5, 1};
    rows.push_back(applyAndLog(doc, brush));
    if (i == 19) {
      ASSERT_TRUE(store->appendLog("a", rows).ok());
      rows.clear();
      ASSERT_TRUE(store->writeSnapshot("a", {doc.version, dump(doc)}).ok());
    }
  }
  ASSERT_TRUE(store->appendLog("a", rows).ok());
  std::uint64_t from = 0;
  Result<Document> loaded = loadDocument(*store, "a", UINT64_MAX, &from);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  EXPECT_EQ(from, 20u);
  EXPECT_EQ(dump(loaded.value()), dump(doc));
  // A missing snapshot and a row that does not apply are named.
  EXPECT_FALSE(loadDocument(*store, "nobody", UINT64_MAX, nullptr).ok());
  LogEntry skip = logRow(40, SetDiffuseOp{}, SetDiffuseOp{}, SetDiffuseOp{});
  ASSERT_TRUE(store->appendLog("a", {skip}).ok());
  Result<Document> gap = loadDocument(*store, "a", UINT64_MAX, nullptr);
  ASSERT_FALSE(gap.ok());
  EXPECT_NE(gap.error().find("log entry 40 out of sequence"), std::string::npos) << gap.error();
}

// Issue 18: a layer's vector description survives the store (snapshots and effects go through
// the codec), so what the GPU holds after a restart is what it held before: fig8's layers stay
// described, a gradient logged after the snapshot extends one, and undoing a brush stroke that
// dropped one brings it back.
TEST_P(LoadDocumentSuite, LayersKeepTheirVectorDescriptionAcrossARestart) {
  auto store = openFresh("load-descriptions");
  ASSERT_TRUE(store);
  Document doc = buildRecipe(*exampleRecipe("fig8-dispersion")).value();
  ASSERT_TRUE(store->createDocument(record("a"), dump(doc)).ok());
  GradientOp gradient;
  gradient.config = 1;
  gradient.layer = LayerKind::Intensity;
  gradient.kind = GradientKind::Angular;
  gradient.start = {0.5, 0.5};
  gradient.end = {1, 0.5};
  gradient.stops = {{0, Rgb(0.2)}, {1, Rgb(0.9)}};
  gradient.opacity = 0.5;
  BrushStrokeOp brush;
  brush.config = 2;
  brush.layer = LayerKind::Color;
  brush.points = {{0.4, 0.5}};
  std::vector<LogEntry> rows = {applyAndLog(doc, gradient)};
  Result<AppliedOp> painted = applyOp(doc, brush);
  ASSERT_TRUE(painted.ok());
  rows.push_back(
      logRow(doc.version, brush, painted->inverse, effectOf(doc, brush, painted->inverse)));
  ASSERT_EQ(doc.highlight.configs[2].color.description(), nullptr);
  rows.push_back(applyAndLog(doc, painted->inverse));  // its undo
  ASSERT_NE(doc.highlight.configs[2].color.description(), nullptr);
  ASSERT_TRUE(store->appendLog("a", rows).ok());
  Result<Document> loaded = loadDocument(*store, "a", UINT64_MAX, nullptr);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  EXPECT_TRUE(loaded.value() == doc);
  ASSERT_NE(loaded->highlight.configs[1].intensity.description(), nullptr);
  EXPECT_EQ(loaded->highlight.configs[1].intensity.description()->gradients.size(), 2u);
  EXPECT_NE(loaded->highlight.configs[2].color.description(), nullptr);
  EXPECT_EQ(gpuMemory(loaded->highlight).totalBytes(), gpuMemory(doc.highlight).totalBytes());
  EXPECT_EQ(gpuMemory(loaded->highlight).layerBytes, 0u);
  // And from a snapshot of that state.
  ASSERT_TRUE(store->writeSnapshot("a", {doc.version, dump(doc)}).ok());
  std::uint64_t from = 0;
  Result<Document> again = loadDocument(*store, "a", UINT64_MAX, &from);
  ASSERT_TRUE(again.ok()) << again.error();
  EXPECT_EQ(from, doc.version);
  EXPECT_TRUE(again.value() == doc);
  EXPECT_EQ(gpuMemory(again->highlight).layerBytes, 0u);
}

GLINT_ON_BOTH_STORES(BlobStoreSuite);
GLINT_ON_BOTH_STORES(LoadDocumentSuite);

}  // namespace
}  // namespace glint::server
