#include "commands.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "args.h"
#include "glint/core/evaluator.h"
#include "glint/core/examples.h"
#include "glint/core/fit.h"
#include "glint/core/memory.h"
#include "glint/protocol/codec.h"
#include "glint/protocol/document_file.h"

namespace glint::cli {

namespace {

using nlohmann::json;

// Largest input file read (a document with 16 configurations of 1024^2 layers is ~300 MB of
// base64; anything larger is not a Glint document).
constexpr std::uintmax_t kMaxFileBytes = 512ull << 20;

int fail(const std::string& context, const Problem& p) {
  std::cerr << "glint: " << context << (p.pointer.empty() ? "" : " " + p.pointer) << ": "
            << p.message << "\n";
  return 2;
}

int failProblems(const std::string& file, const std::vector<Problem>& problems) {
  for (const Problem& p : problems)
    std::cerr << "glint: " << file << ": " << (p.pointer.empty() ? "(root)" : p.pointer) << ": "
              << p.message << "\n";
  return 1;
}

Result<std::string> readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Problem{"", "cannot open '" + path + "'"};
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) return Problem{"", "cannot read '" + path + "'"};
  if (static_cast<std::uintmax_t>(size) > kMaxFileBytes)
    return Problem{"", "'" + path + "' is larger than 512 MiB"};
  in.seekg(0);
  std::string text(static_cast<std::size_t>(size), '\0');
  if (!in.read(text.data(), size)) return Problem{"", "cannot read '" + path + "'"};
  return text;
}

json vec(Vec3 v) {
  return json::array({v.x, v.y, v.z});
}

}  // namespace

// Reads a document file; problems are printed, returning the exit code in `code`.
std::optional<Document> loadDocumentFile(const std::string& path, int& code) {
  auto text = readFile(path);
  if (!text) {
    code = fail("check", text.problems()[0]);
    return std::nullopt;
  }
  auto j = protocol::parseJson(text.value());
  if (!j) {
    code = failProblems(path, j.problems());
    return std::nullopt;
  }
  auto doc = protocol::decodeDocumentFile(j.value());
  if (!doc) {
    code = failProblems(path, doc.problems());
    return std::nullopt;
  }
  return std::move(doc.value());
}

int runFit(const std::vector<std::string>& argv) {
  auto args = Args::parse(
      argv, {"--points", "--controls", "--arc", "--doc", "--config", "--solver", "--samples"},
      {"--open"});
  if (!args) return fail("fit", args.problems()[0]);
  if (!args->positionals().empty()) return fail("fit", {args->positionals()[0], "unexpected"});
  const auto pointsPath = args->value("--points");
  if (!pointsPath) return fail("fit", {"--points", "is required (a JSON array of [x, y])"});

  FitOptions options;
  options.closed = !args->flag("--open");
  if (args->has("--controls")) {
    auto n = args->integer("--controls", kMinControlPoints, kMaxControlPoints);
    if (!n) return fail("fit", n.problems()[0]);
    options.controlPoints = static_cast<int>(n.value());
  }
  if (args->has("--samples")) {
    auto n = args->integer("--samples", 16, 100000);
    if (!n) return fail("fit", n.problems()[0]);
    options.maxSamples = static_cast<int>(n.value());
  }
  if (const auto s = args->value("--solver")) {
    bool found = false;
    for (auto solver : {FitLinearSolver::DenseQr, FitLinearSolver::DenseSchur,
                        FitLinearSolver::SparseNormalCholesky})
      if (*s == toString(solver)) options.solver = solver, found = true;
    if (!found)
      return fail("fit",
                  {"--solver", "must be one of dense-qr, dense-schur, sparse-normal-cholesky"});
  }

  auto strokeText = readFile(*pointsPath);
  if (!strokeText) return fail("fit", strokeText.problems()[0]);
  auto strokeJson = protocol::parseJson(strokeText.value());
  if (!strokeJson) return failProblems(*pointsPath, strokeJson.problems());
  auto stroke = protocol::decodeStroke(strokeJson.value());
  if (!stroke) return failProblems(*pointsPath, stroke.problems());

  Result<FitResult> fit = Problem{"", "not run"};
  if (args->has("--arc")) {
    auto arc = args->vec2("--arc");
    if (!arc) return fail("fit", arc.problems()[0]);
    const auto docPath = args->value("--doc");
    if (!docPath) return fail("fit", {"--doc", "is required with --arc (the curve to re-fit)"});
    if (!args->has("--config")) return fail("fit", {"--config", "is required with --arc"});
    int code = 0;
    auto doc = loadDocumentFile(*docPath, code);
    if (!doc) return code;
    auto k =
        args->integer("--config", 0, static_cast<long long>(doc->highlight.configs.size()) - 1);
    if (!k) return fail("fit", k.problems()[0]);
    fit = fitCurve(stroke.value(), doc->highlight.angles,
                   doc->highlight.configs[static_cast<std::size_t>(k.value())].points,
                   AngleArc{arc->x, arc->y}, options);
  } else {
    if (args->has("--doc") || args->has("--config"))
      return fail("fit", {"--doc", "only applies with --arc"});
    fit = fitCurve(stroke.value(), options);
  }
  if (!fit) return failProblems(*pointsPath, fit.problems());
  json out = {{"curve", protocol::encodeCurve(fit->curve)},
              {"report", protocol::encodeFitReport(fit->report)}};
  std::cout << out.dump(2) << "\n";
  return 0;
}

