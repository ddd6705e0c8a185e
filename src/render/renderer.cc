// OSMesa context set-up, MuJoCo off-screen rendering and readback into top-row-first images.
#include "render/renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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
  mjrContext mjr;          // planes on the fine grid (min_plane_grid_m): for any light
  mjrContext uniform_mjr;  // planes on uniform_light_plane_grid_m, when has_uniform_mjr
  bool has_uniform_mjr = false;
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

namespace {

// The grid spacing (m) that the renderer gives plane `g` of `model`: at least the model's own and
// `min_grid_m`, and, with max_cells > 0 and a finite plane, at most max_cells cells along its
// longer side.
mjtNum PlaneGrid(const mjModel* model, int g, double min_grid_m, int max_cells) {
  const mjtNum* size = model->geom_size + 3 * g;
  mjtNum grid = std::max(size[2], mjtNum{min_grid_m});
  const mjtNum side = 2.0 * std::max(size[0], size[1]);
  if (max_cells > 0 && side > 0.0) grid = std::max(grid, side / max_cells);
  return grid;
}

// Whether some plane of `model` gets a coarser grid under uniform light than under the fine grid
// (the second MuJoCo context would otherwise draw the same triangles).
bool PlanesGetCoarser(const mjModel* model, const RendererOptions& options) {
  for (int g = 0; g < model->ngeom; ++g) {
    if (model->geom_type[g] != mjGEOM_PLANE) continue;
    const mjtNum fine = PlaneGrid(model, g, options.min_plane_grid_m, 0);
    if (PlaneGrid(model, g, options.uniform_light_plane_grid_m,
                  options.uniform_light_max_plane_cells) > fine)
      return true;
  }
  return false;
}

// Whether every light shining in the scene lights a flat surface evenly: a directional light
// without specular light gives each vertex of a plane the same colour (fixed-function lighting
// depends on the normal and the light's direction only), so the plane's grid does not matter.
// A positional light's direction, distance and spot cone change across the plane.
bool LightsAreUniformOnPlanes(const mjvScene& scene) {
  auto any = [](const float rgb[3]) { return rgb[0] > 0.0f || rgb[1] > 0.0f || rgb[2] > 0.0f; };
  for (int i = 0; i < scene.nlight; ++i) {
    const mjvLight& light = scene.lights[i];
    if (!any(light.ambient) && !any(light.diffuse) && !any(light.specular)) continue;
    if (!light.directional || any(light.specular)) return false;
  }
  return true;
}

// The camera's view as MuJoCo's projection has it: the eye, its axes, and the frustum's near and
// far distances and its edges at the near distance (vertical [bottom, top], horizontal centre ±
// aspect · half height: its left and right follow the viewport's aspect).
struct ViewFrustum {
  ViewFrustum(const mjvGLCamera& camera, int width, int height)
      : eye(camera.pos[0], camera.pos[1], camera.pos[2]),
        forward(camera.forward[0], camera.forward[1], camera.forward[2]),
        up(camera.up[0], camera.up[1], camera.up[2]),
        right(forward.cross(up)),
        near(camera.frustum_near),
        far(camera.frustum_far),
        left(camera.frustum_center - HalfWidth(camera, width, height)),
        right_edge(camera.frustum_center + HalfWidth(camera, width, height)),
        bottom(camera.frustum_bottom),
        top(camera.frustum_top) {}
  static double HalfWidth(const mjvGLCamera& camera, int width, int height) {
    return 0.5 * (camera.frustum_top - camera.frustum_bottom) * width / height;
  }
  Eigen::Vector3d eye, forward, up, right;
  double near, far, left, right_edge, bottom, top;
};

// Whether MuJoCo will draw a reflection in this frame: the only thing it needs the stencil for
// (it marks the mirror's pixels), and a way for geoms out of view to show.
bool SceneReflects(const mjvScene& scene) {
  if (!scene.flags[mjRND_REFLECTION]) return false;
  for (int i = 0; i < scene.ngeom; ++i) {
    if (scene.geoms[i].reflectance > 0.0f) return true;
  }
  return false;
}

// Whether a geom that the camera cannot see leaves no trace in the image: not while a light casts
// shadows or a geom reflects, since geoms out of view or behind others then still show.
bool HiddenGeomsStayHidden(const mjvScene& scene) {
  if (scene.flags[mjRND_SHADOW]) {
    for (int i = 0; i < scene.nlight; ++i) {
      if (scene.lights[i].castshadow) return false;
    }
  }
  return !SceneReflects(scene);
}

// Whether any of the model's materials reflects, so that its frames may need the stencil.
bool ModelMayReflect(const mjModel* model) {
  for (int m = 0; m < model->nmat; ++m) {
    if (model->mat_reflectance[m] > 0.0f) return true;
  }
  return false;
}

// Redefines the storage of the bound renderbuffer, multisampled when samples > 0.
void SetBoundRenderbufferStorage(GLenum format, int samples, int width, int height) {
  if (samples > 0) {
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, width, height);
  } else {
    glRenderbufferStorage(GL_RENDERBUFFER, format, width, height);
  }
}

