// Off-screen rendering of a MuJoCo camera through OSMesa: gray, RGB and metric depth images.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "core/types.h"
#include "render/psf.h"
#include "world/world.h"

namespace pvsim::render {

/// One rendered view, sized once; row 0 is the top of the image (docs/conventions.md#images).
struct RenderedImages {
  RenderedImages() = default;
  RenderedImages(int width, int height);

  int width = 0;
  int height = 0;
  GrayImage gray;                 // height x width, 0.299 R + 0.587 G + 0.114 B in [0, 255]
  DepthImage depth;               // height x width, metric distance along the optical axis, m
  std::vector<std::uint8_t> rgb;  // height x width x 3, row-major, row 0 at the top
};

/// Standard deviation of the camera point-spread function the servo pipeline uses by default (the
/// episode's `camera.psf_sigma_px`), px. With it, the rendered change of PVS and A_J exceeds L·v by
/// at most 4 % (ViSP's derivative filter underestimates sharper images: 7 % at 1 px, 20–30 % at 0);
/// docs/rendering.md has the measurements.
inline constexpr double kDefaultCameraPsfSigmaPx = 2.0;

/// A box added to the rendered scene only (not to the model): lit as the scene's geoms are, it
/// casts no shadow and collides with nothing (the moving occluder, world/occluder.h).
struct SceneBox {
  Eigen::Isometry3d w_T_box = Eigen::Isometry3d::Identity();  // its centre and axes, world frame
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();         // m, along its own axes
  Eigen::Vector4f rgba = Eigen::Vector4f(0.3f, 0.3f, 0.3f, 1.0f);
};

/// What to read back after rendering; depth and colour readbacks each cost time.
struct RenderRequest {
  bool gray = true;
  bool rgb = false;
  bool depth = false;
  /// The camera's point-spread function: a Gaussian of this standard deviation (output px) blurs
  /// the gray image after pixel-area integration, as a lens does; 0 (the renderer's default) leaves
  /// it sharp. The RGB image (videos, display) and depth are never blurred.
  double psf_sigma_px = 0.0;
  /// Model geoms left out of the image, sorted (a free-flying camera's arm, which it does not
  /// have): as if they were not in the model, their shadows and reflections gone with them.
  std::vector<int> hidden_geoms;
  /// Boxes drawn besides the model's geoms, as far as the scene has room.
  std::vector<SceneBox> boxes;
};

/// How the camera turns the scene into pixels; fixed at construction because it sizes the GL
/// buffers.
struct RendererOptions {
  /// k: renders k·W × k·H and averages each k×k block, integrating light over each pixel's area as
  /// a sensor does (1: one sample at each pixel centre).
  int supersampling = 1;
  /// Renders colour into a 32-bit float buffer, so gray levels are not quantised to 8 bits
  /// (MuJoCo's own buffer is RGBA8); RGB output stays 8-bit.
  bool float_colour = false;
  /// Leaves out of the GL scene every model geom whose bounding sphere lies wholly outside the
  /// camera's view frustum (MuJoCo submits them all). The image does not change: culling is skipped
  /// while a light casts shadows or a geom reflects, since geoms out of view then still show.
  bool cull_outside_frustum = true;
  /// Also leaves out every model geom wholly behind an opaque plane geom that covers the whole
  /// view (the four corner rays of the viewport meet it inside its rectangle, from its front):
  /// the floor and the table behind the target. Only in frames on the uniform-light grid (see
  /// below), and with the same guard as above.
  bool cull_behind_covering_planes = true;
  /// Submits the opaque geoms nearest first, so that llvmpipe's early depth test drops what lies
  /// behind them (the floor and the table under the target) before texturing and lighting it.
  /// MuJoCo submits them in model order. Only the order of opaque geoms changes, so the image does
  /// not, except where two surfaces have the same depth.
  bool draw_front_to_back = true;
  /// Smallest grid spacing (m) of the triangles MuJoCo builds for each plane geom (a plane's third
  /// size, used only for rendering; lighting is per vertex) in frames that a positional light
  /// shines on. The scene's 1-mm target grid is 516 k triangles, most of a frame's cost on
  /// llvmpipe. At 3 mm (3.3 px at Z*) the fronto-parallel view is byte-identical, tilted views
  /// differ by at most one gray level on < 0.1 % of pixels, and the spot's cone keeps its place and
  /// area (lighting_test); at 1 cm the cone's edge visibly moves. 0 keeps the model's spacing.
  double min_plane_grid_m = 0.003;
  /// Grid spacing (m) of every plane in frames lit only by directional lights without specular
  /// light. Those light a flat surface evenly, so per-vertex lighting needs no grid there and the
  /// image differs from the fine grid's only by rasterisation rounding. The renderer keeps a second
  /// MuJoCo context with these planes and picks one of the two each frame from the lights that
  /// shine in it. Not coarser: llvmpipe interpolates in single precision, and across larger
  /// triangles the image becomes a rougher function of the pose. 0 leaves every frame on the fine
  /// grid.
  double uniform_light_plane_grid_m = 0.05;
  /// In those frames also, at most this many grid cells along a plane's longer side (0: no
  /// bound), so that a large plane is not tens of thousands of triangles that per-vertex lighting
  /// does not need: the scene's 8-m floor, on its own 10-cm grid, was 12 800 triangles in every
  /// frame, hidden behind the target in most wrist-camera frames and a third of the outside view's
  /// cost. The target (0.6 m at 5 cm: 12 cells) keeps its grid; the floor gets 0.5-m cells.
  int uniform_light_max_plane_cells = 16;
  /// A depth buffer without stencil while no geom reflects (MuJoCo's stencil marks mirrors; its
  /// buffer is 24-bit depth + 8-bit stencil). Each frame clears depth alone, which on a buffer
  /// with stencil llvmpipe does pixel by pixel to keep the stencil bits, 3 % of a wrist frame. The
  /// depth keeps its 24 bits, so the images and the depth do not change. A frame with a
  /// reflecting geom gives the stencil back for the renderer's life.
  bool stencil_only_for_reflections = true;
};

/// A small sphere added to the rendered scene only (not to the model), e.g. to test the camera
/// model.
struct Marker {
  Eigen::Vector3d position;  // world frame, m
  double radius = 0.002;     // m
  Eigen::Vector4f rgba = Eigen::Vector4f(1.0f, 0.0f, 0.0f, 1.0f);
};

/// An OSMesa context and MuJoCo's off-screen renderer for one model; use each Renderer from one
/// thread. Several renderers may live in one process, one per thread. The process's first
/// renderer sets LP_NUM_THREADS=0 when it is unset, so that llvmpipe rasterises in the calling
/// thread (faster than handing each frame to rasteriser threads;
/// docs/rendering.md#llvmpipe-in-the-calling-thread).
class Renderer {
 public:
  /// Creates the GL context and uploads the model's meshes and textures.
  /// @throws InternalError when OSMesa or MuJoCo's renderer cannot be set up.
  explicit Renderer(const mjModel* model);
  /// As above, with the camera's sampling options; the off-screen buffer grows to k·offwidth ×
  /// k·offheight.
  /// @throws InternalError when OSMesa or MuJoCo's renderer cannot be set up or the options are
  /// invalid.
  Renderer(const mjModel* model, const RendererOptions& options);
  ~Renderer();

  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders camera `camera_id` of (model, data) into `out` (already sized). `model` may be a copy
  /// of the one given at construction with different lights; its meshes and textures must be the
  /// same. Positions in `data` must be current (mj_kinematics and mj_camlight, or mj_forward).
  void Render(const mjModel* model, mjData* data, int camera_id, const RenderRequest& request,
              RenderedImages& out, const std::vector<Marker>& markers = {});

