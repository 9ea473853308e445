// A headless OpenGL 4.5 core context through EGL, without an X server.
//
// Display selection (EglPlatform::Auto): EGL_EXT_platform_device first (on a machine with an
// NVIDIA GPU that is the GPU; without one Mesa lists only its software device, which Auto skips),
// then EGL_PLATFORM_SURFACELESS_MESA (Mesa's llvmpipe). Plain eglGetDisplay(EGL_DEFAULT_DISPLAY)
// fails here without EGL_PLATFORM set. GlContextOptions can require one platform, and let the
// device path take Mesa's software device, so that a test walks the device enumeration and
// initialisation a GPU machine uses, on llvmpipe.
// Rendering goes into framebuffer objects; the context has no surface.
//
// A context is current on the thread that created it and must only be used there (the renderer
// runs one render thread and queues work to it).
#pragma once

#include <memory>
#include <string>

#include "glint/core/result.h"

namespace glint::renderer {

/// Which EGL platform a context is opened on.
enum class EglPlatform {
  Auto,         ///< a hardware device if any, else surfaceless
  Device,       ///< EGL_EXT_platform_device only
  Surfaceless,  ///< EGL_MESA_platform_surfaceless only
};

struct GlContextOptions {
  EglPlatform platform = EglPlatform::Auto;
  /// Let the device path take a device whose extensions name Mesa's software renderer
  /// (EGL_MESA_device_software): llvmpipe through the device platform.
  bool softwareDevice = false;
};

struct GlInfo {
  std::string vendor;          ///< GL_VENDOR
  std::string renderer;        ///< GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version;         ///< GL_VERSION
  std::string platform;        ///< "device" or "surfaceless"
  std::string device;          ///< the device's EGL extensions (device platform only)
  bool software = false;       ///< llvmpipe / softpipe
  bool stencilExport = false;  ///< GL_ARB_shader_stencil_export (the masked model view)
};

class GlContext {
 public:
  /// Creates and makes current a 4.5 core context (4.3, the first with storage buffers, as a
  /// fallback).
  static Result<std::unique_ptr<GlContext>> create(const GlContextOptions& options = {});
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  const GlInfo& info() const { return info_; }
  /// Makes the context current on the calling thread (after a move to the render thread).
  bool makeCurrent();

 private:
  GlContext() = default;
  void* display_ = nullptr;
  void* context_ = nullptr;
  GlInfo info_;
};

}  // namespace glint::renderer