// Whether `geom` is a plane of finite size (MuJoCo renders a plane of size 0 as infinite).
bool IsFinitePlane(const mjvGeom& geom) {
  return geom.type == mjGEOM_PLANE && geom.size[0] > 0.0f && geom.size[1] > 0.0f;
}

// A geom's local axis `a` (0 x, 1 y, 2 z) in the world: column a of its row-major orientation.
Eigen::Vector3d GeomAxis(const mjvGeom& geom, int a) {
  return {geom.mat[a], geom.mat[3 + a], geom.mat[6 + a]};
}

// Whether `geom` is an opaque finite plane that every ray of the view meets inside its rectangle
// less `margin` (m) on each side, from its front (MuJoCo draws a plane's front only), between the
// near and far planes. `corners` are the directions of the viewport's four corner rays, each 1 m
// deep along the view.
bool CoversTheView(const mjvGeom& geom, const Eigen::Vector3d& eye,
                   const std::array<Eigen::Vector3d, 4>& corners, double near, double far,
                   double margin) {
  if (geom.objtype != mjOBJ_GEOM || !IsFinitePlane(geom) || geom.rgba[3] < 1.0f) return false;
  const Eigen::Vector3d centre(geom.pos[0], geom.pos[1], geom.pos[2]);
  const Eigen::Vector3d normal = GeomAxis(geom, 2);
  const double height = (eye - centre).dot(normal);
  if (height <= 0.0) return false;  // the camera sees its back, which MuJoCo does not draw
  // A homography maps the convex viewport to a convex quadrilateral on the plane: if its corners
  // are inside the rectangle, so is all of it.
  for (const Eigen::Vector3d& ray : corners) {
    const double approach = -ray.dot(normal);
    if (approach <= 0.0) return false;
    const double depth = height / approach;  // m along the view
    if (depth < near || depth > far) return false;
    const Eigen::Vector3d hit = eye + depth * ray - centre;
    if (std::abs(hit.dot(GeomAxis(geom, 0))) >= geom.size[0] - margin ||
        std::abs(hit.dot(GeomAxis(geom, 1))) >= geom.size[1] - margin)
      return false;
  }
  return true;
}

// Whether all of `geom` lies strictly behind the plane through `centre` with the unit `normal`
// (towards the camera): a plane's or a box's corners, any other geom's bounding sphere.
bool WhollyBehind(const mjvGeom& geom, const Eigen::Vector3d& centre,
                  const Eigen::Vector3d& normal) {
  if (geom.objtype != mjOBJ_GEOM) return false;
  const Eigen::Vector3d position(geom.pos[0], geom.pos[1], geom.pos[2]);
  const double depth = (position - centre).dot(normal);
  if (geom.type == mjGEOM_PLANE || geom.type == mjGEOM_BOX) {
    if (geom.type == mjGEOM_PLANE && !IsFinitePlane(geom)) return false;
    const double half_z = geom.type == mjGEOM_BOX ? geom.size[2] : 0.0;
    // The farthest any corner reaches towards the camera: Σ |axis·n| · half size.
    const double reach = std::abs(GeomAxis(geom, 0).dot(normal)) * geom.size[0] +
                         std::abs(GeomAxis(geom, 1).dot(normal)) * geom.size[1] +
                         std::abs(GeomAxis(geom, 2).dot(normal)) * half_z;
    return depth + reach < 0.0;
  }
  return geom.modelrbound > 0.0f && depth + geom.modelrbound < 0.0;
}

