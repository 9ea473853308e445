// The core benchmark: what accuracy costs in time.
//
// Fits four shapes (trefoil, rectangle with corners, circle, a noisy hand-drawn blob) with every
// linear solver over a range of control-point counts, and measures the error of each fitted curve
// against the TRUE shape (not the fit's own residual against its samples, which rewards following
// noise), the median Ceres solve time and the median full fitCurve time (resampling and problem
// construction included). Then the knobs that trade accuracy for time (continuityWeight,
// smoothnessWeight, maxSamples), what stray points and hand jitter cost with and without the
// fit's stray-point detection (FitOptions::cleanStroke), the reference evaluator's
// throughput, and the GPU memory of the examples.
//
// It writes its own section of docs/performance.md (between the core-bench markers, so other
// benchmarks own theirs) and docs/fit-accuracy-time.svg. The targets' verdicts are computed from
// the measured data. The machine is shared and noisy, so every time is a median of repetitions.
//
//   fit_bench [--markdown PATH] [--svg PATH] [--command TEXT] [--reps N] [--quick]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <ceres/ceres.h>
#include <glm/geometric.hpp>

#include "bench_report.h"
#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/fit.h"
#include "glint/core/memory.h"
#include "glint/core/polar_curve.h"

namespace {

using glint::FitLinearSolver;
using glint::FitOptions;
using glint::kTwoPi;
using glint::Vec2;
using glint::Vec3;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// Targets (docs/performance.md "Targets", from the issues): the verdicts below are computed
// against these.

constexpr double kFitTargetMs = 2.0;            // default fit, median full fitCurve wall time
constexpr double kEvaluatorTargetPerSec = 5e6;  // reference evaluator, one core
constexpr int kDefaultControlPoints = 60;

// Error against the truth is measured at this many uniform angles, offset by half a step so that
// no angle sits exactly on a control point (where every Hermite fit is at its best).
constexpr int kTruthAngles = 2000;

const std::vector<int> kControlPointCounts = {8, 12, 20, 40, 60, 100};
const std::vector<int> kQuickControlPointCounts = {8, 60};
const std::vector<FitLinearSolver> kSolvers = {
    FitLinearSolver::DenseQr, FitLinearSolver::DenseSchur, FitLinearSolver::SparseNormalCholesky};

// A cell whose first (warm-up) fit takes longer than this gets kSlowRepetitions instead of the
// full count, so that one slow solver cannot dominate the run time; the table says so.
constexpr double kSlowFitMs = 400.0;
constexpr int kSlowRepetitions = 5;

double elapsedMs(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// CPU time of this thread: what a measurement costs without the other tenants' share of the
// cores (on a contended machine wall time is up to twice as long). Ceres runs with one thread
// here, so the fit's work is all on this one.
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) / 1e6;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

double median(const std::vector<double>& v) {
  return percentile(v, 0.5);
}

std::string format(const char* fmt, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, value);
  return buf;
}

// Milliseconds with three significant figures ("0.412", "4.12", "41.2", "412").
std::string ms(double value) {
  if (!std::isfinite(value)) return "-";
  if (value < 1) return format("%.3f", value);
  if (value < 10) return format("%.2f", value);
  if (value < 100) return format("%.1f", value);
  return format("%.0f", value);
}

std::string sci(double value) {
  if (!std::isfinite(value)) return "-";
  return format("%.2e", value);
}

// ---------------------------------------------------------------------------------------------
// Shapes: a stroke as a user would sketch it, and the radius the sketch means.

struct Shape {
  std::string id;
  std::string title;
  std::string description;
  std::function<double(double)> truth;
  std::vector<Vec2> stroke;
};

template <typename RadiusOf>
std::vector<Vec2> polarPolyline(int count, RadiusOf radiusOf) {
  std::vector<Vec2> pts;
  pts.reserve(count);
  for (int i = 0; i < count; ++i) {
    const double t = kTwoPi * i / count;
    const double r = radiusOf(t);
    pts.push_back({r * std::cos(t), r * std::sin(t)});
  }
  return pts;
}

double trefoilRadius(double t) {
  return 0.3 * (0.62 + 0.38 * std::cos(3 * t));
}

constexpr double kRectHalfWidth = 0.42;
constexpr double kRectHalfHeight = 0.2;

double rectangleRadius(double t) {
  const double c = std::abs(std::cos(t));
  const double s = std::abs(std::sin(t));
  const double byWidth = c > 0 ? kRectHalfWidth / c : HUGE_VAL;
  const double byHeight = s > 0 ? kRectHalfHeight / s : HUGE_VAL;
  return std::min(byWidth, byHeight);
}

constexpr double kCircleRadius = 0.25;

// The hand sketch's intended outline: a blob with low-frequency wobble (harmonics 2 to 7).
double blobRadius(double t) {
  return 0.27 * (1 + 0.11 * std::cos(2 * t - 0.6) + 0.07 * std::sin(3 * t + 0.9) +
                 0.035 * std::cos(5 * t + 2.1) + 0.015 * std::sin(7 * t + 0.3));
}

constexpr int kSketchPoints = 420;
constexpr double kSketchNoise = 3e-3;  // standard deviation per coordinate, plane units
constexpr unsigned kSketchSeed = 20081;

// A mouse stroke along the blob: uneven spacing (steps from 0.35 to 1.65 times the mean), a start
// that is not at angle 0, and Gaussian jitter on every point.
std::vector<Vec2> handSketch() {
  std::mt19937 rng(kSketchSeed);
  std::uniform_real_distribution<double> step(0.35, 1.65);
  std::normal_distribution<double> jitter(0.0, kSketchNoise);
  std::vector<double> steps(kSketchPoints);
  double total = 0;
  for (double& s : steps) total += (s = step(rng));
  std::vector<Vec2> pts;
  pts.reserve(kSketchPoints);
  double t = 0.37;
  for (double s : steps) {
    const double r = blobRadius(t);
    pts.push_back({r * std::cos(t) + jitter(rng), r * std::sin(t) + jitter(rng)});
    t += s / total * kTwoPi;
  }
  return pts;
}

// Dense polylines, so that the chords' own error (under 1e-7) stays below the fit's; not a divisor
// of the sample count, or every sample would land on a vertex and the circle would look exact.
constexpr int kPolylinePoints = 3001;

std::vector<Shape> makeShapes() {
  std::vector<Shape> shapes;
  const std::string polyline = "a " + std::to_string(kPolylinePoints) + "-point polyline";
  shapes.push_back({"trefoil", "Trefoil", "r = 0.3 (0.62 + 0.38 cos 3t), " + polyline,
                    trefoilRadius, polarPolyline(kPolylinePoints, trefoilRadius)});
  shapes.push_back({"rectangle",
                    "Rectangle",
                    "half extents 0.42 x 0.2, the 4 corners as the stroke (4 tangent "
                    "discontinuities); truth min(a/|cos t|, b/|sin t|)",
                    rectangleRadius,
                    {{kRectHalfWidth, -kRectHalfHeight},
                     {kRectHalfWidth, kRectHalfHeight},
                     {-kRectHalfWidth, kRectHalfHeight},
                     {-kRectHalfWidth, -kRectHalfHeight}}});
  shapes.push_back({"circle", "Circle",
                    "r = 0.25, " + polyline +
                        "; between its vertices the polyline itself lies up to 1.4e-7 inside the "
                        "circle, which is the floor of this shape's error",
                    [](double) { return kCircleRadius; },
                    polarPolyline(kPolylinePoints, [](double) { return kCircleRadius; })});
  shapes.push_back(
      {"sketch", "Noisy hand sketch",
       "a blob with harmonics 2 to 7 (r about 0.27), drawn as " + std::to_string(kSketchPoints) +
           " unevenly spaced points with Gaussian jitter sigma = " + format("%g", kSketchNoise) +
           " per coordinate (seeded); truth is the blob",
       blobRadius, handSketch()});
  return shapes;
}

double rmsAgainstTruth(const glint::PolarCurve& curve, const std::function<double(double)>& truth) {
  double sumSq = 0;
  for (int i = 0; i < kTruthAngles; ++i) {
    const double t = kTwoPi * (i + 0.5) / kTruthAngles;
    const double e = glint::evaluateCurve(curve.angles, curve.points, t).radius - truth(t);
    sumSq += e * e;
  }
  return std::sqrt(sumSq / kTruthAngles);
}

