// The review renders: turntables (renderer/turntable.h) and the animated WebP they are sent as
// (animation.h), contact sheets (contact_sheet.h), comparisons (compare.h).
#include <cmath>
#include <cstring>
#include <thread>

#include <gtest/gtest.h>

#include "glint/core/examples.h"
#include "glint/renderer/animation.h"
#include "glint/renderer/compare.h"
#include "glint/renderer/contact_sheet.h"
#include "glint/renderer/frame_encoder.h"
#include "glint/renderer/turntable.h"

namespace glint::renderer {
namespace {

Document fig7() {
  return buildRecipe(*exampleRecipe("fig7-trefoil")).value();
}

ImageRgba8 gradientFrame(int w, int h, int shift) {
  ImageRgba8 image{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h * 4)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &image.pixels[(static_cast<std::size_t>(y) * w + x) * 4];
      p[0] = static_cast<std::uint8_t>((x * 255) / (w - 1));
      p[1] = static_cast<std::uint8_t>(((y + shift) * 4) % 256);
      p[2] = static_cast<std::uint8_t>(shift * 20);
      p[3] = 255;
    }
  return image;
}

TEST(Animation, RoundTripsEveryFrameInOrder) {
  std::vector<ImageRgba8> frames;
  for (int i = 0; i < 5; ++i) frames.push_back(gradientFrame(64, 48, i));
  auto bytes = encodeAnimatedWebp(frames, AnimationOptions{.frameMs = 60, .quality = 90});
  ASSERT_TRUE(bytes.ok()) << bytes.error();
  auto decoded = decodeAnimatedWebp(bytes.value());
  ASSERT_TRUE(decoded.ok()) << decoded.error();
  ASSERT_EQ(decoded->frames.size(), frames.size());
  EXPECT_EQ(decoded->loopCount, 0);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(decoded->frames[i].width, 64);
    EXPECT_EQ(decoded->frames[i].height, 48);
    EXPECT_EQ(decoded->durationsMs[i], 60);
    // Lossy at quality 90: close to its own source, and farther from the others.
    EXPECT_GT(psnr(decoded->frames[i], frames[i]), 30.0) << i;
    if (i > 0)
      EXPECT_LT(psnr(decoded->frames[i], frames[i - 1]), psnr(decoded->frames[i], frames[i]));
  }
}

TEST(Animation, BadInputIsRefusedWithItsField) {
  EXPECT_EQ(encodeAnimatedWebp({}, {}).problems()[0].pointer, "/frames");
  std::vector<ImageRgba8> frames{gradientFrame(16, 16, 0), gradientFrame(16, 8, 1)};
  EXPECT_EQ(encodeAnimatedWebp(frames, {}).problems()[0].pointer, "/frames/1");
  frames.pop_back();
  EXPECT_EQ(encodeAnimatedWebp(frames, AnimationOptions{.frameMs = 0}).problems()[0].pointer,
            "/frameMs");
  EXPECT_EQ(encodeAnimatedWebp(frames, AnimationOptions{.quality = 101}).problems()[0].pointer,
            "/quality");
  const std::vector<std::uint8_t> junk{'R', 'I', 'F', 'F', 1, 2, 3};
  EXPECT_FALSE(decodeAnimatedWebp(junk).ok());
  auto bytes = encodeAnimatedWebp(frames, {});
  ASSERT_TRUE(bytes.ok());
  EXPECT_FALSE(decodeAnimatedWebp(bytes.value(), ReadLimits{8, 8, 64, 4}).ok());
}