// Appends each marker to the scene as an unlit sphere, as far as the scene has room.
void AddMarkers(const std::vector<Marker>& markers, mjvScene& scene) {
  for (const Marker& marker : markers) {
    if (scene.ngeom >= scene.maxgeom) break;
    mjvGeom* geom = scene.geoms + scene.ngeom++;
    const mjtNum size[3] = {marker.radius, marker.radius, marker.radius};
    const mjtNum position[3] = {marker.position.x(), marker.position.y(), marker.position.z()};
    const float rgba[4] = {marker.rgba[0], marker.rgba[1], marker.rgba[2], marker.rgba[3]};
    mjv_initGeom(geom, mjGEOM_SPHERE, size, position, nullptr, rgba);
    geom->emission = 1.0f;  // flat colour, so the centroid does not depend on the lights
  }
}

// Appends each box to the scene as a lit geom, as far as the scene has room.
void AddBoxes(const std::vector<SceneBox>& boxes, mjvScene& scene) {
  for (const SceneBox& box : boxes) {
    if (scene.ngeom >= scene.maxgeom) break;
    mjvGeom* geom = scene.geoms + scene.ngeom++;
    const mjtNum size[3] = {box.half_size.x(), box.half_size.y(), box.half_size.z()};
    const Eigen::Vector3d& p = box.w_T_box.translation();
    const mjtNum position[3] = {p.x(), p.y(), p.z()};
    // MuJoCo's orientation is row-major with the box's axes as columns, as xmat.
    const Eigen::Matrix3d R = box.w_T_box.rotation();
    mjtNum axes[9];
    for (int row = 0; row < 3; ++row) {
      for (int column = 0; column < 3; ++column) axes[3 * row + column] = R(row, column);
    }
    const float rgba[4] = {box.rgba[0], box.rgba[1], box.rgba[2], box.rgba[3]};
    mjv_initGeom(geom, mjGEOM_BOX, size, position, axes, rgba);
  }
}

std::atomic<int> contexts_made{0};
std::atomic<bool> log_gl_renderer_name{true};
}  // namespace

int Renderer::ContextsMade() { return contexts_made.load(); }

void Renderer::SetLogGlRendererName(bool log) { log_gl_renderer_name.store(log); }

Renderer::Renderer(const mjModel* model) : Renderer(model, RendererOptions{}) {}