double maxAgainstTruth(const glint::PolarCurve& curve, const std::function<double(double)>& truth) {
  double worst = 0;
  for (int i = 0; i < kTruthAngles; ++i) {
    const double t = kTwoPi * (i + 0.5) / kTruthAngles;
    worst = std::max(
        worst, std::abs(glint::evaluateCurve(curve.angles, curve.points, t).radius - truth(t)));
  }
  return worst;
}

// Stray points and jitter (issue 11): the circle of radius 0.3 drawn with 600 points, Gaussian
// jitter sigma per coordinate (seeded), and `glitches` points (indices 37 + 71 k) moved out to
// radius 0.8 along their own angle, a slip of the pen each.
constexpr double kStrayCircleRadius = 0.3;
constexpr int kStrayCirclePoints = 600;
constexpr double kGlitchRadius = 0.8;
const std::vector<int> kGlitchCounts = {0, 1, 8};
const std::vector<double> kJitters = {0, 0.001, 0.002, 0.003, 0.005};

std::vector<Vec2> glitchyCircle(int glitches, double sigma) {
  std::mt19937 rng(kSketchSeed + static_cast<unsigned>(sigma * 1e6));
  std::normal_distribution<double> jitter(0.0, 1.0);
  std::vector<Vec2> pts =
      polarPolyline(kStrayCirclePoints, [](double) { return kStrayCircleRadius; });
  for (Vec2& p : pts) p += Vec2(sigma * jitter(rng), sigma * jitter(rng));
  for (int k = 0; k < glitches; ++k) {
    Vec2& p = pts[static_cast<std::size_t>(37 + 71 * k)];
    p *= kGlitchRadius / glm::length(p);
  }
  return pts;
}

// ---------------------------------------------------------------------------------------------
// Fitting measurements.

struct FitCell {
  bool ok = false;
  std::string error;
  int repetitions = 0;
  bool reduced = false;  // slow: fewer repetitions than asked (kSlowFitMs)
  double rmsTruth = std::nan("");
  double rmsSamples = std::nan("");
  double solveMs = std::nan("");  // medians
  double fitMs = std::nan("");
  double cpuMs = std::nan("");  // thread CPU time of the whole fitCurve call
  double fitP25 = std::nan("");
  double fitP75 = std::nan("");
  int iterations = 0;
  bool converged = false;
  double maxTruth = std::nan("");  // largest |d(theta) - r_true(theta)|
  int dropped = 0;                 // FitReport::dropped
  double overlap = std::nan("");   // FitReport::overlap
  bool foldNote = false;           // the report says "not star-shaped"
};

// One cell to measure. The repetitions of all cells run round-robin (every cell once per round)
// rather than cell after cell: on this shared machine the load comes in bursts of seconds, and
// round-robin spreads each burst over all cells instead of spoiling a few of them, so cells stay
// comparable with one another and the medians describe the whole run.
struct FitJob {
  const Shape* shape = nullptr;
  FitOptions options;
  FitCell* cell = nullptr;
  int repetitions = 0;
  std::vector<double> solve, wall, cpu;
};

// Returns the wall time of each round in seconds: every round does the same work, so their spread
// shows how steady the machine was during the run.
std::vector<double> runFitJobs(std::vector<FitJob>& jobs, int repetitions) {
  // Warm-up: first-touch allocations and caches; also the accuracy (the fit is deterministic).
  for (FitJob& job : jobs) {
    const Clock::time_point start = Clock::now();
    glint::Result<glint::FitResult> fit = glint::fitCurve(job.shape->stroke, job.options);
    const double warmMs = elapsedMs(start);
    FitCell& cell = *job.cell;
    if (!fit) {
      cell.error = fit.error();
      continue;
    }
    cell.ok = true;
    cell.rmsTruth = rmsAgainstTruth(fit->curve, job.shape->truth);
    cell.maxTruth = maxAgainstTruth(fit->curve, job.shape->truth);
    cell.rmsSamples = fit->report.rms;
    cell.iterations = fit->report.iterations;
    cell.converged = fit->report.converged;
    cell.dropped = fit->report.dropped;
    cell.overlap = fit->report.overlap;
    for (const std::string& note : fit->report.notes)
      cell.foldNote = cell.foldNote || note.rfind("not star-shaped", 0) == 0;
    job.repetitions = repetitions;
    if (warmMs > kSlowFitMs && repetitions > kSlowRepetitions) {
      job.repetitions = kSlowRepetitions;
      cell.reduced = true;
    }
  }
  std::vector<double> rounds;
  for (int round = 0; round < repetitions; ++round) {
    const Clock::time_point roundStart = Clock::now();
    for (FitJob& job : jobs) {
      if (round >= job.repetitions) continue;
      const double cpuStart = threadCpuMs();
      const Clock::time_point start = Clock::now();
      glint::Result<glint::FitResult> fit = glint::fitCurve(job.shape->stroke, job.options);
      job.wall.push_back(elapsedMs(start));
      job.cpu.push_back(threadCpuMs() - cpuStart);
      if (fit) job.solve.push_back(fit->report.solveMs);
    }
    rounds.push_back(elapsedMs(roundStart) / 1000.0);
    std::printf("\r  fits: round %d of %d", round + 1, repetitions);
    std::fflush(stdout);
  }
  std::printf("\n");
  for (FitJob& job : jobs) {
    FitCell& cell = *job.cell;
    if (!cell.ok) continue;
    cell.repetitions = job.repetitions;
    cell.solveMs = median(job.solve);
    cell.fitMs = median(job.wall);
    cell.cpuMs = median(job.cpu);
    cell.fitP25 = percentile(job.wall, 0.25);
    cell.fitP75 = percentile(job.wall, 0.75);
  }
  return rounds;
}

// shape id -> control points -> solver -> cell
using FitGrid = std::map<std::string, std::map<int, std::map<FitLinearSolver, FitCell>>>;

struct KnobRow {
  std::string shape;
  int controlPoints = 0;
  std::string knob;  // "continuityWeight = 0", "maxSamples = 500", ...
  FitCell cell;
  bool isDefault = false;
};

// One stroke of the stray-point table, fitted with the detection on (the default) and off.
struct StrayRow {
  int glitches = 0;
  double sigma = 0;
  double overlapAtZeroJitter = 0;  // angularCoverage(stroke, closed, 0).moreThanOnce
  FitCell on, off;
};

// ---------------------------------------------------------------------------------------------
// Reference evaluator throughput.

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    const Vec3 v{g(rng), g(rng), g(rng)};
    const double len = glm::length(v);
    if (len > 1e-6) return v / len;
  }
}

Vec3 randomInHemisphere(std::mt19937& rng, Vec3 axis) {
  const Vec3 v = randomUnit(rng);
  return glm::dot(v, axis) < 0 ? -v : v;
}

// Two input sets of (N, T, L, V), both with N.L > 0 (the evaluator's first early exit would
// otherwise make half the inputs free):
//   hemisphere:  L and V uniform over N's hemisphere, as the fragments of a lit surface mostly
//                are; most fall outside the curve and skip the layer lookups.
//   near mirror: V within about 17 degrees of R (plane radius up to 0.3, uniform by area), so
//                most fall inside the curve and pay for every layer lookup: the costly case.
enum class InputSet { Hemisphere, NearMirror };

const char* toString(InputSet s) {
  return s == InputSet::Hemisphere ? "hemisphere" : "near mirror";
}

std::vector<glint::ShadingInputs> makeInputs(InputSet set, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<glint::ShadingInputs> inputs;
  inputs.reserve(count);
  while (static_cast<int>(inputs.size()) < count) {
    glint::ShadingInputs in;
    in.normal = randomUnit(rng);
    in.tangent = randomUnit(rng);
    in.light = randomInHemisphere(rng, in.normal);
    if (glm::dot(in.light, in.normal) < 1e-3) continue;
    if (set == InputSet::Hemisphere) {
      in.view = randomInHemisphere(rng, in.normal);
    } else {
      const Vec3 r = glint::mirrorDirection(in.normal, in.light);
      Vec3 p = randomUnit(rng);
      p -= glm::dot(p, r) * r;
      if (glm::length(p) < 1e-6) continue;
      p = glm::normalize(p);
      const double s = 0.3 * std::sqrt(unit(rng));
      in.view = s * p + std::sqrt(1 - s * s) * r;
    }
    inputs.push_back(in);
  }
  return inputs;
}

