// Layer copy benchmark: what copying a Document costs, as the server does after every op (an
// immutable snapshot for the renderers and REST readers, another copy to draw ahead of the
// commit). The document holds 4 configurations with 1024 x 1024 layers (kMaxLayerSize): 64 MiB
// of texels. Measures, with Google Benchmark:
//
//   CopyDocument              the copy alone (and its destruction)
//   CopyDocumentEditCurve     the copy, then an op on the copy that touches no layer
//   CopyDocumentBrush64       the copy, then a brush stroke on the copy that paints a 64 x 64
//                             square of one intensity layer
//
// and the bytes each iteration allocates (a counting global operator new). Writes its section of
// docs/performance.md (between <!-- BEGIN layer-copy-bench --> and <!-- END layer-copy-bench -->)
// and leaves the others alone. Uses nothing but Document, its copy and applyOp, so the same file
// builds against an older core to take the "before" numbers:
//
//   layer_copy_bench --save before.tsv --label "3b6e754 (std::vector layers)"   # old core
//   layer_copy_bench --baseline before.tsv --markdown docs/performance.md        # this core
//
//   layer_copy_bench [--markdown FILE] [--command "how it was run"] [--save FILE] [--label TEXT]
//                    [--baseline FILE] [--quick] [Google Benchmark flags]
//
// --quick: one short repetition (the smoke test: the harness and its writer run).
// --default-malloc: leave glibc's malloc as it is (see pinMalloc()).
#include <benchmark/benchmark.h>

#include <malloc.h>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <new>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "bench_report.h"
#include "glint/core/document.h"
#include "glint/core/ops.h"
#include "glint/core/polar_curve.h"

#ifndef GLINT_BUILD_TYPE
#define GLINT_BUILD_TYPE ""
#endif

// ---- allocation counting ------------------------------------------------------------------------
// Every allocation of the program goes through these (the benchmarks run on one thread; the
// counter is atomic anyway). Over-aligned allocations (none here) keep the library's own. Not
// inlined: GCC would otherwise see free() on what `operator new` returned and warn.

namespace {
std::atomic<std::size_t> gAllocatedBytes{0};
}  // namespace