Renderer::Renderer(const mjModel* model, const RendererOptions& options)
    : context_(std::make_unique<Context>()), options_(options) {
  PVSIM_THROW_UNLESS(options.supersampling >= 1 && options.supersampling <= 8,
                     options.supersampling);
  // The uniform-light grid is a coarser choice for some frames, never a finer one.
  PVSIM_THROW_UNLESS(options.min_plane_grid_m >= 0.0 &&
                         (options.uniform_light_plane_grid_m == 0.0 ||
                          options.uniform_light_plane_grid_m >= options.min_plane_grid_m),
                     options.min_plane_grid_m, options.uniform_light_plane_grid_m);
  Context& c = *context_;
  c.buffer_width = model->vis.global.offwidth;
  c.buffer_height = model->vis.global.offheight;
  // llvmpipe reads LP_NUM_THREADS once, at the process's first context. A frame is now too little
  // work for the hand-off to rasteriser threads: rasterising in the calling thread makes the
  // closed-loop iteration 1.98 ms instead of 2.05-2.13 and a filmed run 1.31 s instead of 1.46
  // (docs/rendering.md#llvmpipe-in-the-calling-thread), so that is the default; a value the user
  // set is kept.
  if (contexts_made.fetch_add(1) == 0 && std::getenv("LP_NUM_THREADS") == nullptr)
    ::setenv("LP_NUM_THREADS", "0", 0);
  c.osmesa = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  PVSIM_THROW_UNLESS(c.osmesa != nullptr, "OSMesaCreateContextExt failed");
  c.default_framebuffer.resize(static_cast<std::size_t>(4) * c.buffer_width * c.buffer_height);
  MakeCurrent();

  mjv_defaultScene(&c.scene);
  mjv_defaultOption(&c.option);
  mjv_defaultCamera(&c.camera);
  mjr_defaultContext(&c.mjr);
  mjv_makeScene(model, &c.scene, 2000);
  MakeMujocoContext(model, options_.min_plane_grid_m, 0, c.mjr);
  if (options_.uniform_light_plane_grid_m > 0.0 && PlanesGetCoarser(model, options_)) {
    mjr_defaultContext(&c.uniform_mjr);
    MakeMujocoContext(model, options_.uniform_light_plane_grid_m,
                      options_.uniform_light_max_plane_cells, c.uniform_mjr);
    c.has_uniform_mjr = true;
  }
  const unsigned char* renderer_name = glGetString(GL_RENDERER);
  gl_renderer_ = renderer_name ? reinterpret_cast<const char*>(renderer_name) : "unknown";
  static std::once_flag logged;
  std::call_once(logged, [this] {
    if (log_gl_renderer_name.load())
      std::fprintf(stderr, "pvsim: GL renderer: %s\n", gl_renderer_.c_str());
  });

  const int k = options_.supersampling;
  const std::size_t samples = static_cast<std::size_t>(k) * k * c.buffer_width * c.buffer_height;
  const std::size_t pixels = static_cast<std::size_t>(c.buffer_width) * c.buffer_height;
  if (options_.float_colour) {
    float_rgb_buffer_.resize(3 * samples);
  } else {
    rgba_buffer_.resize(4 * samples);
  }
  depth_buffer_.resize(samples);
  linear_rgb_.resize(3 * pixels);
}

void Renderer::MakeMujocoContext(const mjModel* model, double min_plane_grid_m, int max_plane_cells,
                                 mjrContext& mjr) {
  if (min_plane_grid_m > 0.0 || max_plane_cells > 0) {
    // MuJoCo builds each plane's triangles once, here, from geom_size[2]: hand it a coarser copy.
    world::UniqueMjModel coarse(mj_copyModel(nullptr, model));
    PVSIM_THROW_UNLESS(coarse != nullptr, "mj_copyModel failed");
    for (int g = 0; g < coarse->ngeom; ++g) {
      if (coarse->geom_type[g] != mjGEOM_PLANE) continue;
      coarse->geom_size[3 * g + 2] = PlaneGrid(model, g, min_plane_grid_m, max_plane_cells);
    }
    mjr_makeContext(coarse.get(), &mjr, mjFONTSCALE_100);
  } else {
    mjr_makeContext(model, &mjr, mjFONTSCALE_100);
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &mjr);
  PVSIM_THROW_UNLESS(mjr.currentBuffer == mjFB_OFFSCREEN, "MuJoCo off-screen buffer unavailable");
  const int k = options_.supersampling;
  if (k > 1 || options_.float_colour)
    ResizeOffscreenBuffers(k * context_->buffer_width, k * context_->buffer_height, mjr);
  if (options_.stencil_only_for_reflections && !ModelMayReflect(model)) {
    SetStencil(false, mjr);
    stencil_dropped_ = true;
  }
}

void Renderer::SetStencil(bool stencil, mjrContext& mjr) {
  const GLenum format = stencil ? GL_DEPTH24_STENCIL8 : GL_DEPTH_COMPONENT24;
  const GLenum attachment = stencil ? GL_DEPTH_STENCIL_ATTACHMENT : GL_DEPTH_ATTACHMENT;
  const auto redefine = [&](unsigned int fbo, unsigned int renderbuffer, int samples) {
    glBindRenderbuffer(GL_RENDERBUFFER, renderbuffer);
    GLint width = 0, height = 0;
    glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_WIDTH, &width);
    glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_HEIGHT, &height);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, 0);
    SetBoundRenderbufferStorage(format, samples, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, renderbuffer);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    PVSIM_THROW_UNLESS(status == GL_FRAMEBUFFER_COMPLETE, "off-screen buffer incomplete", status,
                       stencil);
  };
  redefine(mjr.offFBO, mjr.offDepthStencil, mjr.offSamples);
  if (mjr.offSamples > 0) redefine(mjr.offFBO_r, mjr.offDepthStencil_r, 0);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  mjr_restoreBuffer(&mjr);
  PVSIM_THROW_UNLESS(glGetError() == GL_NO_ERROR, "GL error while redefining the depth buffer");
}