TEST(Turntable, FramesTurnTheCameraOrTheLightOnceRound) {
  const Document doc = fig7();
  const auto camera = turntableRequests(doc, {TurntableOrbit::Camera, 8, 64, 32});
  ASSERT_EQ(camera.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(camera[i].camera);
    EXPECT_NEAR(camera[i].camera->yaw, std::fmod(doc.scene.camera.yaw + 45.0 * i, 360.0), 1e-9);
    EXPECT_EQ(camera[i].camera->pitch, doc.scene.camera.pitch);
    EXPECT_FALSE(camera[i].light);  // the document's own lights
    EXPECT_EQ(camera[i].width, 64);
    EXPECT_EQ(camera[i].height, 32);
  }
  const auto light = turntableRequests(doc, {TurntableOrbit::Light, 4, 64, 64});
  const Vec3 l0 = doc.scene.lights[0].direction;
  ASSERT_TRUE(light[1].light);
  EXPECT_EQ(light[1].camera->yaw, doc.scene.camera.yaw);
  // A quarter turn about y: (x, y, z) -> (z, y, -x); the light keeps its height and length.
  EXPECT_NEAR(light[1].light->x, l0.z, 1e-12);
  EXPECT_NEAR(light[1].light->y, l0.y, 1e-12);
  EXPECT_NEAR(light[1].light->z, -l0.x, 1e-12);
  EXPECT_NEAR(light[0].light->x, l0.x, 1e-12);
}

// Each frame is the still GET /render draws for the same camera or light. (On a thread of its
// own: a renderer's context is current where it was made, and other suites keep theirs.)
TEST(Turntable, EachFrameIsTheStillOfItsView) {
  std::thread([] {
    auto created = Renderer::create();
    ASSERT_TRUE(created.ok()) << created.error();
    Renderer& renderer = *created.value();
    const Document doc = fig7();
    for (TurntableOrbit orbit : {TurntableOrbit::Camera, TurntableOrbit::Light}) {
      const TurntableSpec spec{orbit, 6, 48, 40};
      auto rendered = renderTurntable(renderer, doc, spec);
      ASSERT_TRUE(rendered.ok()) << rendered.error();
      const std::vector<ImageRgba8>& frames = rendered.value();
      ASSERT_EQ(frames.size(), 6u);
      const auto requests = turntableRequests(doc, spec);
      ASSERT_TRUE(renderer.setDocument(doc).ok());
      for (std::size_t i = 0; i < requests.size(); ++i) {
        auto still = renderer.render(requests[i]);
        ASSERT_TRUE(still.ok()) << still.error();
        EXPECT_EQ(frames[i].width, 48);
        EXPECT_EQ(frames[i].height, 40);
        EXPECT_EQ(frames[i].pixels, still->rgba8) << i;
      }
      // The frames differ: the highlight moves.
      EXPECT_NE(frames[0].pixels, frames[3].pixels);
    }
  }).join();
}

// A contact sheet's cells are the stills of their light and view, pixel for pixel; each has its
// label drawn in the strip below it.
TEST(ContactSheet, CellsAreTheStillsOfTheirLightAndView) {
  std::thread([] {
    auto created = Renderer::create();
    ASSERT_TRUE(created.ok()) << created.error();
    Renderer& renderer = *created.value();
    const Document doc = fig7();
    const ContactSheetSpec spec{3, 4, 64, 48};
    auto sheet = renderContactSheet(renderer, doc, spec);
    ASSERT_TRUE(sheet.ok()) << sheet.error();
    const ImageRgba8& image = sheet.value();
    const int rowHeight = spec.cellHeight + kContactSheetLabelHeight;
    ASSERT_EQ(image.width, 4 * 64);
    ASSERT_EQ(image.height, 3 * rowHeight);
    const auto requests = contactSheetRequests(doc, spec);
    ASSERT_EQ(requests.size(), 12u);
    ASSERT_TRUE(renderer.setDocument(doc).ok());
    for (int row = 0; row < 3; ++row)
      for (int column = 0; column < 4; ++column) {
        auto still = renderer.render(requests[static_cast<std::size_t>(row * 4 + column)]);
        ASSERT_TRUE(still.ok()) << still.error();
        int differing = 0, labelled = 0;
        for (int y = 0; y < rowHeight; ++y)
          for (int x = 0; x < spec.cellWidth; ++x) {
            const std::uint8_t* got =
                &image.pixels[(static_cast<std::size_t>(row * rowHeight + y) * image.width +
                               column * spec.cellWidth + x) *
                              4];
            if (y < spec.cellHeight) {
              const std::uint8_t* want =
                  &still->rgba8[(static_cast<std::size_t>(y) * spec.cellWidth + x) * 4];
              differing += std::memcmp(got, want, 4) != 0;
            } else {
              labelled += got[0] > 128;  // the label's light text on the dark strip
            }
          }
        EXPECT_EQ(differing, 0) << row << ", " << column;
        EXPECT_GT(labelled, 10) << contactSheetLabel(spec, row, column);
      }
    EXPECT_EQ(contactSheetLabel(spec, 1, 2), "L 120  V 180");
    EXPECT_EQ(contactSheetLabel(ContactSheetSpec{5, 5, 256, 256}, 1, 2),
              "light 72 deg, view 144 deg");
    // Row 0 has the first light's own direction, column 0 the document's own camera.
    EXPECT_NEAR(requests[0].light->x, doc.scene.lights[0].direction.x, 1e-12);
    EXPECT_EQ(requests[0].camera->yaw, std::fmod(doc.scene.camera.yaw, 360.0));
  }).join();
}