[[gnu::noinline]] void* operator new(std::size_t n) {
  gAllocatedBytes.fetch_add(n, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t n) {
  return ::operator new(n);
}
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace {

using namespace glint;

constexpr int kConfigurations = 4;
constexpr int kLayerSide = kMaxLayerSize;  // 1024
constexpr int kAngles = 24;

const Document& bigDocument() {
  static const Document doc = [] {
    Document d;
    d.name = "layer-copy-bench";
    d.highlight.angles = uniformAngles(kAngles);
    d.highlight.layerSize = kLayerSide;
    const Vec3 keys[kConfigurations] = {{0, 0, 1}, {0.6, 0, 0.8}, {-0.6, 0, 0.8}, {0, 0.6, 0.8}};
    for (int k = 0; k < kConfigurations; ++k)
      d.highlight.configs.push_back(makeConfiguration("c" + std::to_string(k), keys[k], kAngles,
                                                      0.3, kLayerSide, Rgb(1), 0.5 + 0.1 * k));
    return d;
  }();
  return doc;
}

// 1 when two layers share their texels; 0 where Layer has no sharesStorageWith (an older core).
template <typename L>
int shares(const L& a, const L& b) {
  if constexpr (requires { a.sharesStorageWith(b); }) {
    return a.sharesStorageWith(b) ? 1 : 0;
  } else {
    return 0;
  }
}

// Layers of `b` still sharing their texels with `a`'s.
int sharedLayers(const Document& a, const Document& b) {
  int n = 0;
  for (std::size_t k = 0; k < a.highlight.configs.size() && k < b.highlight.configs.size(); ++k) {
    const Configuration& x = a.highlight.configs[k];
    const Configuration& y = b.highlight.configs[k];
    n += shares(x.color, y.color) + shares(x.intensity, y.intensity);
  }
  return n;
}

template <typename F>
void copyThen(benchmark::State& state, F op) {
  const Document& doc = bigDocument();
  int shared = 0;
  const std::size_t before = gAllocatedBytes.load(std::memory_order_relaxed);
  for (auto _ : state) {
    Document copy = doc;
    op(copy);
    benchmark::DoNotOptimize(copy);
    shared = sharedLayers(doc, copy);
    benchmark::ClobberMemory();
  }
  const std::size_t bytes = gAllocatedBytes.load(std::memory_order_relaxed) - before;
  state.counters["bytes"] =
      benchmark::Counter(static_cast<double>(bytes), benchmark::Counter::kAvgIterations);
  state.counters["shared"] = shared;
}

void apply(Document& doc, const Op& op) {
  auto applied = applyOp(doc, op);
  if (!applied.ok()) {
    std::fprintf(stderr, "layer_copy_bench: op failed: %s\n", applied.error().c_str());
    std::abort();
  }
  benchmark::DoNotOptimize(applied);
}

void CopyDocument(benchmark::State& state) {
  copyThen(state, [](Document&) {});
}

void CopyDocumentEditCurve(benchmark::State& state) {
  EditControlPointOp op;
  op.config = 1;
  op.index = 3;
  op.radius = 0.35;
  copyThen(state, [&](Document& d) { apply(d, op); });
}

void CopyDocumentBrush64(benchmark::State& state) {
  // One stamp of radius 32 texels centred on texel corner (544, 544): texels 512 to 575 on each
  // axis, 4 x 4 tiles of kTileSize.
  BrushStrokeOp op;
  op.config = 2;
  op.layer = LayerKind::Intensity;
  op.points = {{544.0 / kLayerSide, 544.0 / kLayerSide}};
  op.radius = 32.0 / kLayerSide;
  op.value = 0.9;
  copyThen(state, [&](Document& d) { apply(d, op); });
}

BENCHMARK(CopyDocument)->Unit(benchmark::kMicrosecond);
BENCHMARK(CopyDocumentEditCurve)->Unit(benchmark::kMicrosecond);
BENCHMARK(CopyDocumentBrush64)->Unit(benchmark::kMicrosecond);

// ---- results ----------------------------------------------------------------------------------

struct Row {
  double realUs = 0;  // median over repetitions
  double cpuUs = 0;
  double bytes = 0;
  double shared = 0;
};

/// The console output as usual, and the median of each benchmark kept for the document.
class Collector : public benchmark::ConsoleReporter {
 public:
  std::vector<std::string> order;
  std::map<std::string, Row> rows;

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      // With repetitions, the median aggregate; with one run, the run itself.
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (!median && !(r.run_type == Run::RT_Iteration && r.repetitions <= 1)) continue;
      const std::string name = r.run_name.function_name;
      const double toUs = 1e6 / benchmark::GetTimeUnitMultiplier(r.time_unit);
      Row row{r.GetAdjustedRealTime() * toUs, r.GetAdjustedCPUTime() * toUs, 0, 0};
      if (auto it = r.counters.find("bytes"); it != r.counters.end()) row.bytes = it->second;
      if (auto it = r.counters.find("shared"); it != r.counters.end()) row.shared = it->second;
      if (!rows.count(name)) order.push_back(name);
      rows[name] = row;
    }
  }
};

struct Saved {
  std::string label;
  std::string machine;
  std::string load;
  std::string allocator;  // pinned or not
  std::map<std::string, Row> rows;
};

std::string allocatorName(bool pinned) {
  return pinned ? "malloc pinned" : "glibc's default malloc";
}

// The 1-minute load average (the machine is shared).
std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string first;
  in >> first;
  return first.empty() ? "?" : first;
}

bool save(const std::string& path, const std::string& label, const std::string& load, bool pinned,
          const Collector& c) {
  std::ofstream out(path);
  out << "label\t" << label << "\nmachine\t" << bench::machineSummary() << "\nload\t" << load
      << "\nmalloc\t" << allocatorName(pinned) << "\n";
  for (const std::string& name : c.order) {
    const Row& r = c.rows.at(name);
    out << "row\t" << name << "\t" << r.realUs << "\t" << r.cpuUs << "\t" << r.bytes << "\t"
        << r.shared << "\n";
  }
  return static_cast<bool>(out);
}

constexpr const char* kKeptPrefix = "<!-- before\t";
constexpr const char* kKeptSuffix = " -->";