void Renderer::ResizeOffscreenBuffers(int width, int height, mjrContext& mjr) {
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  PVSIM_THROW_UNLESS(width <= max_size && height <= max_size, width, height, max_size);
  // Redefines the storage of MuJoCo's own renderbuffers (same ids, so its FBOs and mjr_readPixels
  // keep working), keeping each one's format except colour when float_colour asks for floats.
  auto redefine = [&](unsigned int renderbuffer, bool colour, int samples) {
    glBindRenderbuffer(GL_RENDERBUFFER, renderbuffer);
    GLint format = 0;
    glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_INTERNAL_FORMAT, &format);
    if (colour && options_.float_colour) format = GL_RGBA32F;
    SetBoundRenderbufferStorage(static_cast<GLenum>(format), samples, width, height);
  };
  redefine(mjr.offColor, true, mjr.offSamples);
  redefine(mjr.offDepthStencil, false, mjr.offSamples);
  if (mjr.offSamples > 0) {
    redefine(mjr.offColor_r, true, 0);
    redefine(mjr.offDepthStencil_r, false, 0);
  }
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  for (unsigned int fbo : {mjr.offFBO, mjr.offSamples > 0 ? mjr.offFBO_r : mjr.offFBO}) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    PVSIM_THROW_UNLESS(status == GL_FRAMEBUFFER_COMPLETE, "resized off-screen buffer incomplete",
                       status, width, height);
  }
  mjr.offWidth = width;
  mjr.offHeight = height;
  mjr_restoreBuffer(&mjr);
  PVSIM_THROW_UNLESS(glGetError() == GL_NO_ERROR, "GL error while resizing the off-screen buffer");
}