struct EvalRow {
  std::string example;
  int configs = 0;
  int controlPoints = 0;
  InputSet set = InputSet::Hemisphere;
  double insideShare = 0;
  double perSecond = 0;  // median over trials, wall time
  double minPerSecond = 0;
  double maxPerSecond = 0;
  double perCpuSecond = 0;  // median over trials, thread CPU time
};

// Keeps the compiler from discarding the evaluations.
volatile double gSink = 0;

// One example and input set; trials run round-robin over all of them (see FitJob).
struct EvalJob {
  const glint::HighlightEvaluator* evaluator = nullptr;
  const std::vector<glint::ShadingInputs>* inputs = nullptr;
  EvalRow row;
  std::vector<double> rates, cpuRates;
};

void runEvalJobs(std::vector<EvalJob>& jobs, double trialSeconds, int trials) {
  for (EvalJob& job : jobs) {
    int inside = 0;
    for (const glint::ShadingInputs& in : *job.inputs)
      inside += job.evaluator->sample(in).inside ? 1 : 0;
    job.row.insideShare = static_cast<double>(inside) / static_cast<double>(job.inputs->size());
  }
  for (int trial = 0; trial < trials; ++trial) {
    for (EvalJob& job : jobs) {
      double sum = 0;
      long long evaluations = 0;
      const double cpuStart = threadCpuMs();
      const Clock::time_point start = Clock::now();
      double seconds = 0;
      do {
        for (const glint::ShadingInputs& in : *job.inputs) {
          const glint::Rgb c = job.evaluator->highlight(in);
          sum += c.x + c.y + c.z;
        }
        evaluations += static_cast<long long>(job.inputs->size());
        seconds = elapsedMs(start) / 1000.0;
      } while (seconds < trialSeconds);
      const double cpuSeconds = (threadCpuMs() - cpuStart) / 1000.0;
      gSink = gSink + sum;
      job.rates.push_back(static_cast<double>(evaluations) / seconds);
      job.cpuRates.push_back(static_cast<double>(evaluations) / cpuSeconds);
    }
  }
  for (EvalJob& job : jobs) {
    job.row.perSecond = median(job.rates);
    job.row.perCpuSecond = median(job.cpuRates);
    job.row.minPerSecond = *std::min_element(job.rates.begin(), job.rates.end());
    job.row.maxPerSecond = *std::max_element(job.rates.begin(), job.rates.end());
  }
}

struct MemoryRow {
  std::string example;
  int configs = 0;
  int controlPoints = 0;
  int layerSize = 0;
  glint::GpuMemoryReport memory;
};

// ---------------------------------------------------------------------------------------------
// The machine, for the record.

struct Machine {
  std::string cpu = "unknown CPU";
  int cores = 0;
  std::string os = "unknown OS";
  std::string compiler;
  std::string buildType;
  std::string ceres;
  std::string sparse;
  std::string date;
  std::string loadStart;  // /proc/loadavg's 1-minute figure
  std::string loadEnd;
};

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string oneMinute;
  in >> oneMinute;
  return oneMinute.empty() ? "?" : oneMinute;
}

Machine describeMachine() {
  Machine m;
  const std::string model = glint::bench::firstLineWith("/proc/cpuinfo", "model name");
  if (const auto colon = model.find(':'); colon != std::string::npos)
    m.cpu = glint::bench::trim(model.substr(colon + 1));
  {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("processor", 0) == 0) ++m.cores;
    if (m.cores == 0) m.cores = static_cast<int>(std::thread::hardware_concurrency());
  }
  std::string os = glint::bench::firstLineWith("/etc/os-release", "PRETTY_NAME=");
  if (!os.empty()) {
    os = os.substr(std::string("PRETTY_NAME=").size());
    os.erase(std::remove(os.begin(), os.end(), '"'), os.end());
    m.os = os;
  }
#if defined(__clang__)
  m.compiler = std::string("Clang ") + __clang_version__;
#elif defined(__GNUC__)
  m.compiler = std::string("GCC ") + __VERSION__;
#else
  m.compiler = "unknown compiler";
#endif
  m.buildType = GLINT_BUILD_TYPE;
  if (m.buildType.empty()) m.buildType = "(no CMAKE_BUILD_TYPE)";
#ifndef NDEBUG
  m.buildType += ", assertions on";
#endif
  m.ceres = GLINT_CERES_VERSION;
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE))
    m.sparse = "SuiteSparse";
  else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE))
    m.sparse = "Eigen sparse";
  else
    m.sparse = "none (sparse-normal-cholesky falls back to DENSE_QR)";
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::gmtime(&now));
  m.date = buf;
  m.loadStart = loadAverage();
  return m;
}

// ---------------------------------------------------------------------------------------------
// SVG: accuracy against time, log-log, one polyline per shape for the default solver.

struct PlotPoint {
  double x, y;
  std::string label;
};

struct PlotSeries {
  std::string name;
  std::string color;
  std::vector<PlotPoint> points;
};

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else
      out += c;
  }
  return out;
}

std::string decadeLabel(int exponent) {
  if (exponent >= 0 && exponent <= 3) return format("%.0f", std::pow(10.0, exponent));
  if (exponent == -1) return "0.1";
  if (exponent == -2) return "0.01";
  return "1e" + std::to_string(exponent);
}

