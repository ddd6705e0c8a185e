// Renderer tests against independent geometry: projected 3-D markers, the target plane's depth,
// byte-identical repeats, light edits, several renderers on several threads, and the camera model
// (point-spread function against OpenCV's Gaussian, supersampling, float colour, frustum culling).
#include "render/renderer.h"
#include "core/errors.h"

#include <gtest/gtest.h>
#include <random>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

namespace pvsim::render {
namespace {

RenderRequest Request(bool gray, bool rgb, bool depth) {
  RenderRequest request;
  request.gray = gray;
  request.rgb = rgb;
  request.depth = depth;
  return request;
}

// How two RGB images differ: the largest difference of a channel value, and how many differ.
struct RgbDifference {
  int worst = 0;
  int differing = 0;
};
RgbDifference CompareRgb(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  RgbDifference difference;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const int d = std::abs(a[i] - b[i]);
    difference.worst = std::max(difference.worst, d);
    difference.differing += d > 0;
  }
  return difference;
}

class RendererTest : public ::testing::Test {
 protected:
  RendererTest()
      : world_(testing::ThesisWorldOptions()),
        state_(world_),
        renderer_(world_.model()),
        images_(world_.intrinsics().width, world_.intrinsics().height) {
    MoveCameraTo(world::DesiredCameraPose(state_.TargetPose(world_), testing::kThesisDepth));
  }

  void MoveCameraTo(const Eigen::Isometry3d& w_T_cam) {
    const world::IkResult result = world::SolveCameraPose(world_, state_, w_T_cam, world_.home());
    ASSERT_TRUE(result.converged) << result.problem;
  }