Renderer::~Renderer() {
  if (!context_) return;
  MakeCurrent();
  mjr_freeContext(&context_->mjr);
  if (context_->has_uniform_mjr) mjr_freeContext(&context_->uniform_mjr);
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

void Renderer::Render(const mjModel* model, mjData* data, int camera_id,
                      const RenderRequest& request, RenderedImages& out,
                      const std::vector<Marker>& markers) {
  Context& c = *context_;
  PVSIM_THROW_UNLESS(out.width <= c.buffer_width && out.height <= c.buffer_height, out.width,
                     out.height, c.buffer_width, c.buffer_height);
  PVSIM_THROW_UNLESS(camera_id >= 0 && camera_id < model->ncam, camera_id, model->ncam);
  MakeCurrent();

  c.camera.type = mjCAMERA_FIXED;
  c.camera.fixedcamid = camera_id;
  mjv_updateScene(model, data, &c.option, nullptr, &c.camera, mjCAT_ALL, &c.scene);
  if (!request.hidden_geoms.empty()) LeaveOut(request.hidden_geoms);
  culled_geoms_ = 0;
  const bool may_cull = HiddenGeomsStayHidden(c.scene);
  if (stencil_dropped_ && SceneReflects(c.scene)) {
    SetStencil(true, c.mjr);
    if (c.has_uniform_mjr) SetStencil(true, c.uniform_mjr);
    stencil_dropped_ = false;
  }
  if (options_.cull_outside_frustum && may_cull) CullOutsideFrustum(out.width, out.height);
  last_frame_uniform_ = c.has_uniform_mjr && LightsAreUniformOnPlanes(c.scene);
  // Only on the uniform-light grid: on the fine one, the case logs of the thesis variation (its
  // spot) changed, so a plane's drawn edge there is not where its cells say
  // (docs/rendering.md#culling).
  if (options_.cull_behind_covering_planes && may_cull && last_frame_uniform_)
    CullBehindCoveringPlanes(model, out.width, out.height);
  if (options_.draw_front_to_back) SortFrontToBack();
  AddMarkers(markers, c.scene);
  AddBoxes(request.boxes, c.scene);
  mjrContext& mjr = last_frame_uniform_ ? c.uniform_mjr : c.mjr;
  // mjr_render draws into the bound framebuffer, which is the other context's after a switch.
  if (c.has_uniform_mjr) mjr_setBuffer(mjFB_OFFSCREEN, &mjr);
  const int k = options_.supersampling;
  const mjrRect viewport = {0, 0, k * out.width, k * out.height};
  mjr_render(viewport, &c.scene, &mjr);

  const bool want_colour = request.gray || request.rgb;
  if (want_colour) ReadColour(viewport, mjr);
  if (request.depth) mjr_readPixels(nullptr, depth_buffer_.data(), viewport, &mjr);

  const int width = out.width;
  const int height = out.height;
  const bool blur = request.gray && request.psf_sigma_px > 0.0;
  if (blur) psf_.Prepare(request.psf_sigma_px, context_->buffer_width);
  if (want_colour && !request.gray && k == 1 && !options_.float_colour) {
    CopyRgbRows(width, height, out);  // the 8-bit samples as they are (the video's outside view)
  } else if (request.gray && !request.rgb && k == 1 && !options_.float_colour) {
    // The servo's image: luma and PSF in one pass down the rows.
    if (blur) {
      psf_.BlurLuma(rgba_buffer_.data(), width, height, out.gray.data());
    } else {
      LumaOfRgbaRows(rgba_buffer_.data(), width, height, out.gray.data());
    }
  } else if (want_colour) {
    IntegratePixels(width, height);
    const double* linear = linear_rgb_.data();
    for (int i = 0; i < width * height; ++i) {
      if (request.gray) {
        out.gray.data()[i] =
            0.299 * linear[3 * i] + 0.587 * linear[3 * i + 1] + 0.114 * linear[3 * i + 2];
      }
      if (request.rgb) {
        for (int ch = 0; ch < 3; ++ch) {
          out.rgb[3 * i + ch] =
              static_cast<std::uint8_t>(std::lround(std::clamp(linear[3 * i + ch], 0.0, 255.0)));
        }
      }
    }
    if (blur) psf_.BlurInPlace(out.gray.data(), width, height);
  }
  if (request.depth) ConvertDepth(model, width, height, out.depth);
}

void Renderer::ConvertDepth(const mjModel* model, int width, int height, DepthImage& depth) const {
  const int k = options_.supersampling;
  const double extent = model->stat.extent;
  const double z_near = model->vis.map.znear * extent;
  const double z_far = model->vis.map.zfar * extent;
  const int buffer_width = k * width;
  const double weight = 1.0 / (k * k);
  for (int row = 0; row < height; ++row) {
    double* depth_row = depth.data() + static_cast<std::ptrdiff_t>(width) * row;
    for (int u = 0; u < width; ++u) {
      double sum = 0.0;
      for (int dy = 0; dy < k; ++dy) {
        const int gl_row = k * (height - 1 - row) + dy;  // GL reads bottom-up
        const float* source =
            depth_buffer_.data() + static_cast<std::size_t>(buffer_width) * gl_row + k * u;
        for (int dx = 0; dx < k; ++dx) sum += MetricDepth(source[dx], z_near, z_far);
      }
      depth_row[u] = sum * weight;
    }
  }
}

void Renderer::LeaveOut(const std::vector<int>& sorted_geom_ids) {
  mjvScene& scene = context_->scene;
  int kept = 0;
  for (int i = 0; i < scene.ngeom; ++i) {
    const mjvGeom& geom = scene.geoms[i];
    const bool hidden =
        geom.objtype == mjOBJ_GEOM &&
        std::binary_search(sorted_geom_ids.begin(), sorted_geom_ids.end(), geom.objid);
    if (!hidden) scene.geoms[kept++] = geom;
  }
  scene.ngeom = kept;
}

void Renderer::CullOutsideFrustum(int width, int height) {
  mjvScene& scene = context_->scene;
  const ViewFrustum view(scene.camera[0], width, height);
  const Eigen::Vector3d& position = view.eye;
  const Eigen::Vector3d &forward = view.forward, &up = view.up, &right = view.right;
  const double near = view.near, far = view.far;
  const double left = view.left, right_edge = view.right_edge;
  const double bottom = view.bottom, top = view.top;
  // Signed distance of (lateral, depth) beyond the side plane through the eye and edge e at `near`.
  auto beyond = [near](double lateral, double depth, double edge, double sign) {
    return sign * (lateral * near - edge * depth) / std::hypot(near, edge);
  };
  int kept = 0;
  for (int i = 0; i < scene.ngeom; ++i) {
    const mjvGeom& geom = scene.geoms[i];
    double radius = geom.modelrbound;
    if (geom.type == mjGEOM_PLANE) {
      radius = IsFinitePlane(geom) ? std::hypot(geom.size[0], geom.size[1]) : 0.0;
    }
    bool outside = false;
    if (geom.objtype == mjOBJ_GEOM && radius > 0.0) {
      const Eigen::Vector3d p = Eigen::Vector3d(geom.pos[0], geom.pos[1], geom.pos[2]) - position;
      const double x = p.dot(right), y = p.dot(up), z = p.dot(forward);
      outside = z < near - radius || z > far + radius || beyond(x, z, right_edge, 1.0) > radius ||
                beyond(x, z, left, -1.0) > radius || beyond(y, z, top, 1.0) > radius ||
                beyond(y, z, bottom, -1.0) > radius;
    }
    if (outside) {
      ++culled_geoms_;
    } else {
      scene.geoms[kept++] = geom;
    }
  }
  scene.ngeom = kept;
}

void Renderer::CullBehindCoveringPlanes(const mjModel* model, int width, int height) {
  mjvScene& scene = context_->scene;
  const ViewFrustum view(scene.camera[0], width, height);
  const Eigen::Vector3d& eye = view.eye;
  const double near = view.near;
  const std::array<double, 2> across = {view.left, view.right_edge};
  const std::array<double, 2> along = {view.bottom, view.top};
  std::array<Eigen::Vector3d, 4> corners;
  for (int c = 0; c < 4; ++c)
    corners[c] = (view.forward * near + view.right * across[c % 2] + view.up * along[c / 2]) / near;
  for (int p = 0; p < scene.ngeom; ++p) {
    const mjvGeom& cover = scene.geoms[p];
    if (cover.objtype != mjOBJ_GEOM || cover.type != mjGEOM_PLANE) continue;
    // MuJoCo draws a plane in whole cells of its grid, so its edges may fall short of its size by
    // up to a cell.
    const double margin = PlaneGrid(model, cover.objid, options_.uniform_light_plane_grid_m,
                                    options_.uniform_light_max_plane_cells);
    if (!CoversTheView(cover, eye, corners, near, view.far, margin)) continue;
    const Eigen::Vector3d centre(cover.pos[0], cover.pos[1], cover.pos[2]);
    const Eigen::Vector3d normal = GeomAxis(cover, 2);
    int kept = 0;
    for (int i = 0; i < scene.ngeom; ++i) {
      if (i != p && WhollyBehind(scene.geoms[i], centre, normal)) {
        ++culled_geoms_;
        continue;
      }
      if (i == p) p = kept;  // the cover moves down with the geoms kept before it
      scene.geoms[kept++] = scene.geoms[i];
    }
    scene.ngeom = kept;
  }
}

void Renderer::SortFrontToBack() {
  mjvScene& scene = context_->scene;
  const mjvGLCamera& camera = scene.camera[0];
  const Eigen::Vector3f eye(camera.pos[0], camera.pos[1], camera.pos[2]);
  for (int i = 0; i < scene.ngeom; ++i) {
    mjvGeom& geom = scene.geoms[i];
    geom.camdist = (Eigen::Vector3f(geom.pos[0], geom.pos[1], geom.pos[2]) - eye).squaredNorm();
  }
  // Transparent geoms keep their place: MuJoCo sorts and draws them after the opaque ones. Their
  // alpha says which they are: mjvGeom::transparent is set by mjr_render, so before it the field
  // holds whatever the slot held (uninitialised memory in a fresh scene: the sanitized build's
  // malloc fill made two renders of one view differ).
  // Insertion sort: a few dozen geoms, already nearly in order from one frame to the next, and no
  // allocation.
  for (int i = 1; i < scene.ngeom; ++i) {
    if (scene.geoms[i].rgba[3] < 1.0f) continue;
    const mjvGeom moving = scene.geoms[i];
    int j = i;
    while (j > 0 && scene.geoms[j - 1].rgba[3] >= 1.0f &&
           scene.geoms[j - 1].camdist > moving.camdist) {
      scene.geoms[j] = scene.geoms[j - 1];
      --j;
    }
    scene.geoms[j] = moving;
  }
}

void Renderer::ReadColour(const mjrRect& viewport, const mjrContext& mjr) {
  if (mjr.offSamples > 0) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, mjr.offFBO);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, mjr.offFBO_r);
    glBlitFramebuffer(viewport.left, viewport.bottom, viewport.left + viewport.width,
                      viewport.bottom + viewport.height, viewport.left, viewport.bottom,
                      viewport.left + viewport.width, viewport.bottom + viewport.height,
                      GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, mjr.offFBO_r);
  } else {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, mjr.offFBO);
  }
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  // 8-bit colour as RGBA, the renderbuffer's own layout: Mesa then copies the rows as they are,
  // where GL_RGB converts pixel by pixel (0.065 against 0.012 ms a 320 x 240 frame).
  if (options_.float_colour) {
    glReadPixels(viewport.left, viewport.bottom, viewport.width, viewport.height, GL_RGB, GL_FLOAT,
                 float_rgb_buffer_.data());
  } else {
    glReadPixels(viewport.left, viewport.bottom, viewport.width, viewport.height, GL_RGBA,
                 GL_UNSIGNED_BYTE, rgba_buffer_.data());
  }
  mjr_restoreBuffer(&mjr);
}