  /// The GL_RENDERER string of this context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& gl_renderer() const { return gl_renderer_; }

  /// How many geoms the last Render left out of the GL scene: outside the view frustum, or wholly
  /// behind a plane that covers the view.
  int culled_geoms() const { return culled_geoms_; }
  /// Whether the depth buffers now have a stencil (RendererOptions::stencil_only_for_reflections).
  bool depth_has_stencil() const { return !stencil_dropped_; }

  /// Whether the last Render drew its planes on the uniform-light grid (no positional or
  /// specular light shone in that frame).
  bool last_frame_on_uniform_light_grid() const { return last_frame_uniform_; }

  /// The options this renderer was built with.
  const RendererOptions& options() const { return options_; }

  /// How many renderers (OSMesa contexts) this process has made so far. A process forked after
  /// the first inherits llvmpipe's state but not its rasteriser threads, so it must not render.
  static int ContextsMade();

  /// Whether the process's first renderer prints the GL renderer's name to stderr (default true).
  /// Worker processes after the first turn it off: the first has said it.
  static void SetLogGlRendererName(bool log);

 private:
  void MakeCurrent();
  void MakeMujocoContext(const mjModel* model, double min_plane_grid_m, int max_plane_cells,
                         mjrContext& mjr);
  // Drops the scene's geoms of these model geoms (RenderRequest::hidden_geoms).
  void LeaveOut(const std::vector<int>& sorted_geom_ids);
  void CullOutsideFrustum(int width, int height);
  // On the uniform-light grid only.
  void CullBehindCoveringPlanes(const mjModel* model, int width, int height);
  void SortFrontToBack();
  void ResizeOffscreenBuffers(int width, int height, mjrContext& mjr);
  // Redefines the depth buffers of `mjr`'s off-screen framebuffers as 24-bit depth with or
  // without 8-bit stencil.
  static void SetStencil(bool stencil, mjrContext& mjr);
  // Colour into rgba_buffer_, or float_rgb_buffer_ when float_colour.
  void ReadColour(const mjrRect& viewport, const mjrContext& mjr);
  void IntegratePixels(int width, int height);
  // Metric depth from depth_buffer_, averaged over each k×k block, top row first.
  void ConvertDepth(const mjModel* model, int width, int height, DepthImage& depth) const;
  // RGB alone from one sample per pixel in 8 bits: the rows of rgba_buffer_, top row first, into
  // out.rgb (what IntegratePixels and rounding would give, without the doubles).
  void CopyRgbRows(int width, int height, RenderedImages& out) const;

  struct Context;
  std::unique_ptr<Context> context_;
  RendererOptions options_;
  std::string gl_renderer_;
  int culled_geoms_ = 0;
  bool last_frame_uniform_ = false;
  // The depth buffers have no stencil (stencil_only_for_reflections).
  bool stencil_dropped_ = false;
  std::vector<std::uint8_t>
      rgba_buffer_;  // (k·offheight) x (k·offwidth) x 4, bottom row first (GL order)
  std::vector<float> float_rgb_buffer_;  // (k·offheight) x (k·offwidth) x 3, linear [0, 1], when
                                         // float_colour
  std::vector<float>
      depth_buffer_;  // (k·offheight) x (k·offwidth), GL depth in [0, 1], bottom row first
  std::vector<double> linear_rgb_;  // offheight x offwidth x 3, [0, 255], row 0 at the top
  GaussianPsf psf_;
};

/// Converts OpenGL's depth-buffer value in [0, 1] into metric depth for the given clip planes (m).
double MetricDepth(double buffer_depth, double z_near, double z_far);

}  // namespace pvsim::render