  // Gray, RGB and depth of one view from two renderers, expected to the bit.
  static void ExpectSameBits(const RenderedImages& a, const RenderedImages& b) {
    EXPECT_EQ(a.rgb, b.rgb);
    EXPECT_EQ((a.gray - b.gray).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((a.depth - b.depth).cwiseAbs().maxCoeff(), 0.0);
  }

  void Render(const RenderRequest& request, const std::vector<Marker>& markers = {},
              const mjModel* model = nullptr) {
    renderer_.Render(model ? model : world_.model(), state_.data(), world_.camera_id(), request,
                     images_, markers);
  }

  // The desired camera pose and the three start poses of docs/cases.md.
  std::vector<Eigen::Isometry3d> DesiredAndStartPoses() const {
    const Eigen::Isometry3d w_T_o = state_.TargetPose(world_);
    std::vector<Eigen::Isometry3d> poses = {world::DesiredCameraPose(w_T_o, testing::kThesisDepth)};
    for (const testing::NamedCase& named : testing::ThesisCases()) {
      poses.push_back(world::StartCameraPose(w_T_o, testing::kThesisDepth, named.offset));
    }
    return poses;
  }

  // Mean gray over the central half of the image, which shows only the target.
  double CentralMeanGray() const {
    const int w = images_.width, h = images_.height;
    return images_.gray.block(h / 4, w / 4, h / 2, w / 2).mean();
  }

  world::World world_;
  world::WorldState state_;
  Renderer renderer_;
  RenderedImages images_;
};

// Renders one small red marker at each (u, v, depth) of `targets_uvz`, floating between camera and
// target, and checks that the centroid of each rendered red disc is within 0.25 px of (u, v).
void ExpectMarkersWherePredicted(const world::World& world, world::WorldState& state,
                                 Renderer& renderer, RenderedImages& images,
                                 const std::vector<Eigen::Vector3d>& targets_uvz) {
  const Intrinsics& k = world.intrinsics();
  const Eigen::Isometry3d w_T_cam = state.CameraPose(world);
  for (const Eigen::Vector3d& uvz : targets_uvz) {
    const double z = uvz.z();
    Marker marker;
    marker.position =
        w_T_cam * Eigen::Vector3d((uvz.x() - k.cx) / k.fx * z, (uvz.y() - k.cy) / k.fy * z, z);
    marker.radius = 0.004 * z / 0.6;  // about 5.8 px, so the binary disc's centroid is sharp
    renderer.Render(world.model(), state.data(), world.camera_id(), Request(false, true, false),
                    images, {marker});
    double sum_u = 0, sum_v = 0, count = 0;
    for (int v = 0; v < images.height; ++v) {
      for (int u = 0; u < images.width; ++u) {
        const std::uint8_t* px = images.rgb.data() + 3 * (v * images.width + u);
        if (px[0] > 200 && px[1] < 60 && px[2] < 60) {
          sum_u += u;
          sum_v += v;
          ++count;
        }
      }
    }
    ASSERT_GT(count, 30) << "marker at " << uvz.transpose() << " not seen";
    EXPECT_NEAR(sum_u / count, uvz.x(), 0.25) << "marker at " << uvz.transpose();
    EXPECT_NEAR(sum_v / count, uvz.y(), 0.25) << "marker at " << uvz.transpose();
  }
}

// Four of those pixels, two near opposite corners, for the camera options' checks.
const std::vector<Eigen::Vector3d> kSomeMarkerPixels = {
    {30.0, 25.0, 0.55}, {293.0, 218.0, 0.5}, {159.5, 119.5, 0.7}, {200.3, 80.7, 0.6}};

TEST_F(RendererTest, MarkersAppearWhereIntrinsicsAndPosePredict) {
  // Pixels spread over the image, several near the corners.
  ExpectMarkersWherePredicted(world_, state_, renderer_, images_,
                              {{30.0, 25.0, 0.55},
                               {290.0, 22.0, 0.6},
                               {25.0, 215.0, 0.65},
                               {293.0, 218.0, 0.5},
                               {159.5, 119.5, 0.7},
                               {200.3, 80.7, 0.6}});
}

TEST_F(RendererTest, DepthAtDesiredPoseIsTheTargetPlane) {
  Render(Request(false, false, true));
  const DepthImage& depth = images_.depth;
  const double centre = depth.block(119, 159, 2, 2).mean();
  EXPECT_NEAR(centre, testing::kThesisDepth, 1e-3);
  EXPECT_LT((depth.array() - testing::kThesisDepth).abs().maxCoeff(), 1e-3);
}

TEST_F(RendererTest, DepthAtTiltedStartPoseMatchesThePlane) {
  const testing::NamedCase thesis1 = testing::ThesisCases()[1];
  MoveCameraTo(
      world::StartCameraPose(state_.TargetPose(world_), testing::kThesisDepth, thesis1.offset));
  Render(Request(false, false, true));
  const Eigen::Isometry3d c_T_o = state_.CameraPose(world_).inverse() * state_.TargetPose(world_);
  const Eigen::Vector3d normal = c_T_o.linear().col(2);  // target z, in the camera frame
  const double offset = normal.dot(c_T_o.translation());
  const Intrinsics& k = world_.intrinsics();
  double worst = 0.0;
  int on_target = 0;
  for (int v = 0; v < images_.height; ++v) {
    for (int u = 0; u < images_.width; ++u) {
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double z = offset / normal.dot(ray);
      const Eigen::Vector3d p_o = c_T_o.inverse() * (z * ray);
      if (std::abs(p_o.x()) > 0.29 || std::abs(p_o.y()) > 0.205) continue;  // off the target
      worst = std::max(worst, std::abs(images_.depth(v, u) - z));
      ++on_target;
    }
  }
  EXPECT_GT(on_target, images_.width * images_.height / 2);
  EXPECT_LT(worst, 1e-3);
}

TEST_F(RendererTest, ImageIsUprightAndNotMirrored) {
  // A marker to the camera's right (+x) and one below (+y) show up right of and below the centre.
  const Eigen::Isometry3d w_T_cam = state_.CameraPose(world_);
  Marker right, below;
  right.position = w_T_cam * Eigen::Vector3d(0.05, 0.0, 0.6);
  below.position = w_T_cam * Eigen::Vector3d(0.0, 0.05, 0.6);
  below.rgba = Eigen::Vector4f(0.0f, 0.0f, 1.0f, 1.0f);
  Render(Request(false, true, false), {right, below});
  const std::uint8_t* expected_red = images_.rgb.data() + 3 * (120 * 320 + 160 + 72);
  const std::uint8_t* expected_blue = images_.rgb.data() + 3 * ((120 + 72) * 320 + 160);
  EXPECT_GT(expected_red[0], 200);
  EXPECT_LT(expected_red[2], 60);
  EXPECT_GT(expected_blue[2], 200);
  EXPECT_LT(expected_blue[0], 60);
}

TEST_F(RendererTest, RepeatedRendersAreByteIdentical) {
  Render(Request(true, true, true));
  const std::vector<std::uint8_t> first_rgb = images_.rgb;
  const GrayImage first_gray = images_.gray;
  const DepthImage first_depth = images_.depth;
  Render(Request(true, true, true));
  EXPECT_EQ(first_rgb, images_.rgb);
  EXPECT_EQ((first_gray - images_.gray).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((first_depth - images_.depth).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(RendererTest, KeyLightDiffuseRaisesAndSwitchingOffLowersTheTarget) {
  Render({});
  const double nominal = CentralMeanGray();
  EXPECT_GT(images_.gray.maxCoeff(), 20.0);
  EXPECT_LT(images_.gray.maxCoeff(), 250.0);  // headroom

  world::UniqueMjModel edited(mj_copyModel(nullptr, world_.model()));
  const int key = world_.FindLight("key", "light");
  for (int c = 0; c < 3; ++c) edited->light_diffuse[3 * key + c] *= 1.3f;
  Render({}, {}, edited.get());
  const double brighter = CentralMeanGray();
  EXPECT_GT(brighter, nominal * 1.1);

  edited->light_active[key] = 0;
  Render({}, {}, edited.get());
  EXPECT_LT(CentralMeanGray(), nominal * 0.6);

  Render({});
  EXPECT_DOUBLE_EQ(CentralMeanGray(), nominal);  // the shared model was never touched
}

TEST(RendererThreadsTest, SeveralRenderersOnSeveralThreadsAgree) {
  const world::World world(testing::ThesisWorldOptions());
  std::vector<std::vector<std::uint8_t>> results(3);
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&world, &results, t] {
      world::WorldState state(world);
      Renderer renderer(world.model());
      RenderedImages images(world.intrinsics().width, world.intrinsics().height);
      for (int repeat = 0; repeat < 3; ++repeat) {
        renderer.Render(world.model(), state.data(), world.camera_id(), Request(true, true, false),
                        images);
      }
      results[t] = images.rgb;
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]);
}

TEST_F(RendererTest, RgbAloneIsByteIdenticalToRgbBesideGray) {
  // RGB alone is copied from the 8-bit buffer; beside gray it goes through the double image.
  RenderedImages alone(images_.width, images_.height);
  for (const int camera :
       {world_.camera_id(), mj_name2id(world_.model(), mjOBJ_CAMERA, "outside")}) {
    ASSERT_GE(camera, 0);
    renderer_.Render(world_.model(), state_.data(), camera, Request(false, true, false), alone);
    renderer_.Render(world_.model(), state_.data(), camera, Request(true, true, false), images_);
    EXPECT_TRUE(alone.rgb == images_.rgb) << camera;
  }
}

TEST_F(RendererTest, PsfIsTheGaussianOfTheSharpImage) {
  RenderRequest sharp = Request(true, true, true);
  sharp.psf_sigma_px = 0.0;
  Render(sharp);
  const GrayImage sharp_gray = images_.gray;
  const DepthImage sharp_depth = images_.depth;
  const std::vector<std::uint8_t> sharp_rgb = images_.rgb;
  for (double sigma : {0.7, 1.5, 2.5}) {
    RenderRequest blurred = sharp;
    blurred.psf_sigma_px = sigma;
    Render(blurred);
    const int ksize = 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1;
    GrayImage expected(images_.height, images_.width);
    const cv::Mat source(images_.height, images_.width, CV_64F,
                         const_cast<double*>(sharp_gray.data()));
    cv::Mat target(images_.height, images_.width, CV_64F, expected.data());
    cv::GaussianBlur(source, target, cv::Size(ksize, ksize), sigma, sigma, cv::BORDER_REFLECT_101);
    EXPECT_LT((images_.gray - expected).cwiseAbs().maxCoeff(), 1e-9) << "sigma " << sigma;
    EXPECT_GT((images_.gray - sharp_gray).cwiseAbs().maxCoeff(), 5.0) << "sigma " << sigma;
    EXPECT_EQ((images_.depth - sharp_depth).cwiseAbs().maxCoeff(), 0.0) << "depth is never blurred";
    EXPECT_EQ(images_.rgb, sharp_rgb) << "the RGB image stays sharp";
    // Gray alone (the servo's request) takes the luma and the blur in one pass down the 8-bit rows:
    // the same bits as blurring the whole gray image.
    const GrayImage blurred_gray = images_.gray;
    RenderRequest gray_alone = blurred;
    gray_alone.rgb = false;
    gray_alone.depth = false;
    Render(gray_alone);
    EXPECT_EQ((images_.gray - blurred_gray).cwiseAbs().maxCoeff(), 0.0) << "sigma " << sigma;
  }
}

TEST_F(RendererTest, FrustumCullingLeavesEveryImageUnchanged) {
  RendererOptions options;
  options.cull_outside_frustum = false;
  options.cull_behind_covering_planes = false;
  Renderer unculled(world_.model(), options);
  RenderedImages reference(images_.width, images_.height);
  const std::vector<Eigen::Isometry3d> poses = DesiredAndStartPoses();
  int culled = 0;
  for (const Eigen::Isometry3d& pose : poses) {
    MoveCameraTo(pose);
    Render(Request(true, true, true));
    culled = std::max(culled, renderer_.culled_geoms());
    unculled.Render(world_.model(), state_.data(), world_.camera_id(), Request(true, true, true),
                    reference);
    EXPECT_EQ(unculled.culled_geoms(), 0);
    ExpectSameBits(images_, reference);
  }
  EXPECT_GT(culled, 5) << "the arm behind the wrist camera should be left out";
  // The outside camera sees the whole arm: nothing of it may be culled.
  const int outside = mj_name2id(world_.model(), mjOBJ_CAMERA, "outside");
  ASSERT_GE(outside, 0);
  renderer_.Render(world_.model(), state_.data(), outside, Request(false, true, false), images_);
  unculled.Render(world_.model(), state_.data(), outside, Request(false, true, false), reference);
  EXPECT_EQ(images_.rgb, reference.rgb);
  // With a shadow-casting light, geoms out of view may shade the target: culling stands down.
  world::UniqueMjModel edited(mj_copyModel(nullptr, world_.model()));
  edited->light_castshadow[world_.FindLight("key", "light")] = 1;
  Render(Request(true, false, false), {}, edited.get());
  EXPECT_EQ(renderer_.culled_geoms(), 0);
}

// The target covers the wrist camera's whole view at the desired and start poses: what lies wholly
// behind its plane (the floor, the table) is left out, and no image changes.
TEST_F(RendererTest, GeomsBehindAPlaneThatCoversTheViewAreLeftOut) {
  RendererOptions frustum_only;
  frustum_only.cull_behind_covering_planes = false;
  Renderer reference_renderer(world_.model(), frustum_only);
  RenderedImages reference(images_.width, images_.height);
  const std::vector<Eigen::Isometry3d> poses = DesiredAndStartPoses();
  for (const Eigen::Isometry3d& pose : poses) {
    MoveCameraTo(pose);
    Render(Request(true, true, true));
    reference_renderer.Render(world_.model(), state_.data(), world_.camera_id(),
                              Request(true, true, true), reference);
    ExpectSameBits(images_, reference);
    if (&pose == &poses[0]) {
      // The floor and the table behind the target, the occluder parked below the floor.
      EXPECT_EQ(renderer_.culled_geoms() - reference_renderer.culled_geoms(), 3);
    }
  }
  // Seen from behind (MuJoCo draws a plane's front only), the target hides nothing.
  world::UniqueMjModel flipped(mj_copyModel(nullptr, world_.model()));
  const int target = mj_name2id(flipped.get(), mjOBJ_GEOM, "target");
  ASSERT_GE(target, 0);
  MoveCameraTo(poses[0]);
  Render(Request(true, false, false));
  const int culled_in_front = renderer_.culled_geoms();
  // A half turn about its own x: the plane's front faces down, away from the camera.
  const mjtNum half_turn[4] = {0.0, 1.0, 0.0, 0.0};
  mjtNum* quat = flipped->geom_quat + 4 * target;
  mjtNum turned[4];
  mju_mulQuat(turned, quat, half_turn);
  std::copy(turned, turned + 4, quat);
  flipped->geom_sameframe[target] = 0;  // else mj_kinematics copies the body's frame
  mj_kinematics(flipped.get(), state_.data());
  ASSERT_LT(state_.data()->geom_xmat[9 * target + 8], -0.99);
  renderer_.Render(flipped.get(), state_.data(), world_.camera_id(), Request(true, false, false),
                   images_);
  reference_renderer.Render(flipped.get(), state_.data(), world_.camera_id(),
                            Request(true, false, false), reference);
  // Only what lies below the floor is left out then.
  EXPECT_EQ(renderer_.culled_geoms(), reference_renderer.culled_geoms() + 1);
  EXPECT_LT(renderer_.culled_geoms(), culled_in_front);
  mj_kinematics(world_.model(), state_.data());
}

// Hidden geoms leave the image as if they were not in the model: against MuJoCo's own geom groups
// (a copy of the model with the arm's geoms in group 3, which mjv_defaultOption does not draw),
// from the outside camera, which sees the arm, under the nominal lights and their shadows.
TEST_F(RendererTest, HiddenGeomsLeaveTheImageAsIfTheyWereNotInTheModel) {
  const int outside = mj_name2id(world_.model(), mjOBJ_CAMERA, "outside");
  ASSERT_GE(outside, 0);
  RenderRequest hiding = Request(true, true, true);
  hiding.hidden_geoms = world_.arm_geom_ids();
  ASSERT_FALSE(hiding.hidden_geoms.empty());
  world::UniqueMjModel grouped(mj_copyModel(nullptr, world_.model()));
  for (const int g : hiding.hidden_geoms) grouped->geom_group[g] = 3;
  Renderer reference_renderer(grouped.get());
  RenderedImages reference(images_.width, images_.height), shown(images_.width, images_.height);
  renderer_.Render(world_.model(), state_.data(), outside, hiding, images_);
  reference_renderer.Render(grouped.get(), state_.data(), outside, Request(true, true, true),
                            reference);
  ExpectSameBits(images_, reference);
  renderer_.Render(world_.model(), state_.data(), outside, Request(true, true, true), shown);
  EXPECT_GT(CompareRgb(shown.rgb, images_.rgb).differing, 1000) << "the arm is not in the view";
}

// Random views around the desired pose, some past the target's edges (where MuJoCo's whole grid
// cells end short of the plane's size), under the even light and under a spot (the fine grid, where
// nothing is left out): leaving out what the covering planes hide changes no pixel.
TEST_F(RendererTest, CullingBehindCoveringPlanesKeepsRandomViewsToTheBit) {
  RendererOptions frustum_only;
  frustum_only.cull_behind_covering_planes = false;
  Renderer reference_renderer(world_.model(), frustum_only);
  RenderedImages reference(images_.width, images_.height);
  world::UniqueMjModel spot_lit(mj_copyModel(nullptr, world_.model()));
  const int spot = world_.FindLight("spot", "light");
  for (int c = 0; c < 3; ++c) spot_lit->light_diffuse[3 * spot + c] = 0.5f;
  const Eigen::Isometry3d desired = DesiredAndStartPoses()[0];
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int views = 0, covered = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Isometry3d pose = desired;
    pose.translate(Eigen::Vector3d(0.15 * unit(random), 0.15 * unit(random), 0.3 * unit(random)));
    const Eigen::Vector3d axis(unit(random), unit(random), unit(random));
    pose.rotate(Eigen::AngleAxisd(0.6 * unit(random), axis.normalized()));
    if (!world::SolveCameraPose(world_, state_, pose, world_.home()).converged) continue;
    const mjModel* model = trial % 2 ? world_.model() : spot_lit.get();
    Render(Request(false, true, false), {}, model);
    reference_renderer.Render(model, state_.data(), world_.camera_id(), Request(false, true, false),
                              reference);
    ++views;
    covered += renderer_.culled_geoms() > reference_renderer.culled_geoms() + 1;
    ASSERT_EQ(images_.rgb, reference.rgb) << "trial " << trial;
  }
  EXPECT_GT(views, 200);
  EXPECT_GT(covered, views / 20) << "the target should cover some of these views";
  EXPECT_LT(covered, views) << "and not all of them";
}

TEST_F(RendererTest, FrontToBackOrderLeavesTheImagesUnchanged) {
  RendererOptions options;
  options.draw_front_to_back = false;
  Renderer model_order(world_.model(), options);
  RenderedImages reference(images_.width, images_.height);
  const std::vector<Eigen::Isometry3d> poses = DesiredAndStartPoses();
  const int outside = mj_name2id(world_.model(), mjOBJ_CAMERA, "outside");
  ASSERT_GE(outside, 0);
  for (const Eigen::Isometry3d& pose : poses) {
    MoveCameraTo(pose);
    Render(Request(true, true, true));
    model_order.Render(world_.model(), state_.data(), world_.camera_id(), Request(true, true, true),
                       reference);
    ExpectSameBits(images_, reference);
    // The outside view of the arm: only where two of its meshes touch at the same depth may the
    // order pick the other one's colour.
    renderer_.Render(world_.model(), state_.data(), outside, Request(false, true, false), images_);
    model_order.Render(world_.model(), state_.data(), outside, Request(false, true, false),
                       reference);
    int differing = 0;
    for (std::size_t i = 0; i < images_.rgb.size(); ++i)
      differing += images_.rgb[i] != reference.rgb[i];
    EXPECT_LE(differing, 12) << "pose " << (&pose - &poses[0]);
  }
}

TEST_F(RendererTest, DepthWithoutStencilKeepsTheImagesAndMirrorsGetTheStencilBack) {
  RendererOptions options;
  options.stencil_only_for_reflections = false;
  Renderer with_stencil(world_.model(), options);
  EXPECT_FALSE(renderer_.depth_has_stencil()) << "no material of the scene reflects";
  EXPECT_TRUE(with_stencil.depth_has_stencil());
  RenderedImages reference(images_.width, images_.height);
  const int outside = mj_name2id(world_.model(), mjOBJ_CAMERA, "outside");
  ASSERT_GE(outside, 0);
  for (const Eigen::Isometry3d& pose : DesiredAndStartPoses()) {
    MoveCameraTo(pose);
    for (int camera : {world_.camera_id(), outside}) {
      renderer_.Render(world_.model(), state_.data(), camera, Request(true, true, true), images_);
      with_stencil.Render(world_.model(), state_.data(), camera, Request(true, true, true),
                          reference);
      ExpectSameBits(images_, reference);
    }
  }
  // A mirror target, though the renderer was made for a model without one: MuJoCo draws the
  // reflected scene only where the stencil marks the target, so without the stencil given back
  // the reflected floor and arm would show all over the view.
  world::UniqueMjModel mirror(mj_copyModel(nullptr, world_.model()));
  const int target = mj_name2id(mirror.get(), mjOBJ_MATERIAL, "target");
  ASSERT_GE(target, 0);
  mirror->mat_reflectance[target] = 0.6f;
  Renderer made_for_the_mirror(mirror.get(), options);
  renderer_.Render(world_.model(), state_.data(), outside, Request(false, true, false), images_);
  const std::vector<std::uint8_t> without_mirror = images_.rgb;
  renderer_.Render(mirror.get(), state_.data(), outside, Request(false, true, false), images_);
  EXPECT_TRUE(renderer_.depth_has_stencil()) << "given back for the mirror";
  made_for_the_mirror.Render(mirror.get(), state_.data(), outside, Request(false, true, false),
                             reference);
  EXPECT_EQ(images_.rgb, reference.rgb);
  EXPECT_GT(CompareRgb(images_.rgb, without_mirror).differing, 20) << "the target reflects";
}

TEST_F(RendererTest, MultisampledDepthWithoutStencilResolvesAsWithIt) {
  // With MSAA, MuJoCo resolves colour and depth into a second framebuffer by a blit, which needs
  // the same depth format on both sides.
  world::UniqueMjModel multisampled(mj_copyModel(nullptr, world_.model()));
  multisampled->vis.quality.offsamples = 4;
  RendererOptions with_stencil_options;
  with_stencil_options.stencil_only_for_reflections = false;
  Renderer without_stencil(multisampled.get());
  Renderer with_stencil(multisampled.get(), with_stencil_options);
  EXPECT_FALSE(without_stencil.depth_has_stencil());
  RenderedImages reference(images_.width, images_.height);
  for (const Eigen::Isometry3d& pose : DesiredAndStartPoses()) {
    MoveCameraTo(pose);
    without_stencil.Render(multisampled.get(), state_.data(), world_.camera_id(),
                           Request(true, true, true), images_);
    with_stencil.Render(multisampled.get(), state_.data(), world_.camera_id(),
                        Request(true, true, true), reference);
    ExpectSameBits(images_, reference);
    // The resolved depth is the target's: about Z* from the desired pose, and finite everywhere.
    EXPECT_TRUE(images_.depth.allFinite());
    EXPECT_GT(images_.depth.minCoeff(), 0.3);
  }
}

TEST_F(RendererTest, CoarsePlaneGridKeepsImagesToTheGrayLevel) {
  RendererOptions options;
  options.min_plane_grid_m = 0.0;  // the scene's own 1-mm grid on the target, in every frame
  options.uniform_light_plane_grid_m = 0.0;
  Renderer fine(world_.model(), options);
  RenderedImages reference(images_.width, images_.height);
  // The spot, off-centre, puts a lighting gradient on the target: the case tessellation could
  // change.
  world::UniqueMjModel spot_lit(mj_copyModel(nullptr, world_.model()));
  const int spot = world_.FindLight("spot", "light");
  for (int c = 0; c < 3; ++c) spot_lit->light_diffuse[3 * spot + c] = 0.5f;
  spot_lit->light_pos[3 * spot] += 0.1;
  const std::vector<Eigen::Isometry3d> poses = DesiredAndStartPoses();
  for (const mjModel* model : {world_.model(), static_cast<const mjModel*>(spot_lit.get())}) {
    for (const Eigen::Isometry3d& pose : poses) {
      MoveCameraTo(pose);
      Render(Request(true, true, true), {}, model);
      fine.Render(model, state_.data(), world_.camera_id(), Request(true, true, true), reference);
      const auto [worst, differing] = CompareRgb(images_.rgb, reference.rgb);
      // Tilted views differ only by rasterisation rounding along the triangles' edges.
      EXPECT_LE(worst, 1);
      EXPECT_LT(differing, static_cast<int>(images_.rgb.size() / 1000));
      EXPECT_LT((images_.depth - reference.depth).cwiseAbs().maxCoeff(), 1e-4);
      // Under the nominal light the default renderer's frames are on the uniform-light grid.
      EXPECT_EQ(renderer_.last_frame_on_uniform_light_grid(), model == world_.model());
      if (&pose == &poses[0]) {
        EXPECT_EQ(images_.rgb, reference.rgb) << "fronto-parallel view";
      }
    }
  }
  // The spot does light the target (so the comparison above means something).
  MoveCameraTo(poses[0]);
  Render(Request(true, false, false));
  const double unlit = CentralMeanGray();
  Render(Request(true, false, false), {}, spot_lit.get());
  EXPECT_GT(CentralMeanGray(), unlit + 10.0);
}

// Under even light a large plane is drawn on few cells (the floor: 16 × 16 of 0.5 m instead of
// 80 × 80): the wrist camera's images are checked above; the outside view, which sees the whole
// floor, keeps its image but at the floor's far edge.
TEST_F(RendererTest, LargePlanesOnFewCellsKeepTheOutsideView) {
  RendererOptions options;
  options.uniform_light_max_plane_cells = 0;
  Renderer many_cells(world_.model(), options);
  RenderedImages reference(images_.width, images_.height);
  const int outside = mj_name2id(world_.model(), mjOBJ_CAMERA, "outside");
  ASSERT_GE(outside, 0);
  renderer_.Render(world_.model(), state_.data(), outside, Request(false, true, true), images_);
  many_cells.Render(world_.model(), state_.data(), outside, Request(false, true, true), reference);
  EXPECT_TRUE(renderer_.last_frame_on_uniform_light_grid());
  const auto [worst, differing] = CompareRgb(images_.rgb, reference.rgb);
  // The floor's far edge, where the big triangles' edges fall a pixel apart, may move by a pixel
  // or two (floor or background there); every other pixel is the same.
  EXPECT_LE(differing, 6) << "of " << images_.rgb.size() << " channel values, by up to " << worst;
  int depth_differing = 0;
  for (int i = 0; i < images_.depth.size(); ++i) {
    depth_differing += std::abs(images_.depth.data()[i] - reference.depth.data()[i]) > 1e-3;
  }
  EXPECT_LE(depth_differing, 2);
}

TEST_F(RendererTest, OnlyEvenLightTakesTheUniformLightGrid) {
  Render(Request(true, false, false));
  EXPECT_TRUE(renderer_.last_frame_on_uniform_light_grid()) << "two directional lights, spot dark";
  const int key = world_.FindLight("key", "light"), spot = world_.FindLight("spot", "light");
  world::UniqueMjModel specular(mj_copyModel(nullptr, world_.model()));
  specular->light_specular[3 * key] = 0.3f;
  Render(Request(true, false, false), {}, specular.get());
  EXPECT_FALSE(renderer_.last_frame_on_uniform_light_grid()) << "specular light depends on view";
  world::UniqueMjModel spot_ambient(mj_copyModel(nullptr, world_.model()));
  spot_ambient->light_ambient[3 * spot + 1] = 0.1f;
  Render(Request(true, false, false), {}, spot_ambient.get());
  EXPECT_FALSE(renderer_.last_frame_on_uniform_light_grid())
      << "the spot's cone limits ambient too";
  spot_ambient->light_active[spot] = 0;
  Render(Request(true, false, false), {}, spot_ambient.get());
  EXPECT_TRUE(renderer_.last_frame_on_uniform_light_grid()) << "an inactive spot does not shine";
}

TEST_F(RendererTest, UniformLightGridOnlyWhereItCoarsensAPlane) {
  // At the fine grid's spacing and without a cell bound no plane changes: no second context, every
  // frame on the fine grid.
  RendererOptions same;
  same.uniform_light_plane_grid_m = same.min_plane_grid_m;
  same.uniform_light_max_plane_cells = 0;
  Renderer renderer(world_.model(), same);
  renderer.Render(world_.model(), state_.data(), world_.camera_id(), Request(true, false, false),
                  images_);
  EXPECT_FALSE(renderer.last_frame_on_uniform_light_grid());
  // The cell bound alone coarsens the floor (8 m on a 10-cm grid).
  RendererOptions bounded = same;
  bounded.uniform_light_max_plane_cells = 4;
  Renderer floor_coarsened(world_.model(), bounded);
  floor_coarsened.Render(world_.model(), state_.data(), world_.camera_id(),
                         Request(true, false, false), images_);
  EXPECT_TRUE(floor_coarsened.last_frame_on_uniform_light_grid());
  world::UniqueMjModel coarse_planes(mj_copyModel(nullptr, world_.model()));
  for (int g = 0; g < coarse_planes->ngeom; ++g) {
    if (coarse_planes->geom_type[g] == mjGEOM_PLANE) coarse_planes->geom_size[3 * g + 2] = 2.0;
  }
  Renderer coarse_scene(coarse_planes.get());
  coarse_scene.Render(coarse_planes.get(), state_.data(), world_.camera_id(),
                      Request(true, false, false), images_);
  EXPECT_FALSE(coarse_scene.last_frame_on_uniform_light_grid()) << "planes already coarser";
  RendererOptions finer;
  finer.uniform_light_plane_grid_m = 0.5 * finer.min_plane_grid_m;
  EXPECT_THROW(Renderer(world_.model(), finer), pvsim::InternalError);
}

TEST_F(RendererTest, SupersamplingKeepsTheCameraModel) {
  for (int k : {2, 3}) {
    RendererOptions options;
    options.supersampling = k;
    Renderer supersampled(world_.model(), options);
    ExpectMarkersWherePredicted(world_, state_, supersampled, images_, kSomeMarkerPixels);
    RenderRequest sharp = Request(true, false, true);
    sharp.psf_sigma_px = 0.0;
    supersampled.Render(world_.model(), state_.data(), world_.camera_id(), sharp, images_);
    EXPECT_LT((images_.depth.array() - testing::kThesisDepth).abs().maxCoeff(), 1e-3) << "k " << k;
    const GrayImage integrated = images_.gray;
    Render(sharp);
    // Averaging the k×k samples leaves the mean gray level and removes sharp detail.
    EXPECT_NEAR(integrated.mean(), images_.gray.mean(), 0.5) << "k " << k;
    EXPECT_GT((integrated - images_.gray).cwiseAbs().maxCoeff(), 2.0) << "k " << k;
  }
}

TEST_F(RendererTest, FloatColourIsTheUnquantisedImage) {
  Render(Request(true, false, false));
  const GrayImage quantised = images_.gray;
  RendererOptions options;
  options.float_colour = true;
  Renderer precise(world_.model(), options);
  precise.Render(world_.model(), state_.data(), world_.camera_id(), Request(true, false, false),
                 images_);
  const Eigen::ArrayXXd difference = (images_.gray - quantised).array().abs();
  // Each 8-bit channel is the float value rounded, so gray differs by at most half a level.
  EXPECT_LE(difference.maxCoeff(), 0.5 + 1e-6);
  EXPECT_GT((difference > 0.05).cast<double>().mean(), 0.2)
      << "the float image should be off the 8-bit grid";
  ExpectMarkersWherePredicted(world_, state_, precise, images_, kSomeMarkerPixels);
}

TEST(MetricDepthTest, InvertsThePerspectiveDepthMapping) {
  const double n = 0.02, f = 10.0;
  for (double z : {0.05, 0.8, 1.1, 5.0}) {
    const double buffer = (f / (f - n)) * (1.0 - n / z);  // glDepthRange(0, 1)
    EXPECT_NEAR(MetricDepth(buffer, n, f), z, 1e-12 * z);
  }
}

}  // namespace
}  // namespace pvsim::render