std::string plotSvg(const std::vector<PlotSeries>& series, const std::string& title,
                    const std::string& xLabel, const std::string& yLabel,
                    std::optional<double> xMarker, const std::string& markerLabel) {
  // Data range in decades, padded so no point sits on the frame.
  double xMin = HUGE_VAL, xMax = -HUGE_VAL, yMin = HUGE_VAL, yMax = -HUGE_VAL;
  for (const PlotSeries& s : series)
    for (const PlotPoint& p : s.points) {
      if (!(p.x > 0) || !(p.y > 0)) continue;
      xMin = std::min(xMin, p.x);
      xMax = std::max(xMax, p.x);
      yMin = std::min(yMin, p.y);
      yMax = std::max(yMax, p.y);
    }
  if (xMarker) {
    xMin = std::min(xMin, *xMarker);
    xMax = std::max(xMax, *xMarker);
  }
  if (!(xMin <= xMax)) xMin = 0.1, xMax = 10;
  if (!(yMin <= yMax)) yMin = 1e-6, yMax = 1e-2;
  const int x0 = static_cast<int>(std::floor(std::log10(xMin) - 0.05));
  const int x1 = std::max(static_cast<int>(std::ceil(std::log10(xMax) + 0.05)), x0 + 1);
  const int y0 = static_cast<int>(std::floor(std::log10(yMin) - 0.05));
  const int y1 = std::max(static_cast<int>(std::ceil(std::log10(yMax) + 0.05)), y0 + 1);

  constexpr double kWidth = 860, kHeight = 560;
  constexpr double kLeft = 90, kRight = 640, kTop = 60, kBottom = 490;
  const auto px = [&](double x) {
    return kLeft + (std::log10(x) - x0) / (x1 - x0) * (kRight - kLeft);
  };
  const auto py = [&](double y) {
    return kBottom - (std::log10(y) - y0) / (y1 - y0) * (kBottom - kTop);
  };
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(1);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth << "\" height=\"" << kHeight
    << "\" viewBox=\"0 0 " << kWidth << ' ' << kHeight
    << "\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"13\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << (kLeft + kRight) / 2
    << "\" y=\"30\" text-anchor=\"middle\" "
       "font-size=\"16\" font-weight=\"bold\">"
    << xmlEscape(title) << "</text>\n";
  // Grid and ticks: a line per decade, light lines at 2..9.
  for (int e = x0; e <= x1; ++e) {
    for (int m = 1; m <= 9 && (e < x1 || m == 1); ++m) {
      const double x = px(m * std::pow(10.0, e));
      o << "<line x1=\"" << x << "\" y1=\"" << kTop << "\" x2=\"" << x << "\" y2=\"" << kBottom
        << "\" stroke=\"" << (m == 1 ? "#bbb" : "#eee") << "\"/>\n";
    }
    o << "<text x=\"" << px(std::pow(10.0, e)) << "\" y=\"" << kBottom + 20
      << "\" text-anchor=\"middle\">" << decadeLabel(e) << "</text>\n";
    // Few decades: label 2 and 5 too, or the axis reads as two numbers.
    if (x1 - x0 <= 2 && e < x1)
      for (int m : {2, 5})
        o << "<text x=\"" << px(m * std::pow(10.0, e)) << "\" y=\"" << kBottom + 20
          << "\" text-anchor=\"middle\" fill=\"#555\">"
          << format(e < 0 ? "%.2g" : "%.0f", m * std::pow(10.0, e)) << "</text>\n";
  }
  for (int e = y0; e <= y1; ++e) {
    for (int m = 1; m <= 9 && (e < y1 || m == 1); ++m) {
      const double y = py(m * std::pow(10.0, e));
      o << "<line x1=\"" << kLeft << "\" y1=\"" << y << "\" x2=\"" << kRight << "\" y2=\"" << y
        << "\" stroke=\"" << (m == 1 ? "#bbb" : "#eee") << "\"/>\n";
    }
    o << "<text x=\"" << kLeft - 8 << "\" y=\"" << py(std::pow(10.0, e)) + 4
      << "\" text-anchor=\"end\">" << decadeLabel(e) << "</text>\n";
  }
  o << "<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << kRight - kLeft
    << "\" height=\"" << kBottom - kTop << "\" fill=\"none\" stroke=\"#333\"/>\n";
  o << "<text x=\"" << (kLeft + kRight) / 2 << "\" y=\"" << kBottom + 45
    << "\" text-anchor=\"middle\">" << xmlEscape(xLabel) << "</text>\n";
  o << "<text transform=\"translate(28 " << (kTop + kBottom) / 2
    << ") rotate(-90)\" text-anchor=\"middle\">" << xmlEscape(yLabel) << "</text>\n";
  if (xMarker) {
    const double x = px(*xMarker);
    o << "<line x1=\"" << x << "\" y1=\"" << kTop << "\" x2=\"" << x << "\" y2=\"" << kBottom
      << "\" stroke=\"#c00\" stroke-dasharray=\"6 4\"/>\n";
    o << "<text x=\"" << x - 4 << "\" y=\"" << kTop + 14
      << "\" text-anchor=\"end\" fill=\"#c00\" font-size=\"12\">" << xmlEscape(markerLabel)
      << "</text>\n";
  }
  // Point labels are placed greedily at the first candidate offset whose box overlaps no
  // point and no label placed before it: points of one shape often sit close together.
  struct Box {
    double x0, y0, x1, y1;
    // With a 2-pixel margin, so that neighbouring labels do not read as one number.
    bool overlaps(const Box& b) const {
      return x0 < b.x1 + 2 && b.x0 < x1 + 2 && y0 < b.y1 + 2 && b.y0 < y1 + 2;
    }
  };
  std::vector<Box> taken;
  for (const PlotSeries& s : series)
    for (const PlotPoint& p : s.points)
      if (p.x > 0 && p.y > 0) taken.push_back({px(p.x) - 4, py(p.y) - 4, px(p.x) + 4, py(p.y) + 4});
  std::ostringstream labels;
  labels.setf(std::ios::fixed);
  labels.precision(1);
  constexpr double kCharWidth = 6.5, kLabelHeight = 11;
  const double offsets[][2] = {{6, -6},  {6, 14}, {-6, -6}, {-6, 14}, {8, 4},    {-8, 4},
                               {0, -10}, {0, 19}, {6, -18}, {6, 26},  {-6, -18}, {-6, 26}};
  for (const PlotSeries& s : series) {
    o << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"2\" points=\"";
    for (const PlotPoint& p : s.points)
      if (p.x > 0 && p.y > 0) o << px(p.x) << ',' << py(p.y) << ' ';
    o << "\"/>\n";
    for (const PlotPoint& p : s.points) {
      if (!(p.x > 0) || !(p.y > 0)) continue;
      const double cx = px(p.x), cy = py(p.y);
      o << "<circle cx=\"" << cx << "\" cy=\"" << cy << "\" r=\"4\" fill=\"" << s.color << "\"/>\n";
      const double width = kCharWidth * static_cast<double>(p.label.size());
      Box chosen{};
      bool leftAligned = true;
      for (std::size_t i = 0; i <= std::size(offsets); ++i) {
        // No free candidate: the first one, overlapping.
        const auto& off = offsets[i < std::size(offsets) ? i : 0];
        const double ax = cx + off[0], baseline = cy + off[1];
        const bool left = off[0] >= 0;
        const Box box{left ? ax : ax - width, baseline - kLabelHeight + 2, left ? ax + width : ax,
                      baseline + 2};
        chosen = box;
        leftAligned = left;
        if (i == std::size(offsets) ||
            std::none_of(taken.begin(), taken.end(), [&](const Box& t) { return t.overlaps(box); }))
          break;
      }
      taken.push_back(chosen);
      labels << "<text x=\"" << (leftAligned ? chosen.x0 : chosen.x1) << "\" y=\"" << chosen.y1 - 2
             << "\" font-size=\"11\" fill=\"" << s.color << "\" text-anchor=\""
             << (leftAligned ? "start" : "end") << "\">" << xmlEscape(p.label) << "</text>\n";
    }
  }
  o << labels.str();
  // Legend, right of the plot.
  double ly = kTop + 10;
  o << "<text x=\"" << kRight + 25 << "\" y=\"" << ly << "\" font-weight=\"bold\">shape</text>\n";
  for (const PlotSeries& s : series) {
    ly += 24;
    o << "<line x1=\"" << kRight + 25 << "\" y1=\"" << ly - 4 << "\" x2=\"" << kRight + 55
      << "\" y2=\"" << ly - 4 << "\" stroke=\"" << s.color << "\" stroke-width=\"2\"/>\n";
    o << "<circle cx=\"" << kRight + 40 << "\" cy=\"" << ly - 4 << "\" r=\"4\" fill=\"" << s.color
      << "\"/>\n";
    o << "<text x=\"" << kRight + 62 << "\" y=\"" << ly << "\">" << xmlEscape(s.name)
      << "</text>\n";
  }
  ly += 34;
  o << "<text x=\"" << kRight + 25 << "\" y=\"" << ly
    << "\" font-size=\"11\" fill=\"#555\">labels: control points N</text>\n";
  o << "</svg>\n";
  return o.str();
}

// ---------------------------------------------------------------------------------------------
// Markdown.

bool writeFile(const std::filesystem::path& path, const std::string& text) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  return static_cast<bool>(out);
}

const char* verdict(bool met) {
  return met ? "met" : "NOT met";
}

struct Results {
  Machine machine;
  std::string command;
  int repetitions = 0;
  bool quick = false;
  std::vector<Shape> shapes;
  std::vector<int> controlPointCounts;
  FitGrid grid;
  std::vector<KnobRow> continuity;
  std::vector<KnobRow> smoothness;
  std::vector<KnobRow> samples;
  std::vector<KnobRow> starts;
  std::vector<StrayRow> stray;
  std::vector<double> rounds;  // seconds per round of fits
  int evaluatorInputs = 0;
  std::vector<EvalRow> evaluator;
  std::vector<MemoryRow> memory;
  std::string svgName;
};

const FitCell* findCell(const Results& r, const std::string& shape, int n, FitLinearSolver solver) {
  const auto byShape = r.grid.find(shape);
  if (byShape == r.grid.end()) return nullptr;
  const auto byN = byShape->second.find(n);
  if (byN == byShape->second.end()) return nullptr;
  const auto cell = byN->second.find(solver);
  return cell == byN->second.end() || !cell->second.ok ? nullptr : &cell->second;
}

// Ceres iterations, flagged when the solve stopped without converging (iteration limit).
std::string iterationsText(const FitCell& c) {
  return std::to_string(c.iterations) + (c.converged ? "" : " (not converged)");
}

// Slowest over fastest round of fits above which the run counts as unsteady. Host-level load
// (other virtual machines) slows wall and CPU time alike and shows only here.
constexpr double kUnsteadyRounds = 1.25;

// The factor by which wall time exceeds thread CPU time above which the run counts as contended.
constexpr double kContendedRatio = 1.2;