int runEval(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv, {"--normal", "--tangent", "--light", "--view"}, {});
  if (!args) return fail("eval", args.problems()[0]);
  if (args->positionals().size() != 1)
    return fail("eval", {"DOC.json", "one document is required"});
  ShadingInputs in;
  for (auto [name, target] :
       {std::pair{"--normal", &in.normal}, std::pair{"--tangent", &in.tangent},
        std::pair{"--light", &in.light}, std::pair{"--view", &in.view}}) {
    auto v = args->vec3(name);
    if (!v) return fail("eval", v.problems()[0]);
    if (const char* problem = directionProblem(v.value())) return fail("eval", {name, problem});
    *target = v.value();
  }
  int code = 0;
  auto doc = loadDocumentFile(args->positionals()[0], code);
  if (!doc) return code;

  HighlightEvaluator evaluator(doc->highlight);
  const HighlightSample s = evaluator.sample(withTangentRotation(doc->scene, in));
  // Shaded with one light along --light, of the document's first light's colour.
  Scene scene = doc->scene;
  const Rgb lightColor = scene.lights.empty() ? Rgb(1) : scene.lights[0].color;
  scene.lights = {DirectionalLight{in.light, lightColor}};
  const Rgb shaded = shade(scene, evaluator, in);

  json weights = json::array();
  json uv = json::array();
  for (int k = 0; k < s.weights.count; ++k) {
    weights.push_back(s.weights[k]);
    uv.push_back(json::array({s.uv[k].x, s.uv[k].y}));
  }
  json out = {
      {"highlight", vec(s.highlight)},
      {"shaded", vec(shaded)},
      {"weights", weights},
      {"dominant", s.dominant},
      {"plane",
       {{"x", s.plane.x},
        {"y", s.plane.y},
        {"z", s.plane.z},
        {"r", s.plane.radius},
        {"theta", s.plane.theta}}},
      {"curve_radius", s.curveRadius},
      {"s", s.s},
      {"inside", s.inside},
      {"fade", s.fade},
      {"uv", uv},
      {"color", vec(s.color)},
      {"intensity", s.intensity},
  };
  std::cout << out.dump(2) << "\n";
  return 0;
}