// Reads a file written by save(), or the "before" lines kept in a section written earlier.
bool load(const std::string& path, Saved& s, bool fromSection) {
  std::ifstream in(path);
  if (!in) return false;
  for (std::string line; std::getline(in, line);) {
    if (fromSection) {
      const std::string prefix = kKeptPrefix, suffix = kKeptSuffix;
      if (line.rfind(prefix, 0) != 0 || line.size() < prefix.size() + suffix.size()) continue;
      line = line.substr(prefix.size() - 1, line.size() - prefix.size() + 1 - suffix.size());
      line.erase(0, 1);  // the tab
    }
    std::istringstream f(line);
    std::string key;
    std::getline(f, key, '\t');
    if (key == "label") {
      std::getline(f, s.label);
    } else if (key == "machine") {
      std::getline(f, s.machine);
    } else if (key == "load") {
      std::getline(f, s.load);
    } else if (key == "malloc") {
      std::getline(f, s.allocator);
    } else if (key == "row") {
      std::string name;
      std::getline(f, name, '\t');
      Row r;
      f >> r.realUs >> r.cpuUs >> r.bytes >> r.shared;
      s.rows[name] = r;
    }
  }
  return true;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string speedUp(double ratio) {
  return (ratio >= 100 ? fixed(ratio, 0) : fixed(ratio, 1)) + "x";
}

std::string mib(double bytes) {
  return bytes >= 1024 * 1024 ? fixed(bytes / (1024 * 1024), 1) + " MiB"
                              : fixed(bytes / 1024, 1) + " KiB";
}

std::string duration(double us) {
  return us >= 1000 ? fixed(us / 1000, 2) + " ms" : fixed(us, 1) + " us";
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::localtime(&t));
  return buf;
}

// glibc serves blocks above a threshold (128 KiB, rising to the largest block freed so far, up
// to 32 MiB) with fresh mmap()s and gives the top of its heap back once more than twice that is
// free, so a 64 MiB copy sometimes reuses warm memory and sometimes faults 64 MiB in afresh: the
// old core's copy took 14 ms or 490 ms here depending on what ran before it. Pinned, every block
// comes from a heap that is never trimmed: the copy's cheapest case, the same for every row.
constexpr const char* kPinned =
    "pinned to a heap it never trims (M_MMAP_THRESHOLD 32 MiB, M_TRIM_THRESHOLD 1 GiB), so every "
    "row reuses warm memory: the old copy's cheapest case. With glibc's defaults the old copy "
    "also faults fresh pages in, at times: 14 ms or 490 ms of wall time here, depending on what "
    "ran before it.";
constexpr const char* kDefaultMalloc = "glibc's defaults.";

bool pinMalloc() {
  return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
}