void Renderer::CopyRgbRows(int width, int height, RenderedImages& out) const {
  const std::size_t pixels = static_cast<std::size_t>(width);
  for (int row = 0; row < height; ++row) {
    const std::uint8_t* source =
        rgba_buffer_.data() + 4 * pixels * (height - 1 - row);  // bottom-up
    std::uint8_t* target = out.rgb.data() + 3 * pixels * row;
    for (std::size_t u = 0; u < pixels; ++u) {
      target[3 * u] = source[4 * u];
      target[3 * u + 1] = source[4 * u + 1];
      target[3 * u + 2] = source[4 * u + 2];
    }
  }
}

void Renderer::IntegratePixels(int width, int height) {
  // Averages each k×k block of the bottom-up GL buffer into linear_rgb_ (top row first, [0, 255]).
  const int k = options_.supersampling;
  const int buffer_width = k * width;
  const double scale = options_.float_colour ? 255.0 / (k * k) : 1.0 / (k * k);
  const int channels = options_.float_colour ? 3 : 4;  // ReadColour's layouts
  for (int row = 0; row < height; ++row) {
    double* target = linear_rgb_.data() + static_cast<std::size_t>(3) * width * row;
    for (int u = 0; u < width; ++u) {
      double sum[3] = {0.0, 0.0, 0.0};
      for (int dy = 0; dy < k; ++dy) {
        const std::size_t offset =
            static_cast<std::size_t>(channels) *
            (static_cast<std::size_t>(buffer_width) * (k * (height - 1 - row) + dy) + k * u);
        for (int dx = 0; dx < channels * k; dx += channels) {
          for (int ch = 0; ch < 3; ++ch) {
            sum[ch] += options_.float_colour
                           ? static_cast<double>(float_rgb_buffer_[offset + dx + ch])
                           : static_cast<double>(rgba_buffer_[offset + dx + ch]);
          }
        }
      }
      for (int ch = 0; ch < 3; ++ch) target[3 * u + ch] = sum[ch] * scale;
    }
  }
}

}  // namespace pvsim::render