namespace {

// How the renderer stores the layers (layer_storage.h), e.g. "RGBA half 1x128" or "uniforms".
std::string storageSummary(const LayerStorage& s) {
  // Described layers are their gradients' parameters (layer_storage.h), uniform ones uniforms.
  const std::string described = s.anyDescribed() ? "gradient parameters" : "";
  if (s.channels == LayerChannels::None) return s.anyDescribed() ? described : "uniforms";
  std::string out = std::string(s.channels == LayerChannels::Intensity ? "R" : "RGBA") +
                    (s.precision == TexelPrecision::Half ? " half " : " 8-bit ") +
                    std::to_string(s.width) + "x" + std::to_string(s.height) + " x " +
                    std::to_string(s.sliceCount()) + (s.sliceCount() == 1 ? " slice" : " slices");
  return s.anyDescribed() ? out + " and " + described : out;
}

}  // namespace

int runCheck(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv, {}, {});
  if (!args) return fail("check", args.problems()[0]);
  if (args->positionals().empty()) return fail("check", {"DOC.json", "at least one is required"});
  int worst = 0;
  for (const std::string& path : args->positionals()) {
    int code = 0;
    auto doc = loadDocumentFile(path, code);
    if (!doc) {
      worst = std::max(worst, code);
      continue;
    }
    const GpuMemoryReport mem = gpuMemory(doc->highlight);
    std::cout << path << ": ok: \"" << doc->name << "\", " << doc->highlight.configs.size()
              << " configuration(s), " << doc->highlight.angles.size() << " control points, "
              << doc->highlight.layerSize << "x" << doc->highlight.layerSize << " layers, GPU "
              << mem.totalBytes() << " bytes (layers stored as " << storageSummary(mem.storage)
              << ")\n";
  }
  return worst;
}

int runApply(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv, {}, {});
  if (!args) return fail("apply", args.problems()[0]);
  if (args->positionals().size() != 2)
    return fail("apply", {"DOC.json OPS.json", "a document file and an ops file are required"});
  int code = 0;
  auto doc = loadDocumentFile(args->positionals()[0], code);
  if (!doc) return code;
  const std::string& opsPath = args->positionals()[1];
  Result<std::string> text = readFile(opsPath);
  if (!text) return fail("apply", text.problems()[0]);
  Result<json> parsed = protocol::parseJson(text.value());
  if (!parsed) return failProblems(opsPath, parsed.problems());
  if (!parsed->is_array()) return failProblems(opsPath, {{"", "must be an array of ops"}});
  for (std::size_t i = 0; i < parsed->size(); ++i) {
    const std::string pointer = "/" + std::to_string(i);
    Result<Op> op = protocol::decodeOp(parsed.value()[i]);
    if (!op) return failProblems(opsPath, prefixed(op.problems(), pointer));
    Result<AppliedOp> applied = applyOp(doc.value(), op.value());
    if (!applied) return failProblems(opsPath, prefixed(applied.problems(), pointer));
  }
  std::cout << protocol::encodeDocument(doc.value()).dump() << "\n";
  return 0;
}

int runExample(const std::vector<std::string>& argv) {
  auto args = Args::parse(argv, {}, {"--list"});
  if (!args) return fail("example", args.problems()[0]);
  if (args->flag("--list")) {
    for (const std::string& id : exampleIds()) std::cout << id << "\n";
    return 0;
  }
  if (args->positionals().size() != 1)
    return fail("example", {"NAME", "one example id is required (see --list)"});
  auto recipe = exampleRecipe(args->positionals()[0]);
  if (!recipe) return fail("example", {args->positionals()[0], "no such example (see --list)"});
  // One op per line, so that a change to an example reads as a change to one op in a diff.
  const json j = protocol::encodeRecipe(*recipe);
  std::cout << "{\"v\": " << j["v"].dump() << ",\n \"recipe\": " << j["recipe"].dump()
            << ",\n \"document\": " << j["document"].dump() << ",\n \"ops\": [";
  for (std::size_t i = 0; i < j["ops"].size(); ++i)
    std::cout << (i ? ",\n  " : "\n  ") << j["ops"][i].dump();
  std::cout << "\n ]}\n";
  return 0;
}

}  // namespace glint::cli
