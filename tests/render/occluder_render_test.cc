// The moving occluder against geometry: the share of the rendered image it covers, measured from
// the depth with and without it, equals the share of the image its projected box covers (corners
// projected through the pinhole, their convex hull clipped to the image), at the desired and start
// poses, partly and fully in; and placing it allocates nothing.
#include "world/occluder.h"

#include "support/allocation_guard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "core/errors.h"
#include "render/renderer.h"
#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::world {
namespace {

using Point = Eigen::Vector2d;

double Cross(const Point& o, const Point& a, const Point& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Andrew's monotone chain: the convex hull, counter-clockwise in (u, v).
std::vector<Point> ConvexHull(std::vector<Point> points) {
  std::sort(points.begin(), points.end(), [](const Point& a, const Point& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Point> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// Sutherland–Hodgman: the part of `polygon` where a·p <= b.
std::vector<Point> Clip(const std::vector<Point>& polygon, const Point& a, double b) {
  std::vector<Point> kept;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Point& p = polygon[i];
    const Point& q = polygon[(i + 1) % polygon.size()];
    const double fp = a.dot(p) - b;
    const double fq = a.dot(q) - b;
    if (fp <= 0) kept.push_back(p);
    if ((fp < 0) != (fq < 0) && fp != fq) kept.push_back(p + (q - p) * (fp / (fp - fq)));
  }
  return kept;
}

double Area(const std::vector<Point>& polygon) {
  double twice = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Point& p = polygon[i];
    const Point& q = polygon[(i + 1) % polygon.size()];
    twice += p.x() * q.y() - q.x() * p.y();
  }
  return std::abs(twice) / 2.0;
}

// The share of the W×H image (pixel centres at integers, so it spans [−0.5, W − 0.5]) that the
// box's projection covers, seen by a pinhole camera at w_T_cam.
double PredictedShare(const OccluderBox& box, const Eigen::Isometry3d& w_T_cam,
                      const Intrinsics& k) {
  std::vector<Point> corners;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    const Eigen::Vector3d p =
        w_T_cam.inverse() * (box.w_T_box * Eigen::Vector3d(sign.cwiseProduct(box.half_size)));
    EXPECT_GT(p.z(), 0.0);
    corners.emplace_back(k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy);
  }
  std::vector<Point> visible = ConvexHull(corners);
  visible = Clip(visible, Point(-1, 0), 0.5);
  visible = Clip(visible, Point(1, 0), k.width - 0.5);
  visible = Clip(visible, Point(0, -1), 0.5);
  visible = Clip(visible, Point(0, 1), k.height - 0.5);
  return visible.size() < 3 ? 0.0 : Area(visible) / (k.width * k.height);
}

class OccluderRenderTest : public ::testing::Test {
 protected:
  OccluderRenderTest()
      : world_(testing::ThesisWorldOptions()),
        state_(world_),
        renderer_(world_.model()),
        plain_(world_.intrinsics().width, world_.intrinsics().height),
        occluded_(plain_.width, plain_.height) {
    request_.depth = true;
    request_.hidden_geoms = world_.arm_geom_ids();  // a free-flying camera's view
  }

  // The share of pixels whose depth the occluder changed, at camera pose w_T_cam.
  double MeasuredShare(const Eigen::Isometry3d& w_T_cam, const OccluderBox& box) {
    const IkResult ik = SolveCameraPose(world_, state_, w_T_cam, world_.home());
    EXPECT_TRUE(ik.converged) << ik.problem;
    request_.boxes.clear();
    renderer_.Render(world_.model(), state_.data(), world_.camera_id(), request_, plain_);
    request_.boxes.push_back({box.w_T_box, box.half_size, Eigen::Vector4f(0.3f, 0.3f, 0.3f, 1)});
    renderer_.Render(world_.model(), state_.data(), world_.camera_id(), request_, occluded_);
    const auto changed = ((plain_.depth - occluded_.depth).array() > 0.01).count();
    return static_cast<double>(changed) / static_cast<double>(plain_.depth.size());
  }

  World world_;
  WorldState state_;
  render::Renderer renderer_;
  render::RenderRequest request_;
  render::RenderedImages plain_, occluded_;
};

TEST_F(OccluderRenderTest, CoversTheShareItsProjectedBoxPredicts) {
  OccluderOptions options;
  options.share = 0.3;
  options.height_m = 0.3;
  options.enter_s = 1.0;
  options.slide_s = 1.0;
  const Eigen::Isometry3d w_T_o = state_.TargetPose(world_);
  const MovingOccluder occluder(options, world_.intrinsics(), testing::kThesisDepth, w_T_o, "t");
  std::vector<Eigen::Isometry3d> poses = {DesiredCameraPose(w_T_o, testing::kThesisDepth)};
  for (const testing::NamedCase& named : testing::ThesisCases()) {
    if (named.name != "thesis-2") {
      poses.push_back(StartCameraPose(w_T_o, testing::kThesisDepth, named.offset));
    }
  }
  OccluderBox box;
  EXPECT_FALSE(occluder.At(0.99, &box));  // not yet entered
  for (const double time : {1.9, 2.0, 5.0}) {
    ASSERT_TRUE(occluder.At(time, &box));
    for (std::size_t p = 0; p < poses.size(); ++p) {
      const double measured = MeasuredShare(poses[p], box);
      const double predicted = PredictedShare(box, state_.CameraPose(world_), world_.intrinsics());
      // Rasterisation decides the pixels the edges cross: at most a pixel's width along each.
      EXPECT_NEAR(measured, predicted, 0.003) << "pose " << p << ", t = " << time;
      if (p == 0 && time >= 2.0) {
        EXPECT_NEAR(measured, options.share, 1e-3) << "once in, at the desired pose";
      }
      if (p == 0 && time < 2.0) {
        EXPECT_GT(measured, 0.1) << "partly in";
        EXPECT_LT(measured, 0.25) << "still sliding in";
      }
    }
  }
}

TEST_F(OccluderRenderTest, SlidesOutAgainAndLeavesTheScene) {
  OccluderOptions options;
  options.share = 0.4;
  options.enter_s = 0.5;
  options.slide_s = 0.5;
  options.leave_s = 2.0;
  const MovingOccluder occluder(options, world_.intrinsics(), testing::kThesisDepth,
                                state_.TargetPose(world_), "t");
  EXPECT_DOUBLE_EQ(occluder.EdgeX(0.5), occluder.edge_out());
  EXPECT_DOUBLE_EQ(occluder.EdgeX(1.0), occluder.edge_in());
  EXPECT_DOUBLE_EQ(occluder.EdgeX(2.0), occluder.edge_in());
  EXPECT_DOUBLE_EQ(occluder.EdgeX(2.25), 0.5 * (occluder.edge_in() + occluder.edge_out()));
  OccluderBox box;
  EXPECT_TRUE(occluder.At(2.49, &box));
  EXPECT_FALSE(occluder.At(2.5, &box));
  // Away, it is outside the desired view.
  ASSERT_TRUE(occluder.At(0.5, &box));
  const Eigen::Isometry3d desired = DesiredCameraPose(state_.TargetPose(world_), testing::kThesisDepth);
  EXPECT_EQ(MeasuredShare(desired, box), 0.0);
}

// The episode's per-frame part: where the occluder is, into a request whose room was reserved.
TEST(OccluderAllocationTest, PlacingTheOccluderAllocatesNothing) {
  OccluderOptions options;
  options.share = 0.3;
  options.leave_s = 3.0;
  const MovingOccluder occluder(options, Intrinsics::FromFovy(320, 240, 0.27), 0.8,
                                Eigen::Isometry3d::Identity(), "t");
  render::RenderRequest request;
  request.boxes.reserve(1);
  ASSERT_TRUE(pvsim::testing::AllocationGuard::counter_installed());
  pvsim::testing::AllocationGuard guard;
  for (int k = 0; k < 125; ++k) {
    request.boxes.clear();
    OccluderBox box;
    if (occluder.At(0.04 * k, &box)) request.boxes.push_back({box.w_T_box, box.half_size});
  }
  EXPECT_EQ(guard.allocations(), 0);
}

TEST(OccluderOptionsTest, RejectsAHeightAtTheCameraAndALeaveBeforeItIsIn) {
  Intrinsics k = Intrinsics::FromFovy(320, 240, 0.27);
  OccluderOptions options;
  options.share = 0.3;
  options.height_m = 0.78;
  EXPECT_THROW(MovingOccluder(options, k, 0.8, Eigen::Isometry3d::Identity(), "s.yaml"),
               InputError);
  options.height_m = 0.3;
  options.leave_s = 1.5;  // enter 1 + slide 1 = 2
  try {
    MovingOccluder(options, k, 0.8, Eigen::Isometry3d::Identity(), "s.yaml");
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.field(), "occluder.leave_s");
  }
  options.share = 0.0;  // off: nothing is checked
  EXPECT_NO_THROW(MovingOccluder(options, k, 0.8, Eigen::Isometry3d::Identity(), "s.yaml"));
}

}  // namespace
}  // namespace pvsim::world
