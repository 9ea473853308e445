// The GLSL curve (shaders/highlight.frag's curveRadius, from gpu_data.h's power-basis segments in
// float) against core's table of d(theta), tests/data/polar_curve_table.json, written and checked
// by tests/core/curve_table_test.cpp. Each table curve becomes a one-configuration document
// with uniform white layers, drawn in the plane view (the sketching plane, extent 1, the light on
// the normal). Along each sample's ray, the pixels nearest 2.5 pixels inside and outside d are
// read; each must be lit where its own centre lies inside the curve and dark where outside,
// judged by evaluateCurve at the centre's own angle (the function that wrote the table: on a
// steep curve d changes between the ray and the pixel centre).
//
// Tolerance, reasoned: the GPU evaluates the cubic in float32 (relative error ~1e-7 for radii
// under 1, far under a pixel), so the outline is right to a small fraction of a pixel; a pixel
// centre is judged only when it is at least one pixel (0.004 plane units at 512 x 512) inside or
// outside. A curve off by more, such as a wrong segment at the seam or a missing clamp, fails.
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "glint/core/examples.h"
#include "glint/core/polar_curve.h"
#include "glint/core/validate.h"
#include "glint/renderer/renderer.h"

namespace glint::renderer {
namespace {

constexpr int kSide = 512;
constexpr double kMarginPixels = 2.5;

TEST(CurveTableOnTheGpu, ThePlaneViewDrawsEveryTableCurveWhereCoreSays) {
  std::ifstream in(std::string(GLINT_SOURCE_DIR) + "/tests/data/polar_curve_table.json");
  ASSERT_TRUE(in) << "tests/data/polar_curve_table.json is missing";
  const nlohmann::json table = nlohmann::json::parse(in);
  auto created = Renderer::create();
  ASSERT_TRUE(created.ok()) << created.error();
  Renderer& renderer = *created.value();

  const double pixel = 2.0 / kSide;  // plane units, extent 1
  int checked = 0;
  for (const auto& curve : table.at("curves")) {
    const std::string name = curve.at("name");
    SCOPED_TRACE(name);
    Document doc = buildRecipe(*exampleRecipe("default")).value();
    doc.highlight.angles = curve.at("angles").get<std::vector<double>>();
    Configuration& c = doc.highlight.configs.at(0);
    c.key = {0, 0, 1};
    c.points.clear();
    for (const auto& p : curve.at("points"))
      c.points.push_back({p.at("radius"), p.at("tangentLeft"), p.at("tangentRight")});
    const int side = doc.highlight.layerSize;
    c.color = ColorLayer(side, side, ColorTexel{1, 1, 1});
    c.intensity = IntensityLayer(side, side, 1.0f);
    doc.highlight.configs.resize(1);
    ASSERT_TRUE(validateDocument(doc).empty()) << validateDocument(doc).front().message;
    ASSERT_TRUE(renderer.setDocument(doc).ok());
    RenderRequest r;
    r.view = ViewCode::Plane;
    r.width = r.height = kSide;
    r.srgb8 = false;
    r.localLight = {0, 0, 1};
    auto frame = renderer.render(r);
    ASSERT_TRUE(frame.ok()) << frame.error();
    // The pixel nearest plane point (x, y): its centre and its green channel.
    const auto probe = [&](double x, double y, double& cx, double& cy) {
      const int i = std::clamp(static_cast<int>(std::floor((x + 1) / 2 * kSide)), 0, kSide - 1);
      const int j = std::clamp(static_cast<int>(std::floor((1 - y) / 2 * kSide)), 0, kSide - 1);
      cx = (i + 0.5) / kSide * 2 - 1;
      cy = 1 - (j + 0.5) / kSide * 2;
      return frame->rgbaF[(static_cast<std::size_t>(j) * kSide + i) * 4 + 1];
    };
    for (const auto& sample : curve.at("samples")) {
      const double theta = sample.at(0), d = sample.at(1);
      ASSERT_NEAR(evaluateCurve(doc.highlight.angles, c.points, theta).radius, d, 1e-12);
      for (const double side : {-1.0, 1.0}) {
        const double r = d + side * kMarginPixels * pixel;
        if (r < 2 * pixel || r > 0.95) continue;  // too near the centre, or off the view
        double cx = 0, cy = 0;
        const float green = probe(r * std::cos(theta), r * std::sin(theta), cx, cy);
        const double radius = std::hypot(cx, cy), angle = std::atan2(cy, cx);
        const double curveThere = evaluateCurve(doc.highlight.angles, c.points, angle).radius;
        if (std::abs(radius - curveThere) < pixel) continue;
        if (radius < curveThere)
          EXPECT_GT(green, 0.5f) << "dark inside the curve near theta " << theta << " (d " << d
                                 << "), pixel centre at r " << radius << ", d there " << curveThere;
        else
          EXPECT_LT(green, 0.5f) << "lit outside the curve near theta " << theta << " (d " << d
                                 << "), pixel centre at r " << radius << ", d there " << curveThere;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 200);
}

}  // namespace
}  // namespace glint::renderer
