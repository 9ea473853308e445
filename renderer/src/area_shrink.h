// Shrinking an image by area averaging, one source row at a time (internal to the renderer:
// image_resize.cpp implements it, resizeImage and the image readers use it).
//
// Each output texel is the mean of the source area it covers; a source texel that straddles two
// output texels counts in each by the fraction it covers there. In units where a source texel is
// `dstW` long and an output texel `srcW` long (all integers), source column i spans
// [i * dstW, (i + 1) * dstW) and output column X spans [X * srcW, (X + 1) * srcW): since
// dstW <= srcW, a source column meets at most two output columns, and the weights are exact
// integers. Rows likewise. Sums are kept in double, so a texel that averages millions of source
// texels (a huge file into a tiny layer) loses nothing to rounding.
//
// Why not OpenImageIO's ImageBufAlgo::resize: it needs the whole source in memory, and the
// source of an import is the file's full size in float (a 4000 x 4000 photograph is 256 MB of
// it, and on this service's virtual machines touching fresh memory costs about 3 ms per MB).
// Fed from a decoder's strips, this keeps one source row and two output rows of sums. Growing
// still goes through OpenImageIO (image_resize.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "glint/renderer/image.h"

namespace glint::renderer::detail {

class AreaShrink {
 public:
  /// Requires 1 <= dstW <= srcW and 1 <= dstH <= srcH (resizeImage and the readers check).
  AreaShrink(int srcW, int srcH, int dstW, int dstH);

  /// The next source row, top to bottom: srcW RGBA texels (srcW * 4 floats).
  void addRow(const float* rgba);
  /// After all srcH rows: the shrunken image (dstW x dstH).
  ImageRgbaF finish();

 private:
  // Where one source column or row lands: all of it in `first`, or `weight` of it in `first` and
  // the rest of its length in first + 1 (units above).
  struct Tap {
    int first = 0;
    std::int64_t weight = 0;
  };
  static std::vector<Tap> tapsFor(int src, int dst);
  void emitRow();

  int srcW_, srcH_, dstW_, dstH_;
  std::vector<Tap> columns_, rows_;
  std::vector<double> rowSums_;  // the current source row, reduced to dstW texels
  std::vector<double> current_;  // sums of output row `outRow_`
  std::vector<double> next_;     // sums of output row outRow_ + 1
  int sourceRow_ = 0, outRow_ = 0;
  ImageRgbaF out_;
};

}  // namespace glint::renderer::detail
