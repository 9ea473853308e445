// The two texture layers of a lighting configuration (paper section 4, "Texture Definition"):
// a colour layer (linear RGB) and an intensity layer (grey), multiplied at lookup.
//
// Storage is row-major, row 0 first, as float (what the GPU receives). Layer space: a point
// (a, b) in [0, 1]^2 with a along the rows (horizontal) and b across them (vertical); texel (i, j)
// has its centre at ((i + 0.5) / width, (j + 0.5) / height), exactly as OpenGL places texel
// centres, so the CPU lookup and the GPU's bilinear filter agree.
//
// How a configuration's (u, v) reaches layer space (paper section 4: "the horizontal axis ...
// represents the angular variation whereas the vertical axis represents the radial one"):
//   polar:     a = v = theta / 2pi (wraps around), b = u = s (clamped at the edges)
//   cartesian: a = u, b = v                          (both clamped at the edges)
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>

#include <glm/vec3.hpp>

#include "glint/core/gradient.h"
#include "glint/core/types.h"

namespace glint {

inline constexpr int kDefaultLayerSize = 128;
inline constexpr int kMinLayerSize = 1;
inline constexpr int kMaxLayerSize = 1024;

/// How the horizontal coordinate is addressed: wrapped (polar angle) or clamped.
enum class HorizontalWrap { Clamp, Repeat };

/// A 2D grid of texels. `Texel` is float (intensity) or glm::vec3 (linear RGB colour).
///
/// Copy-on-write. The texels live in a reference-counted buffer that copies of a layer share, so
/// copying a layer costs O(1), not O(texels), and copying a Document (as the server does after
/// every op) O(configurations). Every non-const member that can write a texel (`at()`, `texels()`)
/// first makes the buffer this layer's own: it copies the texels when another layer still shares
/// them, and does nothing more than a check when none does. Const members never copy. A copy
/// therefore never sees a later write to the layer it was copied from, nor the other way round.
///
/// The check costs a load and a branch per call, so loops take `texels()` once and index the
/// span (texel (x, y) is at y * width + x); the non-const `at()` is for a texel or two.
///
/// Spans and references: ones from the non-const accessors write into this layer's own buffer
/// only until the layer is next copied from (the copy shares that buffer, and a write through an
/// old span would show in both), assigned, moved or destroyed; take them again after a copy. Ones
/// from the const accessors are also invalidated by a non-const call (it may move the layer to
/// a buffer of its own), as a std::vector's are by a reallocation.
///
/// Threads: as for std::vector, a Layer object may be read by several threads at once (const
/// members, copying from it included), and a non-const member needs the object to itself. What
/// copy-on-write adds is that *copies* are separate objects: a copy may be read on any thread while
/// the layer it came from is written on another, because the writer detaches first. That is
/// race-free:
///  - The buffer is written in place only when `use_count() == 1`: no other Layer refers to it.
///    Only a copy made from this very object could add a sharer, and copying from it while one of
///    its non-const members runs is outside the contract above; so while the owner writes, nothing
///    can raise the count from 1 (no weak_ptr to the buffer is ever made either). A stale larger
///    count only costs a needless copy.
///  - The count can fall to 1 on another thread, when the last other sharer is destroyed or
///    reassigned there after reading texels. `shared_ptr::use_count()` synchronises with nothing
///    (the standard: "use_count() == 1 does not imply that accesses through a previously
///    destroyed shared_ptr have in any sense completed"; libstdc++ and libc++ read the count with a
///    relaxed atomic load), so seeing 1 alone would not order those reads before our writes. The
///    release that dropped the count is an acq_rel atomic decrement in both libraries, and
///    ownTexels() follows the load that saw its value with an acquire fence, which synchronises
///    with that decrement: the other thread's reads happen before our writes. (ThreadSanitizer does
///    not model standalone fences, GCC warns as much under -fsanitize=thread; a race it reports on
///    this path is a false positive.)
///  - When the count is above 1, the shared texels are only read (by this copy and by the others'
///    readers); whoever writes first gets a buffer of its own.
///
/// The vector description (gradient.h). A layer may carry one beside its texels, shared as the
/// texels are (an immutable value behind a shared_ptr: copying a layer stays O(1)). Invariant:
/// whenever description() is set, the texels are exactly what rasterising it gives
/// (layer_description.h, rasterise(): paint.cpp's gradient over the fill), so whatever reads
/// texels (the eyedropper, exports, the fit, the texture path) sees the same layer with or
/// without it. Every non-const member that can write a texel (`at()`, `texels()`) drops it
/// first, so no write can leave a description that disagrees; only layer_description.h's
/// functions set one, after rasterising or checking.
template <typename Texel>
class Layer {
 public:
  Layer() = default;
  Layer(int width, int height, Texel fill)
      : width_(width),
        height_(height),
        size_(static_cast<std::size_t>(width) * height),
        texels_(size_ ? std::make_shared<Texel[]>(size_, fill) : nullptr) {}