// Two versions that differ in paint differ in the picture only where the highlight shows that
// paint: nowhere the highlight is dark in both.
TEST(Compare, TheDifferenceIsWhereThePaintChangedAndNowhereElse) {
  std::thread([] {
    auto created = Renderer::create();
    ASSERT_TRUE(created.ok()) << created.error();
    Renderer& renderer = *created.value();
    const Document before = fig7();
    Document after = before;
    // Half of every configuration's intensity layer (polar: angles 0 to pi) painted at half.
    for (Configuration& c : after.highlight.configs)
      for (int y = 0; y < after.highlight.layerSize; ++y)
        for (int x = 0; x < after.highlight.layerSize / 2; ++x) c.intensity.at(x, y) *= 0.5f;
    Document dark = before;  // no highlight at all: where it is dark in both
    for (Configuration& c : dark.highlight.configs)
      c.intensity = IntensityLayer(dark.highlight.layerSize, dark.highlight.layerSize, 0.f);
    RenderRequest r;
    r.width = r.height = 128;
    auto same = comparePictures(renderer, before, before, r);
    ASSERT_TRUE(same.ok()) << same.error();
    EXPECT_EQ(same->maxDifference, 0);
    EXPECT_EQ(same->changedPixels, 0);
    auto changed = comparePictures(renderer, before, after, r);
    ASSERT_TRUE(changed.ok()) << changed.error();
    auto unlit = comparePictures(renderer, before, dark, r);
    ASSERT_TRUE(unlit.ok()) << unlit.error();
    EXPECT_GT(changed->changedPixels, 20);
    EXPECT_GT(changed->maxDifference, 0.05);
    int outside = 0;
    for (std::size_t i = 0; i < changed->heat.pixels.size(); i += 4) {
      const bool highlightShows = std::memcmp(&unlit->a.pixels[i], &unlit->b.pixels[i], 3) != 0;
      const bool differs = std::memcmp(&changed->a.pixels[i], &changed->b.pixels[i], 3) != 0;
      outside += differs && !highlightShows;
      if (!differs) EXPECT_EQ(changed->heat.pixels[i], 0);  // black where nothing changed
    }
    EXPECT_EQ(outside, 0);
    EXPECT_GT(changed->meanDifference, 0);
    EXPECT_LT(changed->meanDifference, changed->maxDifference);
    // Side by side is a | b | heat; a wipe is a left of its line and b right of it.
    const ImageRgba8 side = compareImage(changed.value(), CompareLayout::Side);
    EXPECT_EQ(side.width, 3 * 128);
    EXPECT_EQ(
        std::memcmp(&side.pixels[(5 * 384 + 130) * 4], &changed->b.pixels[(5 * 128 + 2) * 4], 4),
        0);
    const ImageRgba8 wipe = compareImage(changed.value(), CompareLayout::Wipe, 0.25);
    EXPECT_EQ(
        std::memcmp(&wipe.pixels[(64 * 128 + 10) * 4], &changed->a.pixels[(64 * 128 + 10) * 4], 4),
        0);
    EXPECT_EQ(std::memcmp(&wipe.pixels[(64 * 128 + 100) * 4],
                          &changed->b.pixels[(64 * 128 + 100) * 4], 4),
              0);
  }).join();
}

}  // namespace
}  // namespace glint::renderer
