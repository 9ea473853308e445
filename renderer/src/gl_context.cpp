#include "glint/renderer/gl_context.h"

#include <malloc.h>

#include <string_view>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

namespace glint::renderer {

namespace {

template <typename F>
F eglProc(const char* name) {
  return reinterpret_cast<F>(eglGetProcAddress(name));
}

bool hasExtension(const char* list, const std::string& name) {
  if (!list) return false;
  const std::string all = std::string(" ") + list + " ";
  return all.find(" " + name + " ") != std::string::npos;
}

std::string glString(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  return s ? s : "";
}

// A hardware device (or, with options.softwareDevice, Mesa's software one), then Mesa's
// surfaceless platform (llvmpipe), as options.platform allows.
EGLDisplay openDisplay(const GlContextOptions& options, GlInfo& info) {
  const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto getPlatformDisplay = eglProc<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
  if (!getPlatformDisplay) return EGL_NO_DISPLAY;
  if (options.platform != EglPlatform::Surfaceless &&
      hasExtension(clientExtensions, "EGL_EXT_platform_device")) {
    auto queryDevices = eglProc<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
    auto queryDeviceString = eglProc<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
    EGLint count = 0;
    if (queryDevices && queryDevices(0, nullptr, &count) && count > 0) {
      std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
      queryDevices(count, devices.data(), &count);
      // A device whose extensions name Mesa's software renderer is no better than surfaceless.
      for (EGLDeviceEXT device : devices) {
        const char* ext = queryDeviceString ? queryDeviceString(device, EGL_EXTENSIONS) : nullptr;
        if (!options.softwareDevice && hasExtension(ext, "EGL_MESA_device_software")) continue;
        EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) {
          info.platform = "device";
          info.device = ext ? ext : "";
          return d;
        }
      }
    }
  }
  if (options.platform != EglPlatform::Device &&
      hasExtension(clientExtensions, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, nullptr, nullptr)) {
      info.platform = "surfaceless";
      return d;
    }
  }
  return EGL_NO_DISPLAY;
}

}  // namespace

Result<std::unique_ptr<GlContext>> GlContext::create(const GlContextOptions& options) {
  // llvmpipe allocates and frees large buffers every frame; without this glibc trims and regrows
  // the heap each time (measured: 13.4 -> 8.3 ms for a 512x512 frame; docs/architecture.md,
  // "Measurements the code relies on").
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // Frames (5 MB at 1280x1024) are above glibc's mmap threshold, so each one was a fresh mmap
  // that the kernel zero-filled page by page (perf: a third of a frame's time in page faults).
  // From the heap, a freed frame's memory is reused by the next.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);

  std::unique_ptr<GlContext> ctx(new GlContext());
  EGLDisplay display = openDisplay(options, ctx->info_);
  if (display == EGL_NO_DISPLAY) {
    switch (options.platform) {
      case EglPlatform::Device:
        return Problem{"", options.softwareDevice
                               ? "no EGL device could be initialised (EGL_EXT_platform_device)"
                               : "no hardware EGL device (EGL_EXT_platform_device lists none "
                                 "but Mesa's software device)"};
      case EglPlatform::Surfaceless:
        return Problem{"",
                       "EGL_MESA_platform_surfaceless did not work (is libegl-mesa0 installed?)"};
      case EglPlatform::Auto:
        break;
    }
    return Problem{"",
                   "no EGL display: neither EGL_EXT_platform_device nor "
                   "EGL_MESA_platform_surfaceless worked (is libegl-mesa0 installed?)"};
  }
  ctx->display_ = display;
  if (!eglBindAPI(EGL_OPENGL_API)) return Problem{"", "EGL cannot bind the OpenGL API"};

  const EGLint configAttribs[] = {EGL_SURFACE_TYPE,
                                  EGL_PBUFFER_BIT,
                                  EGL_RENDERABLE_TYPE,
                                  EGL_OPENGL_BIT,
                                  EGL_RED_SIZE,
                                  8,
                                  EGL_GREEN_SIZE,
                                  8,
                                  EGL_BLUE_SIZE,
                                  8,
                                  EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (!eglChooseConfig(display, configAttribs, &config, 1, &configs) || configs == 0)
    return Problem{"", "no EGL config supports desktop OpenGL"};

  for (auto [major, minor] : {std::pair{4, 5}, std::pair{4, 3}}) {
    const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                     major,
                                     EGL_CONTEXT_MINOR_VERSION,
                                     minor,
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                     EGL_NONE};
    EGLContext c = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
    if (c != EGL_NO_CONTEXT) {
      ctx->context_ = c;
      break;
    }
  }
  if (!ctx->context_)
    return Problem{"", "EGL could not create an OpenGL 4.3 core context (shader storage buffers)"};
  if (!ctx->makeCurrent()) return Problem{"", "eglMakeCurrent failed"};

  ctx->info_.vendor = glString(GL_VENDOR);
  ctx->info_.renderer = glString(GL_RENDERER);
  ctx->info_.version = glString(GL_VERSION);
  ctx->info_.software = ctx->info_.renderer.find("llvmpipe") != std::string::npos ||
                        ctx->info_.renderer.find("softpipe") != std::string::npos;
  GLint extensions = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &extensions);
  for (GLint i = 0; i < extensions; ++i) {
    const char* name = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i));
    if (name && std::string_view(name) == "GL_ARB_shader_stencil_export")
      ctx->info_.stencilExport = true;
  }
  return ctx;
}

bool GlContext::makeCurrent() {
  return eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE;
}

GlContext::~GlContext() {
  if (display_) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

}  // namespace glint::renderer