  /// Copies share the texels (no allocation).
  Layer(const Layer&) = default;
  Layer& operator=(const Layer&) = default;
  /// A moved-from layer is empty (0 x 0).
  Layer(Layer&& other) noexcept
      : width_(std::exchange(other.width_, 0)),
        height_(std::exchange(other.height_, 0)),
        size_(std::exchange(other.size_, 0)),
        texels_(std::move(other.texels_)),
        description_(std::move(other.description_)) {}
  Layer& operator=(Layer&& other) noexcept {
    if (this != &other) {
      width_ = std::exchange(other.width_, 0);
      height_ = std::exchange(other.height_, 0);
      size_ = std::exchange(other.size_, 0);
      texels_ = std::move(other.texels_);
      description_ = std::move(other.description_);
    }
    return *this;
  }
  ~Layer() = default;

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }

  /// A writable texel: detaches first (see the class comment), a check on every call.
  Texel& at(int x, int y) { return ownTexels()[index(x, y)]; }
  const Texel& at(int x, int y) const { return texels_[index(x, y)]; }
  /// All texels, row-major, writable: detaches once, then index freely.
  std::span<Texel> texels() { return {ownTexels(), size_}; }
  std::span<const Texel> texels() const { return {texels_.get(), size_}; }

  /// True when both layers read one buffer: they hold the same texels, and neither has been
  /// written since they were copied one from the other. False when either is empty. A renderer
  /// can skip re-uploading a layer that still shares storage with a copy of the one it uploaded
  /// (a copy, not the buffer's address: that keeps the buffer alive, so its address cannot be
  /// reused by a new one).
  bool sharesStorageWith(const Layer& other) const {
    return texels_ != nullptr && texels_ == other.texels_;
  }

  /// True when every texel equals the first: the renderer then needs no texture fetch.
  bool isUniform() const;

  using Description = LayerDescription<Texel>;
  /// The vector description the texels are the rasterisation of (the class comment), or null.
  const Description* description() const { return description_.get(); }
  /// Sets the description without checking it. Only for layer_description.h, whose functions
  /// guarantee the invariant (they rasterise or compare first); null clears it.
  void setDescriptionUnchecked(std::shared_ptr<const Description> description) {
    description_ = std::move(description);
  }
  /// The same description object (or both none): an O(1) check for the renderer's re-upload.
  bool sharesDescriptionWith(const Layer& other) const {
    return description_ == other.description_;
  }

  /// Same size, the same texels (compared element by element, or at once when both share one
  /// buffer: so a layer holding NaN equals its copies, where element by element it would not) and
  /// the same description (both none, or equal values).
  bool operator==(const Layer& other) const {
    return width_ == other.width_ && height_ == other.height_ && size_ == other.size_ &&
           (texels_ == other.texels_ ||
            std::equal(texels_.get(), texels_.get() + size_, other.texels_.get())) &&
           (description_ == other.description_ ||
            (description_ && other.description_ && *description_ == *other.description_));
  }