std::string sectionBody(const Collector& c, const Saved* before, const std::string& command,
                        int repetitions, const std::string& load, bool pinned) {
  std::ostringstream s;
  s << "## Copy-on-write layers\n\n";
  s << "Written by `bench/layer_copy_bench.cpp`, run as `" << command
    << "` from the repository root on " << today() << ": " << bench::machineSummary()
    << ", build type " << GLINT_BUILD_TYPE << "; Google Benchmark, one thread, median of "
    << repetitions << " repetitions, 1-minute load average " << load << ". ";
  if (before)
    s << "*Before*: the same file built against the core of " << before->label
      << ", run just before"
      << (before->machine == bench::machineSummary() ? "" : " on " + before->machine)
      << " (load average " << before->load
      << (before->allocator == allocatorName(pinned) ? "" : "; " + before->allocator) << "). ";
  s << "malloc: " << (pinned ? kPinned : kDefaultMalloc) << "\n\n";
  s << "The document: " << kConfigurations << " configurations of " << kLayerSide << " x "
    << kLayerSide << " layers, 64 MiB of texels. Each iteration copies it, as the server does "
    << "after every op, and applies the op to the copy. *allocated*: bytes allocated per "
       "iteration (a counting `operator new`); *shared*: how many of the copy's "
    << 2 * kConfigurations
    << " layers still share the original's texels afterwards. The machine is shared, so wall "
       "time includes waiting for a core; the speed-up is on CPU time.\n\n";
  if (before) {
    s << "| benchmark | before: CPU | before: wall | before: allocated | after: CPU | after: wall "
         "| after: allocated | shared | speed-up |\n";
    s << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  } else {
    s << "| benchmark | CPU | wall | allocated | shared |\n|---|---:|---:|---:|---:|\n";
  }
  for (const std::string& name : c.order) {
    const Row& r = c.rows.at(name);
    s << "| " << name << " | ";
    const auto b = before ? before->rows.find(name) : std::map<std::string, Row>::const_iterator();
    const bool hasBefore = before && b != before->rows.end();
    if (before) {
      if (hasBefore) {
        s << duration(b->second.cpuUs) << " | " << duration(b->second.realUs) << " | "
          << mib(b->second.bytes) << " | ";
      } else {
        s << "- | - | - | ";
      }
    }
    s << duration(r.cpuUs) << " | " << duration(r.realUs) << " | " << mib(r.bytes) << " | "
      << r.shared << " |";
    if (before)
      s << " " << (hasBefore && r.cpuUs > 0 ? speedUp(b->second.cpuUs / r.cpuUs) : "-") << " |";
    s << "\n";
  }
  s << "\nWhat is left of the brush stroke: it copies the one layer it paints (4 MiB), and "
       "`brushCoverage` fills a coverage the size of the layer (4 MiB of floats) for any stroke.";
  if (before) {
    // The "before" numbers, kept for a later run of the same command on this core.
    s << "\n\n"
      << kKeptPrefix << "label\t" << before->label << kKeptSuffix << "\n"
      << kKeptPrefix << "machine\t" << before->machine << kKeptSuffix << "\n"
      << kKeptPrefix << "load\t" << before->load << kKeptSuffix << "\n"
      << kKeptPrefix << "malloc\t" << before->allocator << kKeptSuffix;
    for (const auto& [name, r] : before->rows)
      s << "\n"
        << kKeptPrefix << "row\t" << name << "\t" << r.realUs << "\t" << r.cpuUs << "\t" << r.bytes
        << "\t" << r.shared << kKeptSuffix;
  }
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string markdown, command, savePath, label = "an earlier build", baselinePath;
  bool quick = false, defaultMalloc = false;
  std::vector<char*> passed;  // for Google Benchmark
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool hasValue = i + 1 < argc;
    if (a == "--markdown" && hasValue) {
      markdown = argv[++i];
    } else if (a == "--command" && hasValue) {
      command = argv[++i];
    } else if (a == "--save" && hasValue) {
      savePath = argv[++i];
    } else if (a == "--label" && hasValue) {
      label = argv[++i];
    } else if (a == "--baseline" && hasValue) {
      baselinePath = argv[++i];
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--default-malloc") {
      defaultMalloc = true;
    } else {
      passed.push_back(argv[i]);
    }
  }
  if (command.empty()) {
    command = "layer_copy_bench";
    for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  }
  const int repetitions = quick ? 1 : 9;
  std::string reps = "--benchmark_repetitions=" + std::to_string(repetitions);
  std::string minTime = quick ? "--benchmark_min_time=0.01" : "--benchmark_min_time=0.5";
  std::string aggregates = "--benchmark_report_aggregates_only=true";
  // Ours first, so that flags given on the command line win.
  std::vector<char*> args{argv[0], reps.data(), minTime.data(), aggregates.data()};
  args.reserve(args.size() + passed.size() + 1);
  for (char* a : passed) args.push_back(a);
  int n = static_cast<int>(args.size());
  args.push_back(nullptr);
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;

  const bool pinned = !defaultMalloc && pinMalloc();
  const std::string loadAtStart = loadAverage();
  Collector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  benchmark::Shutdown();

  if (!savePath.empty() && !save(savePath, label, loadAtStart, pinned, collector)) {
    std::fprintf(stderr, "layer_copy_bench: cannot write %s\n", savePath.c_str());
    return 1;
  }
  // "Before": from --baseline, else the numbers kept in the section a run with one wrote.
  Saved before;
  if (!baselinePath.empty() && !load(baselinePath, before, false)) {
    std::fprintf(stderr, "layer_copy_bench: cannot read %s\n", baselinePath.c_str());
    return 1;
  }
  if (baselinePath.empty() && !markdown.empty()) load(markdown, before, true);
  if (!markdown.empty()) {
    const std::string body = sectionBody(collector, before.rows.empty() ? nullptr : &before,
                                         command, repetitions, loadAtStart, pinned);
    const std::filesystem::path parent = std::filesystem::path(markdown).parent_path();
    std::error_code ignored;  // writeSection reports a folder that cannot be made
    if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
    if (!bench::writeSection(markdown, "layer-copy-bench", body)) {
      std::fprintf(stderr, "layer_copy_bench: cannot write %s\n", markdown.c_str());
      return 1;
    }
  }
  return 0;
}