std::string markdownSection(const Results& r) {
  const FitLinearSolver defaultSolver = FitOptions{}.solver;
  std::ostringstream o;
  o << "## Core: fitting and the reference evaluator\n\n";
  // The CMake target passes a build directory relative to the repository root.
  const bool fromRoot =
      r.command.rfind("cmake --build ", 0) == 0 && r.command.rfind("cmake --build /", 0) != 0;
  o << "Written by `bench/fit_bench.cpp`, run as `" << r.command << "`"
    << (fromRoot ? " from the repository root" : "") << " on " << r.machine.date << ": "
    << r.machine.cpu << ", " << r.machine.cores << " cores, " << r.machine.os << ", "
    << r.machine.compiler << ", build type " << r.machine.buildType << ", Ceres " << r.machine.ceres
    << " (sparse backend: " << r.machine.sparse << "). "
    << "One thread throughout (the fit runs Ceres with one thread, as the server does).\n\n"
    << "The machine is shared and noisy (1-minute load average " << r.machine.loadStart
    << " at the start of the run and " << r.machine.loadEnd << " at the end, on " << r.machine.cores
    << " cores): every time is a median of " << r.repetitions
    << " repetitions after one warm-up, taken round-robin over all cells (each round fits "
       "every cell once) so that a burst of load spreads over all cells instead of spoiling a "
       "few; evaluator trials likewise. Wall time is what a user waits; the thread's CPU time, "
       "shown beside it, leaves out time the thread spent descheduled, though not the slowdown "
       "from neighbours sharing caches or the host (so it is not immune to load either).\n";
  if (!r.rounds.empty()) {
    const double fastest = *std::min_element(r.rounds.begin(), r.rounds.end());
    const double slowest = *std::max_element(r.rounds.begin(), r.rounds.end());
    o << "\nEach round of fits does the same work; the " << r.rounds.size() << " rounds took "
      << format("%.2f", fastest) << " to " << format("%.2f", slowest) << " s (median "
      << format("%.2f", median(r.rounds)) << " s)"
      << (slowest > kUnsteadyRounds * fastest
              ? ": the machine's speed changed during the run, so treat small differences "
                "between cells, and verdicts near their line, with care.\n"
              : ".\n");
  }
  if (r.quick) o << "\n**Quick smoke run (1 repetition, few cells): not a measurement.**\n";
  o << "\n";

  // Targets, computed.
  o << "### Targets\n\n";
  o << "| target | median wall time | verdict | median thread CPU time | verdict on CPU time "
       "|\n|---|---|---|---|---|\n";
  double contention = 1;
  {
    double worstWall = -1, worstCpu = -1, worstSolve = -1;
    std::string wallShape, cpuShape;
    bool all = true;
    for (const Shape& s : r.shapes) {
      const FitCell* c = findCell(r, s.id, kDefaultControlPoints, defaultSolver);
      if (!c) {
        all = false;
        continue;
      }
      if (c->fitMs > worstWall) worstWall = c->fitMs, wallShape = s.title;
      if (c->cpuMs > worstCpu) worstCpu = c->cpuMs, cpuShape = s.title;
      worstSolve = std::max(worstSolve, c->solveMs);
      contention = std::max(contention, c->fitMs / c->cpuMs);
    }
    o << "| default fit (" << kDefaultControlPoints << " control points, "
      << FitOptions{}.maxSamples << " samples, " << glint::toString(defaultSolver)
      << "): whole `fitCurve` <= " << ms(kFitTargetMs) << " ms on each of the " << r.shapes.size()
      << " shapes | " << ms(worstWall) << " ms worst (" << wallShape << "; Ceres solve alone "
      << ms(worstSolve) << " ms worst) | "
      << verdict(all && worstWall >= 0 && worstWall <= kFitTargetMs) << " | " << ms(worstCpu)
      << " ms worst (" << cpuShape << ") | "
      << verdict(all && worstCpu >= 0 && worstCpu <= kFitTargetMs) << " |\n";
  }
  for (const EvalRow& e : r.evaluator) {
    if (e.example != "fig7-trefoil") continue;
    o << "| reference evaluator, fig7-trefoil (" << e.configs << " configurations), "
      << toString(e.set) << " inputs: >= " << format("%.0f", kEvaluatorTargetPerSec / 1e6)
      << " M evaluations/s on one core | " << format("%.2f", e.perSecond / 1e6) << " M/s | "
      << verdict(e.perSecond >= kEvaluatorTargetPerSec) << " | "
      << format("%.2f", e.perCpuSecond / 1e6) << " M/s | "
      << verdict(e.perCpuSecond >= kEvaluatorTargetPerSec) << " |\n";
  }
  o << "\n";
  if (contention > kContendedRatio)
    o << "Wall time ran up to " << format("%.1f", contention)
      << " times the CPU time on the default fit: the cores were shared during this run, so "
         "the wall-time verdicts say as much about the other tenants as about the code. The "
         "CPU-time verdicts are nearer to an idle machine, but neighbours slow the CPU time "
         "too: rerun on a quiet machine before reading a verdict close to its line.\n\n";

  // Plot.
  o << "### Accuracy against time\n\n";
  o << "![RMS error against the true shape versus median Ceres solve time, per shape, "
    << glint::toString(defaultSolver) << "](" << r.svgName << ")\n\n";
  o << "Error is the RMS of `d(theta) - r_true(theta)` at " << kTruthAngles
    << " uniform angles against the shape the stroke was drawn from (for the noisy sketch: the "
       "blob without its jitter). The fit's own residual (`FitReport::rms`, against its samples) "
       "is not used for it: that one keeps falling as a fit follows noise. Times: *solve* is the "
       "median of `FitReport::solveMs` (the Ceres solve, wall time), *fit* the median wall time "
       "of the whole `fitCurve` call (resampling, coverage, problem construction, solve, report), "
       "*CPU* the median thread CPU time of that call.\n\n";

  // Findings, computed from the tables below.
  o << "Read from the tables below:\n\n";
  {
    o << "- Lowest error against the truth with " << glint::toString(defaultSolver) << ":";
    bool first = true;
    for (const Shape& s : r.shapes) {
      int bestN = 0;
      double best = HUGE_VAL;
      for (int n : r.controlPointCounts)
        if (const FitCell* c = findCell(r, s.id, n, defaultSolver); c && c->rmsTruth < best)
          best = c->rmsTruth, bestN = n;
      if (bestN == 0) continue;
      o << (first ? " " : "; ") << s.title << " at N = " << bestN << " (" << sci(best) << ")";
      first = false;
    }
    o << ".\n";
  }
  {
    double lo = HUGE_VAL, hi = 0;
    for (const Shape& s : r.shapes) {
      const FitCell* qr = findCell(r, s.id, kDefaultControlPoints, FitLinearSolver::DenseQr);
      const FitCell* d = findCell(r, s.id, kDefaultControlPoints, defaultSolver);
      if (!qr || !d) continue;
      lo = std::min(lo, qr->solveMs / d->solveMs);
      hi = std::max(hi, qr->solveMs / d->solveMs);
    }
    if (hi > 0)
      o << "- At N = " << kDefaultControlPoints << ", dense-qr's solve takes " << format("%.0f", lo)
        << " to " << format("%.0f", hi) << " times as long as " << glint::toString(defaultSolver)
        << "'s, for the same error.\n";
  }
  const auto knobPair = [&](const std::vector<KnobRow>& rows, const std::string& shape, int n,
                            const std::string& off, const std::string& name) {
    const KnobRow *a = nullptr, *b = nullptr;
    for (const KnobRow& k : rows) {
      if (k.shape != shape || k.controlPoints != n || !k.cell.ok) continue;
      if (k.knob == off) a = &k;
      if (k.isDefault) b = &k;
    }
    if (a && b)
      o << "- " << shape << ", N = " << n << ": " << name << " at its default gives "
        << sci(b->cell.rmsTruth) << " against the truth, " << off << " gives "
        << sci(a->cell.rmsTruth) << ".\n";
  };
  for (const KnobRow& k : r.continuity)
    if (k.isDefault)
      knobPair(r.continuity, k.shape, k.controlPoints, "continuityWeight = 0", "continuityWeight");
  for (const KnobRow& k : r.smoothness)
    if (k.isDefault)
      knobPair(r.smoothness, k.shape, k.controlPoints, "smoothnessWeight = 0", "smoothnessWeight");
  o << "\n";

  // Per shape tables.
  o << "### Fits by shape, control points and linear solver\n\n";
  o << "Default options otherwise (" << FitOptions{}.maxSamples << " samples, continuityWeight "
    << FitOptions{}.continuityWeight << ", smoothnessWeight " << FitOptions{}.smoothnessWeight
    << ", Cauchy loss scale " << FitOptions{}.lossScale
    << "). Per solver: RMS error vs truth, median solve ms, median fit ms (wall), median fit CPU "
       "ms. *it.* is the number of Ceres iterations with "
    << glint::toString(defaultSolver) << ".\n\n";
  bool anyReduced = false;
  for (const Shape& s : r.shapes) {
    o << "#### " << s.title << "\n\n" << s.description << ".\n\n";
    o << "| N | it. |";
    for (FitLinearSolver solver : kSolvers) {
      const std::string name = glint::toString(solver);
      o << ' ' << name << " RMS | solve | fit | CPU |";
    }
    o << "\n|---:|---:|";
    for (std::size_t i = 0; i < kSolvers.size(); ++i) o << "---:|---:|---:|---:|";
    o << "\n";
    for (int n : r.controlPointCounts) {
      const FitCell* d = findCell(r, s.id, n, defaultSolver);
      o << "| " << n << " | " << (d ? iterationsText(*d) : "-") << " |";
      for (FitLinearSolver solver : kSolvers) {
        const FitCell& c = r.grid.at(s.id).at(n).at(solver);
        if (!c.ok) {
          o << " failed: " << c.error << " | - | - | - |";
          continue;
        }
        const std::string mark = c.reduced ? " \\*" : "";
        anyReduced = anyReduced || c.reduced;
        o << ' ' << sci(c.rmsTruth) << " | " << ms(c.solveMs) << mark << " | " << ms(c.fitMs)
          << mark << " | " << ms(c.cpuMs) << mark << " |";
      }
      o << "\n";
    }
    o << "\n";
  }
  if (anyReduced)
    o << "\\* slow: the warm-up fit took over " << ms(kSlowFitMs) << " ms, so this cell is the "
      << "median of " << kSlowRepetitions << " repetitions only.\n\n";

  // Knobs.
  const auto knobTable = [&](const std::vector<KnobRow>& rows) {
    o << "| shape | N | setting | RMS vs truth | RMS vs samples | it. | solve ms | fit ms (p25 "
         "to p75) | CPU ms |\n|---|---:|---|---:|---:|---:|---:|---:|---:|\n";
    for (const KnobRow& k : rows) {
      const FitCell& c = k.cell;
      o << "| " << k.shape << " | " << k.controlPoints << " | " << k.knob
        << (k.isDefault ? " (default)" : "") << " | ";
      if (!c.ok) {
        o << "failed: " << c.error << " | | | | | |\n";
        continue;
      }
      o << sci(c.rmsTruth) << " | " << sci(c.rmsSamples) << " | " << iterationsText(c) << " | "
        << ms(c.solveMs) << " | " << ms(c.fitMs) << " (" << ms(c.fitP25) << " to " << ms(c.fitP75)
        << ") | " << ms(c.cpuMs) << " |\n";
    }
    o << "\n";
  };
  o << "### Knobs that trade accuracy for time\n\n";
  o << "All with " << glint::toString(defaultSolver) << ".\n\n";
  o << "**Tangent continuity** (`FitOptions::continuityWeight`, lambda_c): at 0 every control "
       "point may keep a corner (left tangent != right tangent). The rectangle is here because "
       "its corners are real.\n\n";
  knobTable(r.continuity);
  o << "**Smoothness** (`FitOptions::smoothnessWeight`, lambda_s): the second difference of rho "
       "and the tangents against the central slope. It fills angular gaps the stroke leaves; it "
       "also pulls on every curved or cornered part of a stroke that has no gap.\n\n";
  knobTable(r.smoothness);
  o << "**Samples** (`FitOptions::maxSamples`, the arc-length resampling of the stroke) at N = "
    << kDefaultControlPoints << ":\n\n";
  knobTable(r.samples);
  o << "**Start** (`FitOptions::linearStart`): a whole fit first steps to the least-squares "
       "minimum of its linear residuals (no loss, no bounds), and Ceres only settles the Cauchy "
       "loss and the bounds; `false` starts Ceres from the mean radius near each control point "
       "(the start before issue 18). At N = "
    << kDefaultControlPoints << ":\n\n";
  knobTable(r.starts);

  // Stray points and jitter.
  o << "### Stray points and hand jitter\n\n";
  o << "A circle of radius " << kStrayCircleRadius << " drawn with " << kStrayCirclePoints
    << " points, Gaussian jitter sigma per coordinate (seeded), and 0, 1 or 8 points (indices 37 "
       "+ 71 k) moved out to radius "
    << kGlitchRadius
    << " along their own angle: the measured cases of issue 11. Each stroke is fitted with the "
       "defaults (N = "
    << kDefaultControlPoints
    << "), with the stroke's analysis on (`FitOptions::cleanStroke`, the default: stray points "
       "dropped, coverage tolerant of the measured jitter) and off (the stroke as drawn: "
       "arc-length resampling and the Cauchy loss alone, every angular reversal a fold; the "
       "curve the fit gave before the analysis existed). *max vs truth* is the largest `|d(theta) "
       "- 0.3|`; *dropped* the "
       "points the fit dropped; *fold?* whether the report says \"not star-shaped\" (*overlap at "
       "jitter 0* is the share of angles the stroke covers more than once when every reversal "
       "counts). Times as above, all with "
    << glint::toString(defaultSolver) << ".\n\n";
  o << "| glitches | sigma | overlap at jitter 0 | analysis | RMS vs truth | max vs truth | "
       "dropped | fold? | it. | fit ms (p25 to p75) | CPU ms |\n"
       "|---:|---:|---:|---|---:|---:|---:|---|---:|---:|---:|\n";
  for (const StrayRow& row : r.stray) {
    for (const FitCell* c : {&row.on, &row.off}) {
      o << "| " << row.glitches << " | " << format("%g", row.sigma) << " | "
        << format("%.0f%%", row.overlapAtZeroJitter * 100) << " | " << (c == &row.on ? "on" : "off")
        << " | ";
      if (!c->ok) {
        o << "failed: " << c->error << " | | | | | | |\n";
        continue;
      }
      o << sci(c->rmsTruth) << " | " << sci(c->maxTruth) << " | " << c->dropped << " | "
        << (c->foldNote ? "yes" : "no") << " | " << iterationsText(*c) << " | " << ms(c->fitMs)
        << " (" << ms(c->fitP25) << " to " << ms(c->fitP75) << ") | " << ms(c->cpuMs) << " |\n";
    }
  }
  o << "\n";
  {
    // Read from the table: the worst error with and without detection over the glitchy strokes,
    // and the price in time on the clean ones.
    double worstOn = 0, worstOff = 0, cleanOn = 0, cleanOff = 0;
    bool anyFold = false;
    int jittery = 0, foldedOff = 0;
    for (const StrayRow& row : r.stray) {
      if (!row.on.ok || !row.off.ok) continue;
      anyFold = anyFold || row.on.foldNote;
      if (row.sigma > 0) ++jittery, foldedOff += row.off.foldNote;
      if (row.glitches > 0) {
        worstOn = std::max(worstOn, row.on.maxTruth);
        worstOff = std::max(worstOff, row.off.maxTruth);
      } else {
        cleanOn = std::max(cleanOn, row.on.cpuMs / row.off.cpuMs);
        cleanOff = std::max(cleanOff, row.on.maxTruth);
      }
    }
    o << "With glitches, the largest error against the circle is " << sci(worstOn)
      << " with the analysis and " << sci(worstOff) << " without; without glitches the fits with "
      << "the analysis stay within " << sci(cleanOff) << " of the circle, at up to "
      << format("%.2f", cleanOn) << " times the CPU time of the fit without it. "
      << (anyFold ? "Some stroke is called not star-shaped with the analysis: a false warning. "
                  : "With the analysis no stroke is called not star-shaped")
      << "; without it, " << foldedOff << " of the " << jittery << " jittery strokes are.\n\n";
  }

  // Evaluator.
  o << "### Reference evaluator\n\n";
  o << "`HighlightEvaluator::highlight()` (the hot path, no pick info) over a precomputed array "
       "of "
    << r.evaluatorInputs
    << " random (N, T, L, V), one thread, median of the trials. Inputs always have N.L > 0. "
       "*hemisphere*: L and V uniform over N's hemisphere (most points fall outside the curve "
       "and skip the layer lookups); *near mirror*: V within about 17 degrees of R (most points "
       "inside: every configuration's colour and intensity layers are sampled). *inside* is the "
       "share of inputs inside the curve.\n\n";
  o << "| example | configurations | control points | inputs | inside | M evaluations/s, wall "
       "(min to max) | M evaluations/s, CPU | ns per evaluation, CPU |\n"
       "|---|---:|---:|---|---:|---:|---:|---:|\n";
  for (const EvalRow& e : r.evaluator)
    o << "| " << e.example << " | " << e.configs << " | " << e.controlPoints << " | "
      << toString(e.set) << " | " << format("%.0f%%", e.insideShare * 100) << " | "
      << format("%.2f", e.perSecond / 1e6) << " (" << format("%.2f", e.minPerSecond / 1e6) << " to "
      << format("%.2f", e.maxPerSecond / 1e6) << ") | " << format("%.2f", e.perCpuSecond / 1e6)
      << " | " << format("%.0f", 1e9 / e.perCpuSecond) << " |\n";
  o << "\n";

  // Memory.
  o << "### GPU memory per example\n\n";
  o << "`gpuMemory()`: curve segments as one vec4 of floats each per configuration, plus one "
       "per angle (a storage buffer); a layer that has a vector description (a fill and at most "
       "4 layer-space gradients: layer_description.h) as its gradients' parameters in a storage "
       "buffer (32 bytes a gradient and 16 a stop), evaluated in the shader; a uniform layer as "
       "its constant; the other layers in one texture array, one slice per configuration that "
       "has one of them, in the size and format `chooseLayerStorage()` picks (layer_storage.h: "
       "reduced sides and 8 bits where one 8-bit sRGB step holds everywhere in layer space). "
       "These are the bytes the renderer uploads. The paper quotes \"less than 40 KB\" for 20 "
       "to 60 control points and 3 configurations; the layer-storage section below prices the "
       "other layouts.\n\n";
  o << "| example | configurations | control points | layer size | stored layers | curve bytes | "
       "layer bytes | parameter bytes | total bytes | textured layers "
       "|\n|---|---:|---:|---:|---|---:|---:|---:|---:|---|\n";
  for (const MemoryRow& m : r.memory) {
    std::string textured;
    if (m.memory.colorTextured) textured = "colour";
    if (m.memory.intensityTextured) textured += textured.empty() ? "intensity" : ", intensity";
    if (textured.empty()) textured = "none";
    const glint::LayerStorage& st = m.memory.storage;
    std::string stored = "none";
    if (st.channels != glint::LayerChannels::None)
      stored = std::string(st.channels == glint::LayerChannels::Intensity ? "R" : "RGBA") +
               (st.precision == glint::TexelPrecision::Half ? " half, " : " 8-bit, ") +
               std::to_string(st.width) + " x " + std::to_string(st.height) + ", " +
               std::to_string(st.sliceCount()) + (st.sliceCount() == 1 ? " slice" : " slices");
    o << "| " << m.example << " | " << m.configs << " | " << m.controlPoints << " | " << m.layerSize
      << " | " << stored << " | " << m.memory.curveBytes << " | " << m.memory.layerBytes << " | "
      << m.memory.parameterBytes << " | " << m.memory.totalBytes() << " ("
      << format("%.1f", static_cast<double>(m.memory.totalBytes()) / 1024.0) << " KiB) | "
      << textured << " |\n";
  }
  // Issue 18's target: each of the paper's examples (and the default) <= 40 KB on the GPU.
  constexpr std::size_t kGpuTargetBytes = 40000;
  std::string over;
  int met = 0;
  for (const MemoryRow& m : r.memory) {
    if (m.memory.totalBytes() <= kGpuTargetBytes) {
      ++met;
      continue;
    }
    const std::string painted = m.memory.colorTextured && m.memory.intensityTextured
                                    ? "colour and intensity layers are"
                                : m.memory.colorTextured ? "colour layer is"
                                                         : "intensity layer is";
    over += (over.empty() ? "" : "; ") + m.example + ", " + std::to_string(m.memory.totalBytes()) +
            " bytes: its " + painted +
            " painted, not only gradients, so it stays texels, at the smallest size and format "
            "within one 8-bit step (the layer-storage section prices the others)";
  }
  o << "\nTarget (issue 18): each example <= " << kGpuTargetBytes << " bytes on the GPU: "
    << (over.empty() ? std::string("met for all ") + std::to_string(met)
                     : "met for " + std::to_string(met) + " of " + std::to_string(r.memory.size()) +
                           ", NOT met for " + over)
    << ".\n";
  return o.str();
}

