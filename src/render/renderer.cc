// OSMesa context set-up, MuJoCo off-screen rendering and readback into top-row-first images.
#include "render/renderer.h"

#include <GL/osmesa.h>

#include <cstdio>
#include <mutex>
#include <string>

#include "core/errors.h"

namespace pvsim::render {

struct Renderer::Context {
  OSMesaContext osmesa = nullptr;
  std::vector<std::uint8_t> default_framebuffer;  // OSMesa's window buffer; MuJoCo draws off-screen
  int buffer_width = 0;
  int buffer_height = 0;
  mjvScene scene;
  mjvOption option;
  mjvCamera camera;
  mjrContext mjr;
};

RenderedImages::RenderedImages(int width_px, int height_px)
    : width(width_px),
      height(height_px),
      gray(GrayImage::Zero(height_px, width_px)),
      depth(DepthImage::Zero(height_px, width_px)),
      rgb(static_cast<std::size_t>(3) * width_px * height_px, 0) {}

double MetricDepth(double buffer_depth, double z_near, double z_far) {
  // Inverse of OpenGL's perspective depth mapping with glDepthRange(0, 1).
  return z_near * z_far / (z_far - buffer_depth * (z_far - z_near));
}

Renderer::Renderer(const mjModel* model) : context_(std::make_unique<Context>()) {
  Context& c = *context_;
  c.buffer_width = model->vis.global.offwidth;
  c.buffer_height = model->vis.global.offheight;
  c.osmesa = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  PVSIM_THROW_UNLESS(c.osmesa != nullptr, "OSMesaCreateContextExt failed");
  c.default_framebuffer.resize(static_cast<std::size_t>(4) * c.buffer_width * c.buffer_height);
  MakeCurrent();

  mjv_defaultScene(&c.scene);
  mjv_defaultOption(&c.option);
  mjv_defaultCamera(&c.camera);
  mjr_defaultContext(&c.mjr);
  mjv_makeScene(model, &c.scene, 2000);
  mjr_makeContext(model, &c.mjr, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &c.mjr);
  PVSIM_THROW_UNLESS(c.mjr.currentBuffer == mjFB_OFFSCREEN, "MuJoCo off-screen buffer unavailable");
  const unsigned char* renderer_name = glGetString(GL_RENDERER);
  gl_renderer_ = renderer_name ? reinterpret_cast<const char*>(renderer_name) : "unknown";
  static std::once_flag logged;
  std::call_once(logged, [this] { std::fprintf(stderr, "pvsim: GL renderer: %s\n", gl_renderer_.c_str()); });

  rgb_buffer_.resize(static_cast<std::size_t>(3) * c.buffer_width * c.buffer_height);
  depth_buffer_.resize(static_cast<std::size_t>(c.buffer_width) * c.buffer_height);
}

Renderer::~Renderer() {
  if (!context_) return;
  MakeCurrent();
  mjr_freeContext(&context_->mjr);
  mjv_freeScene(&context_->scene);
  OSMesaDestroyContext(context_->osmesa);
}

void Renderer::MakeCurrent() {
  Context& c = *context_;
  if (OSMesaGetCurrentContext() == c.osmesa) return;
  const bool ok = OSMesaMakeCurrent(c.osmesa, c.default_framebuffer.data(), GL_UNSIGNED_BYTE,
                                    c.buffer_width, c.buffer_height);
  PVSIM_THROW_UNLESS(ok, "OSMesaMakeCurrent failed");
}

void Renderer::Render(const mjModel* model, mjData* data, int camera_id, const RenderRequest& request,
                      RenderedImages& out, const std::vector<Marker>& markers) {
  Context& c = *context_;
  PVSIM_THROW_UNLESS(out.width <= c.buffer_width && out.height <= c.buffer_height, out.width,
                     out.height, c.buffer_width, c.buffer_height);
  PVSIM_THROW_UNLESS(camera_id >= 0 && camera_id < model->ncam, camera_id, model->ncam);
  MakeCurrent();

  c.camera.type = mjCAMERA_FIXED;
  c.camera.fixedcamid = camera_id;
  mjv_updateScene(model, data, &c.option, nullptr, &c.camera, mjCAT_ALL, &c.scene);
  for (const Marker& marker : markers) {
    if (c.scene.ngeom >= c.scene.maxgeom) break;
    mjvGeom* geom = c.scene.geoms + c.scene.ngeom++;
    const mjtNum size[3] = {marker.radius, marker.radius, marker.radius};
    const mjtNum position[3] = {marker.position.x(), marker.position.y(), marker.position.z()};
    const float rgba[4] = {marker.rgba[0], marker.rgba[1], marker.rgba[2], marker.rgba[3]};
    mjv_initGeom(geom, mjGEOM_SPHERE, size, position, nullptr, rgba);
    geom->emission = 1.0f;  // flat colour, so the centroid does not depend on the lights
  }
  const mjrRect viewport = {0, 0, out.width, out.height};
  mjr_render(viewport, &c.scene, &c.mjr);

  const bool want_colour = request.gray || request.rgb;
  mjr_readPixels(want_colour ? rgb_buffer_.data() : nullptr,
                 request.depth ? depth_buffer_.data() : nullptr, viewport, &c.mjr);

  const int width = out.width;
  const int height = out.height;
  for (int row = 0; row < height; ++row) {
    const int gl_row = height - 1 - row;  // GL reads bottom-up
    if (want_colour) {
      const std::uint8_t* source = rgb_buffer_.data() + static_cast<std::size_t>(3) * width * gl_row;
      if (request.rgb) {
        std::copy(source, source + 3 * width, out.rgb.data() + static_cast<std::size_t>(3) * width * row);
      }
      if (request.gray) {
        double* gray_row = out.gray.data() + static_cast<std::ptrdiff_t>(width) * row;
        for (int u = 0; u < width; ++u) {
          gray_row[u] = 0.299 * source[3 * u] + 0.587 * source[3 * u + 1] + 0.114 * source[3 * u + 2];
        }
      }
    }
    if (request.depth) {
      const double extent = model->stat.extent;
      const double z_near = model->vis.map.znear * extent;
      const double z_far = model->vis.map.zfar * extent;
      const float* source = depth_buffer_.data() + static_cast<std::size_t>(width) * gl_row;
      double* depth_row = out.depth.data() + static_cast<std::ptrdiff_t>(width) * row;
      for (int u = 0; u < width; ++u) depth_row[u] = MetricDepth(source[u], z_near, z_far);
    }
  }
}

}  // namespace pvsim::render