 private:
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width_ + x; }

  /// The texels, made this layer's own first (the class comment says why this is race-free),
  /// and the description dropped (the caller may write them).
  Texel* ownTexels() {
    description_.reset();
    if (texels_.use_count() > 1) {
      detach();
    } else {
      std::atomic_thread_fence(std::memory_order_acquire);
    }
    return texels_.get();
  }
  /// Replaces the shared buffer by a copy of its own.
  void detach();

  int width_ = 0;
  int height_ = 0;
  std::size_t size_ = 0;
  std::shared_ptr<Texel[]> texels_;
  std::shared_ptr<const Description> description_;
};

using ColorTexel = glm::vec3;
using ColorLayer = Layer<ColorTexel>;
using IntensityLayer = Layer<float>;

extern template class Layer<float>;
extern template class Layer<glm::vec3>;

/// The four texels and weights of a bilinear lookup at layer-space (a, b), exactly as GL_LINEAR
/// with GL_REPEAT (horizontal, when `wrap` is Repeat) or GL_CLAMP_TO_EDGE picks them. Layers of
/// one highlight share their size, so one set of taps serves every configuration's layers.
struct BilinearTaps {
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  double fx = 0;  ///< weight of column x1
  double fy = 0;  ///< weight of row y1
};

namespace detail {
// One axis of GL_LINEAR addressing: texel centres at (i + 0.5) / size.
inline void axisTaps(double coord, int size, bool repeat, int& i0, int& i1, double& f) {
  // Coordinates come from finite plane values; clamp before the cast so nothing overflows.
  const double x = std::clamp(std::isfinite(coord) ? coord : 0.0, -2.0, 3.0) * size - 0.5;
  const double fl = std::floor(x);
  f = x - fl;
  int i = static_cast<int>(fl);
  if (repeat) {
    while (i < 0) i += size;
    while (i >= size) i -= size;
    i0 = i;
    i1 = i + 1 == size ? 0 : i + 1;
  } else {
    i0 = std::clamp(i, 0, size - 1);
    i1 = std::clamp(i + 1, 0, size - 1);
  }
}
}  // namespace detail

inline BilinearTaps bilinearTaps(int width, int height, double a, double b, HorizontalWrap wrap) {
  BilinearTaps t;
  detail::axisTaps(a, width, wrap == HorizontalWrap::Repeat, t.x0, t.x1, t.fx);
  detail::axisTaps(b, height, false, t.y0, t.y1, t.fy);
  return t;
}

inline double sampleTaps(const IntensityLayer& l, const BilinearTaps& t) {
  const double c00 = l.at(t.x0, t.y0), c10 = l.at(t.x1, t.y0);
  const double c01 = l.at(t.x0, t.y1), c11 = l.at(t.x1, t.y1);
  const double bottom = c00 + (c10 - c00) * t.fx;
  const double top = c01 + (c11 - c01) * t.fx;
  return bottom + (top - bottom) * t.fy;
}

inline Rgb sampleTaps(const ColorLayer& l, const BilinearTaps& t) {
  const Rgb c00(l.at(t.x0, t.y0)), c10(l.at(t.x1, t.y0));
  const Rgb c01(l.at(t.x0, t.y1)), c11(l.at(t.x1, t.y1));
  const Rgb bottom = c00 + (c10 - c00) * t.fx;
  const Rgb top = c01 + (c11 - c01) * t.fx;
  return bottom + (top - bottom) * t.fy;
}

/// Bilinear lookup at layer-space (a, b) (see BilinearTaps); 0 for an empty layer.
inline double sampleBilinear(const IntensityLayer& layer, double a, double b, HorizontalWrap wrap) {
  if (layer.empty()) return 0;
  return sampleTaps(layer, bilinearTaps(layer.width(), layer.height(), a, b, wrap));
}
inline Rgb sampleBilinear(const ColorLayer& layer, double a, double b, HorizontalWrap wrap) {
  if (layer.empty()) return Rgb(0);
  return sampleTaps(layer, bilinearTaps(layer.width(), layer.height(), a, b, wrap));
}

/// Resamples a layer to a new size (bilinear, clamped), e.g. when pixels of another size are set.
IntensityLayer resampled(const IntensityLayer& layer, int width, int height);
ColorLayer resampled(const ColorLayer& layer, int width, int height);

}  // namespace glint