// ---------------------------------------------------------------------------------------------

struct Args {
  std::string markdown;
  std::string svg;
  std::string command;
  int repetitions = 15;
  bool quick = false;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "fit_bench: %s\nusage: fit_bench [--markdown PATH] [--svg PATH] [--command TEXT] "
               "[--reps N] [--quick]\n",
               why);
  std::exit(2);
}

Args parseArgs(int argc, char** argv) {
  Args a;
  std::string invoked = argv[0];
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) != "--command")
      invoked += std::string(" ") + argv[i];
    else
      ++i;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + arg).c_str());
      return argv[++i];
    };
    if (arg == "--markdown")
      a.markdown = value();
    else if (arg == "--svg")
      a.svg = value();
    else if (arg == "--command")
      a.command = value();
    else if (arg == "--reps")
      a.repetitions = std::max(1, std::atoi(value().c_str()));
    else if (arg == "--quick")
      a.quick = true;
    else
      usage(("unknown argument " + arg).c_str());
  }
  if (a.quick) a.repetitions = 1;
  if (a.command.empty()) a.command = invoked;
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parseArgs(argc, argv);
  const Clock::time_point runStart = Clock::now();
  Results r;
  r.machine = describeMachine();
  r.command = args.command;
  r.repetitions = args.repetitions;
  r.quick = args.quick;
  r.shapes = makeShapes();
  r.controlPointCounts = args.quick ? kQuickControlPointCounts : kControlPointCounts;
  r.svgName = args.svg.empty() ? "fit-accuracy-time.svg"
                               : std::filesystem::path(args.svg).filename().string();
  std::printf("core benchmark: %s, %d cores, %s, %s\n", r.machine.cpu.c_str(), r.machine.cores,
              r.machine.compiler.c_str(), r.machine.buildType.c_str());

  // 1. The fits: the grid (shape x N x solver) and the knobs (default solver), all cells set up
  // first and then measured round-robin (FitJob).
  for (const Shape& s : r.shapes)
    for (int n : r.controlPointCounts)
      for (FitLinearSolver solver : kSolvers) r.grid[s.id][n][solver] = FitCell{};
  const auto shapeById = [&](const std::string& id) -> const Shape& {
    for (const Shape& s : r.shapes)
      if (s.id == id) return s;
    usage("internal: unknown shape");
  };
  // Knob rows, each with its options; jobs point into these vectors once they are complete.
  std::vector<std::pair<const Shape*, FitOptions>> continuityOptions, smoothnessOptions,
      sampleOptions, startOptions;
  // Regularisers at 0 (and lower) against their defaults, on the shapes where they matter: the
  // noisy sketch (noise to suppress), the rectangle (real corners to keep) and, for smoothness,
  // the clean trefoil (curvature the term penalises).
  const std::vector<int> regulariserNs =
      args.quick ? std::vector<int>{60} : std::vector<int>{60, 100};
  const auto weightRows = [&](std::vector<KnobRow>& rows,
                              std::vector<std::pair<const Shape*, FitOptions>>& options,
                              const char* name, double FitOptions::*weight,
                              std::vector<std::string> shapeIds, std::vector<double> values) {
    values.push_back(FitOptions{}.*weight);
    for (const std::string& id : shapeIds) {
      const Shape& s = shapeById(id);
      for (int n : regulariserNs) {
        for (double w : values) {
          FitOptions o;
          o.controlPoints = n;
          o.*weight = w;
          rows.push_back({s.title, n, std::string(name) + " = " + format("%g", w), FitCell{},
                          w == FitOptions{}.*weight});
          options.push_back({&s, o});
        }
      }
    }
  };
  weightRows(r.continuity, continuityOptions, "continuityWeight", &FitOptions::continuityWeight,
             {"sketch", "rectangle"}, {0.0});
  weightRows(r.smoothness, smoothnessOptions, "smoothnessWeight", &FitOptions::smoothnessWeight,
             {"sketch", "rectangle", "trefoil"}, {0.0, FitOptions{}.smoothnessWeight / 10});
  const std::vector<int> sampleCounts =
      args.quick ? std::vector<int>{500, 2000} : std::vector<int>{500, 1000, 2000, 4000};
  for (const Shape& s : r.shapes) {
    for (int m : sampleCounts) {
      FitOptions o;
      o.controlPoints = kDefaultControlPoints;
      o.maxSamples = m;
      r.samples.push_back({s.title, kDefaultControlPoints, "maxSamples = " + std::to_string(m),
                           FitCell{}, m == FitOptions{}.maxSamples});
      sampleOptions.push_back({&s, o});
    }
    for (bool linear : {true, false}) {
      FitOptions o;
      o.controlPoints = kDefaultControlPoints;
      o.linearStart = linear;
      r.starts.push_back({s.title, kDefaultControlPoints,
                          linear ? "linearStart = true" : "linearStart = false", FitCell{},
                          linear == FitOptions{}.linearStart});
      startOptions.push_back({&s, o});
    }
  }
  std::vector<FitJob> jobs;
  for (const Shape& s : r.shapes)
    for (int n : r.controlPointCounts)
      for (FitLinearSolver solver : kSolvers) {
        FitJob job;
        job.shape = &s;
        job.options.controlPoints = n;
        job.options.solver = solver;
        job.cell = &r.grid[s.id][n][solver];
        jobs.push_back(std::move(job));
      }
  const auto knobJobs = [&](std::vector<KnobRow>& rows,
                            const std::vector<std::pair<const Shape*, FitOptions>>& options) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      FitJob job;
      job.shape = options[i].first;
      job.options = options[i].second;
      job.cell = &rows[i].cell;
      jobs.push_back(std::move(job));
    }
  };
  knobJobs(r.continuity, continuityOptions);
  knobJobs(r.smoothness, smoothnessOptions);
  knobJobs(r.samples, sampleOptions);
  knobJobs(r.starts, startOptions);
  // Stray points and jitter: one shape per stroke (a deque: jobs point at them).
  std::deque<Shape> strayShapes;
  const std::vector<int> glitchCounts = args.quick ? std::vector<int>{0, 8} : kGlitchCounts;
  const std::vector<double> jitters = args.quick ? std::vector<double>{0, 0.005} : kJitters;
  for (int g : glitchCounts)
    for (double sigma : jitters) {
      std::vector<Vec2> stroke = glitchyCircle(g, sigma);
      const double overlap = glint::angularCoverage(stroke, true).moreThanOnce;
      strayShapes.push_back({"circle-" + std::to_string(g) + "-" + format("%g", sigma),
                             "Circle with glitches", "", [](double) { return kStrayCircleRadius; },
                             std::move(stroke)});
      r.stray.push_back({g, sigma, overlap, FitCell{}, FitCell{}});
    }
  for (std::size_t i = 0; i < r.stray.size(); ++i)
    for (bool drop : {true, false}) {
      FitJob job;
      job.shape = &strayShapes[i];
      job.options.cleanStroke = drop;
      job.cell = drop ? &r.stray[i].on : &r.stray[i].off;
      jobs.push_back(std::move(job));
    }
  std::printf("  %zu fit cells, %d repetitions each, round-robin\n", jobs.size(), args.repetitions);
  r.rounds = runFitJobs(jobs, args.repetitions);
  for (const FitJob& job : jobs) {
    const FitCell& c = *job.cell;
    std::printf(
        "  %-9s N=%3d %-22s smooth %-6g cont %-4g samples %-5d rms %s  solve %7s  fit "
        "%7s  cpu %7s ms%s%s\n",
        job.shape->id.c_str(), job.options.controlPoints, glint::toString(job.options.solver),
        job.options.smoothnessWeight, job.options.continuityWeight, job.options.maxSamples,
        sci(c.rmsTruth).c_str(), ms(c.solveMs).c_str(), ms(c.fitMs).c_str(), ms(c.cpuMs).c_str(),
        c.reduced ? "  (reduced repetitions)" : "", c.ok ? "" : ("  FAILED: " + c.error).c_str());
  }
  std::fflush(stdout);

  // 2. Reference evaluator and memory.
  constexpr int kInputs = 1 << 14;
  const double trialSeconds = args.quick ? 0.01 : 0.15;
  const int trials = args.quick ? 1 : 9;
  const std::vector<glint::ShadingInputs> hemisphere = makeInputs(InputSet::Hemisphere, kInputs, 7);
  const std::vector<glint::ShadingInputs> nearMirror = makeInputs(InputSet::NearMirror, kInputs, 8);
  r.evaluatorInputs = kInputs;
  // Documents and evaluators must stay put: an evaluator holds a reference to its highlight.
  std::deque<glint::Document> documents;
  std::deque<glint::HighlightEvaluator> evaluators;
  std::vector<EvalJob> evalJobs;
  for (const std::string& id : glint::exampleIds()) {
    const std::optional<glint::ExampleRecipe> recipe = glint::exampleRecipe(id);
    if (!recipe) continue;
    glint::Result<glint::Document> doc = glint::buildRecipe(*recipe);
    if (!doc) {
      std::fprintf(stderr, "example %s does not build: %s\n", id.c_str(), doc.error().c_str());
      return 1;
    }
    const glint::Highlight& h = documents.emplace_back(std::move(doc.value())).highlight;
    r.memory.push_back({id, static_cast<int>(h.configs.size()), static_cast<int>(h.angles.size()),
                        h.layerSize, glint::gpuMemory(h)});
    if (id != "fig7-trefoil" && id != "default" && id != "fig10-colours") continue;
    const glint::HighlightEvaluator& evaluator = evaluators.emplace_back(h);
    for (InputSet set : {InputSet::Hemisphere, InputSet::NearMirror}) {
      EvalJob job;
      job.evaluator = &evaluator;
      job.inputs = set == InputSet::Hemisphere ? &hemisphere : &nearMirror;
      job.row.example = id;
      job.row.configs = static_cast<int>(h.configs.size());
      job.row.controlPoints = static_cast<int>(h.angles.size());
      job.row.set = set;
      evalJobs.push_back(std::move(job));
    }
  }
  runEvalJobs(evalJobs, trialSeconds, trials);
  for (const EvalJob& job : evalJobs) {
    const EvalRow& e = job.row;
    std::printf("  evaluator %-14s %d configs %-11s inside %3.0f%%  %.2f M/s (CPU %.2f M/s)\n",
                e.example.c_str(), e.configs, toString(e.set), e.insideShare * 100,
                e.perSecond / 1e6, e.perCpuSecond / 1e6);
    r.evaluator.push_back(e);
  }
  // Default example first, then by configuration count, as the table reads best.
  std::stable_sort(r.evaluator.begin(), r.evaluator.end(),
                   [](const EvalRow& a, const EvalRow& b) { return a.configs < b.configs; });

  // 3. Documents.
  r.machine.loadEnd = loadAverage();
  const FitLinearSolver defaultSolver = FitOptions{}.solver;
  if (!args.svg.empty()) {
    const char* colors[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e"};
    std::vector<PlotSeries> series;
    for (std::size_t i = 0; i < r.shapes.size(); ++i) {
      PlotSeries ps{r.shapes[i].title, colors[i % 5], {}};
      for (int n : r.controlPointCounts) {
        const FitCell& c = r.grid.at(r.shapes[i].id).at(n).at(defaultSolver);
        // A circle can be fitted to round-off; keep it on the plot's scale.
        if (c.ok) ps.points.push_back({c.solveMs, std::max(c.rmsTruth, 1e-9), std::to_string(n)});
      }
      series.push_back(std::move(ps));
    }
    const std::string svg =
        plotSvg(series,
                std::string("Fit accuracy vs time (") + glint::toString(defaultSolver) + ", " +
                    std::to_string(FitOptions{}.maxSamples) + " samples)",
                "median Ceres solve time per fit (ms, log scale)",
                "RMS error vs true shape (plane units, log scale)", kFitTargetMs,
                "2 ms: budget for the whole fit");
    if (!writeFile(args.svg, svg)) {
      std::fprintf(stderr, "cannot write %s\n", args.svg.c_str());
      return 1;
    }
    std::printf("wrote %s\n", args.svg.c_str());
  }
  const std::string section = markdownSection(r);
  if (!args.markdown.empty()) {
    if (!glint::bench::writeSection(args.markdown, "core-bench", section)) {
      std::fprintf(stderr, "cannot write %s\n", args.markdown.c_str());
      return 1;
    }
    std::printf("wrote %s\n", args.markdown.c_str());
  } else {
    std::printf("\n%s\n", section.c_str());
  }
  std::printf("total %.1f s\n", elapsedMs(runStart) / 1000.0);
  return 0;
}
