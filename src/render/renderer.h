// Off-screen rendering of a MuJoCo camera through OSMesa: gray, RGB and metric depth images.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/types.h"
#include "world/world.h"

namespace pvsim::render {

/// One rendered view, sized once; row 0 is the top of the image (SPEC §2).
struct RenderedImages {
  RenderedImages() = default;
  RenderedImages(int width, int height);

  int width = 0;
  int height = 0;
  GrayImage gray;                  // height x width, 0.299 R + 0.587 G + 0.114 B in [0, 255]
  DepthImage depth;                // height x width, metric distance along the optical axis, m
  std::vector<std::uint8_t> rgb;   // height x width x 3, row-major, row 0 at the top
};

/// What to read back after rendering; depth and colour readbacks each cost time.
struct RenderRequest {
  bool gray = true;
  bool rgb = false;
  bool depth = false;
};

/// A small sphere added to the rendered scene only (not to the model), e.g. to test the camera model.
struct Marker {
  Eigen::Vector3d position;  // world frame, m
  double radius = 0.002;     // m
  Eigen::Vector4f rgba = Eigen::Vector4f(1.0f, 0.0f, 0.0f, 1.0f);
};

/// An OSMesa context and MuJoCo's off-screen renderer for one model; use each Renderer from one thread.
/// Several renderers may live in one process, one per thread.
class Renderer {
 public:
  /// Creates the GL context and uploads the model's meshes and textures.
  /// @throws InternalError when OSMesa or MuJoCo's renderer cannot be set up.
  explicit Renderer(const mjModel* model);
  ~Renderer();

  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders camera `camera_id` of (model, data) into `out` (already sized). `model` may be a copy of the
  /// one given at construction with different lights; its meshes and textures must be the same.
  /// Positions in `data` must be current (mj_kinematics and mj_camlight, or mj_forward).
  void Render(const mjModel* model, mjData* data, int camera_id, const RenderRequest& request,
              RenderedImages& out, const std::vector<Marker>& markers = {});

  /// The GL_RENDERER string of this context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& gl_renderer() const { return gl_renderer_; }

 private:
  void MakeCurrent();

  struct Context;
  std::unique_ptr<Context> context_;
  std::string gl_renderer_;
  std::vector<std::uint8_t> rgb_buffer_;  // offheight x offwidth x 3, bottom row first (GL order)
  std::vector<float> depth_buffer_;       // offheight x offwidth, GL depth in [0, 1], bottom row first
};

/// Converts OpenGL's depth-buffer value in [0, 1] into metric depth for the given clip planes (m).
double MetricDepth(double buffer_depth, double z_near, double z_far);

}  // namespace pvsim::render
