// Composing the four video panels and the overlay of each frame, and handing them to the encoder
// thread.
#include "outputs/video_writer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include "core/errors.h"

namespace pvsim::outputs {
namespace {

int RoundToEven(double value) { return 2 * static_cast<int>(std::lround(value / 2.0)); }

const cv::Scalar kTextColour(235, 235, 235);  // BGR
const cv::Scalar kCaptionBackground(40, 40, 40);
const cv::Scalar kStripBackground(20, 20, 20);
const cv::Scalar kSuccessColour(90, 220, 90);
const cv::Scalar kFailureColour(80, 80, 240);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr std::size_t kGeomStateValues = 12;   // position, orientation × bounding radius
constexpr std::size_t kLightStateValues = 23;  // position, direction, 5 scalars, 4 RGB triples

// Header over an Eigen row-major double image; OpenCV only reads it here.
cv::Mat MatOf(const GrayImage& image) {
  return cv::Mat(static_cast<int>(image.rows()), static_cast<int>(image.cols()), CV_64F,
                 const_cast<double*>(image.data()));
}

// Captions above each row of panels: the same in every frame, so drawn once into each slot.
void DrawCaptions(const VideoLayout& l, cv::Mat& frame) {
  const double caption_scale = l.caption_height / 40.0;
  const int caption_baseline = l.caption_height * 3 / 4;
  const char* captions[] = {"wrist camera I", "desired I*", "error (I - I* + 255)/2",
                            "outside view"};
  for (int index = 0; index < 4; ++index) {
    const cv::Point origin = l.PanelOrigin(index) - cv::Point(0, l.caption_height);
    frame(cv::Rect(origin, cv::Size(l.panel_width, l.caption_height))).setTo(kCaptionBackground);
    cv::putText(frame, captions[index], origin + cv::Point(l.caption_height / 3, caption_baseline),
                kFont, caption_scale, kTextColour, 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Point VideoLayout::PanelOrigin(int index) const {
  const int column = index % 2;
  const int row = index / 2;
  return {column * panel_width, row * (caption_height + panel_height) + caption_height};
}

VideoLayout MakeVideoLayout(const spec::VideoSpec& video, int camera_width, int camera_height) {
  PVSIM_THROW_UNLESS(camera_width > 0 && camera_height > 0, camera_width, camera_height);
  PVSIM_THROW_UNLESS(video.width >= 4 && video.width % 2 == 0, video.width);
  VideoLayout layout;
  layout.frame_width = video.width;
  layout.panel_width = video.width / 2;
  // H.264 in yuv420p needs even sizes; the panels keep the camera's aspect ratio to within a pixel.
  layout.panel_height = std::max(
      2, RoundToEven(static_cast<double>(layout.panel_width) * camera_height / camera_width));
  layout.caption_height = std::max(14, RoundToEven(layout.panel_height * 0.075));
  layout.strip_height = std::max(32, RoundToEven(layout.panel_height * 0.2));
  layout.frame_height = 2 * (layout.caption_height + layout.panel_height) + layout.strip_height;
  return layout;
}

void CheckVideoFrameFits(const spec::EpisodeSpec& spec) {
  const int width = spec.camera.width;
  const int height = spec.camera.height;
  const VideoLayout layout = MakeVideoLayout(spec.video, width, height);
  if (layout.frame_height <= kMaxVideoFrameHeight) return;
  spec::VideoSpec widest = spec.video;
  constexpr int kNarrowestVideo = 64;  // video.width's minimum
  while (widest.width > kNarrowestVideo &&
         MakeVideoLayout(widest, width, height).frame_height > kMaxVideoFrameHeight) {
    widest.width -= 2;
  }
  const bool fits = MakeVideoLayout(widest, width, height).frame_height <= kMaxVideoFrameHeight;
  throw InputError(
      spec.source.FileOf("video.width"), "video.width",
      std::to_string(spec.video.width) + " makes a " + std::to_string(layout.frame_width) + "×" +
          std::to_string(layout.frame_height) + " px video frame for the " +
          std::to_string(width) + "×" + std::to_string(height) +
          " px camera image, taller than " + std::to_string(kMaxVideoFrameHeight) + " px (" +
          (fits ? "at most video.width=" + std::to_string(widest.width) + " for this image"
                : "no video.width fits an image this tall") +
          ")");
}

VideoWriter::VideoWriter(const std::string& path, const spec::VideoSpec& video,
                         const world::World& world, render::Renderer& renderer,
                         const episode::Scenario& scenario)
    : video_(video),
      world_(world),
      renderer_(renderer),
      start_q_(scenario.start.q),
      start_state_(world),
      layout_(MakeVideoLayout(video, world.intrinsics().width, world.intrinsics().height)),
      path_(path) {
  PVSIM_THROW_UNLESS(video_.fps > 0 && video_.every > 0, video_.fps, video_.every);
  const mjModel* model = world_.model();
  outside_camera_id_ = mj_name2id(model, mjOBJ_CAMERA, kOutsideCameraName);
  if (outside_camera_id_ < 0) {
    throw InputError(world_.options().scene_path, "camera " + std::string(kOutsideCameraName),
                     "the scene has no camera named 'outside' for the video's outside view");
  }
  // The renderer's off-screen buffer is the model's (see MakeWorldOptions' min_offscreen_*).
  PVSIM_THROW_UNLESS(model->vis.global.offwidth >= layout_.panel_width &&
                         model->vis.global.offheight >= layout_.panel_height,
                     "off-screen buffer too small for the video's outside panel",
                     model->vis.global.offwidth, model->vis.global.offheight, layout_.panel_width,
                     layout_.panel_height);
  start_state_.SetJointPositions(world_, start_q_);

  outside_request_.gray = false;
  outside_request_.rgb = true;
  outside_request_.depth = false;
  outside_ = render::RenderedImages(layout_.panel_width, layout_.panel_height);
  render::Marker desired_centre;
  desired_centre.position = scenario.w_T_desired.translation();
  desired_centre.radius = 0.02;
  desired_centre.rgba = Eigen::Vector4f(0.1f, 0.9f, 0.2f, 1.0f);
  markers_.push_back(desired_centre);

  const int camera_width = world_.intrinsics().width;
  const int camera_height = world_.intrinsics().height;
  slots_.resize(kVideoQueueLength);
  for (FrameSlot& slot : slots_) {
    slot.frame = cv::Mat(layout_.frame_height, layout_.frame_width, CV_8UC3, kStripBackground);
    DrawCaptions(layout_, slot.frame);
    slot.current = cv::Mat(camera_height, camera_width, CV_64F);
    slot.outside = cv::Mat(layout_.panel_height, layout_.panel_width, CV_8UC3);
  }
  const std::size_t state_size =
      kGeomStateValues * model->ngeom + kLightStateValues * model->nlight;
  outside_state_.resize(state_size);
  rendered_state_.resize(state_size);
  gray_ = cv::Mat(camera_height, camera_width, CV_8U);
  gray_panel_ = cv::Mat(layout_.panel_height, layout_.panel_width, CV_8U);
  error_ = cv::Mat(camera_height, camera_width, CV_64F);
  desired_ = cv::Mat(camera_height, camera_width, CV_64F);

  mp4_ = std::make_unique<Mp4Encoder>(path_, layout_.frame_width, layout_.frame_height, video_.fps);
  codec_ = mp4_->codec();
  composer_ = std::thread([this] { ComposeFrames(); });
  encoder_ = std::thread([this] { EncodeFrames(); });
}

VideoWriter::~VideoWriter() {
  StopThreads();
  if (closed_ || !video_error_.empty()) return;
  try {
    mp4_->Finish();  // as Close(), for a writer not closed; a destructor cannot report failures
  } catch (const std::exception&) {
    return;
  }
}

void VideoWriter::ComposeFrames() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [this] { return composed_ < filled_ || stopping_; });
    if (composed_ == filled_) break;  // stopping, and every frame is composed
    FrameSlot& slot = slots_[composed_ % kVideoQueueLength];
    const bool failed = !video_error_.empty();
    lock.unlock();
    std::string error;
    if (!failed) {
      try {
        ComposeFrame(slot);
      } catch (const std::exception& e) {
        error = "video " + path_ + ": composing a frame failed: " + e.what();
      }
    }
    lock.lock();
    if (!error.empty() && video_error_.empty()) video_error_ = error;  // later ones are drained
    ++composed_;
    changed_.notify_all();
  }
}

void VideoWriter::EncodeFrames() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock,
                  [this] { return encoded_ < composed_ || (stopping_ && composed_ == filled_); });
    if (encoded_ == composed_) return;  // stopping, and every frame is written
    const cv::Mat& frame = slots_[encoded_ % kVideoQueueLength].frame;
    const bool failed = !video_error_.empty();
    lock.unlock();
    std::string error;
    if (!failed) {
      try {
        mp4_->Write(frame);
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    lock.lock();
    if (!error.empty() && video_error_.empty()) video_error_ = error;
    ++encoded_;
    changed_.notify_all();
  }
}

void VideoWriter::StopThreads() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (composer_.joinable()) composer_.join();
  if (encoder_.joinable()) encoder_.join();
}

void VideoWriter::SampleOutsideState(const mjModel* model, const mjData* data) {
  double* out = outside_state_.data();
  for (int g = 0; g < model->ngeom; ++g) {
    const mjtNum* size = model->geom_size + 3 * g;
    const double radius =
        model->geom_type[g] == mjGEOM_PLANE ? std::hypot(size[0], size[1]) : model->geom_rbound[g];
    for (int i = 0; i < 3; ++i) *out++ = data->geom_xpos[3 * g + i];
    for (int i = 0; i < 9; ++i) *out++ = data->geom_xmat[9 * g + i] * radius;
  }
  for (int l = 0; l < model->nlight; ++l) {
    for (int i = 0; i < 3; ++i) *out++ = data->light_xpos[3 * l + i];
    for (int i = 0; i < 3; ++i) *out++ = data->light_xdir[3 * l + i];
    *out++ = model->light_active[l];
    *out++ = model->light_castshadow[l];
    *out++ = model->light_directional[l];
    *out++ = model->light_cutoff[l];
    *out++ = model->light_exponent[l];
    for (const float* property : {model->light_attenuation, model->light_ambient,
                                  model->light_diffuse, model->light_specular}) {
      for (int i = 0; i < 3; ++i) *out++ = property[3 * l + i];
    }
  }
  PVSIM_THROW_UNLESS(out == outside_state_.data() + outside_state_.size(), outside_state_.size());
}

void VideoWriter::RenderOutside(const mjModel* model, mjData* data, int iteration) {
  PVSIM_THROW_UNLESS(
      model->ngeom == world_.model()->ngeom && model->nlight == world_.model()->nlight,
      model->ngeom, model->nlight);
  SampleOutsideState(model, data);
  bool moved = outside_renders_ == 0;
  for (std::size_t i = 0; i < outside_state_.size() && !moved; ++i) {
    moved = std::abs(outside_state_[i] - rendered_state_[i]) > kOutsideStillTolerance;
  }
  if (moved) {
    renderer_.Render(model, data, outside_camera_id_, outside_request_, outside_, markers_);
    rendered_state_.swap(outside_state_);
    ++outside_renders_;
  }
  outside_iteration_ = iteration;
}

void VideoWriter::OnIteration(const episode::IterationView& view) {
  PVSIM_THROW_UNLESS(!closed_, "VideoWriter::OnIteration after Close");
  PVSIM_THROW_UNLESS(view.record && view.current && view.desired && view.model && view.data,
                     "an incomplete view");
  const episode::IterationRecord& record = *view.record;
  const int iteration = record.servo.iteration;
  if (iteration == 0) {
    // Frame 0 shows the start state: Run() has already advanced `view.data` past it (unless it
    // stopped).
    if (record.final) {
      RenderOutside(view.model, view.data, 0);
    } else {
      mjData* start = start_state_.data();
      const mjModel* model = view.model;
      std::copy(view.data->mocap_pos, view.data->mocap_pos + 3 * model->nmocap, start->mocap_pos);
      std::copy(view.data->mocap_quat, view.data->mocap_quat + 4 * model->nmocap,
                start->mocap_quat);
      mj_kinematics(model, start);
      mj_camlight(model, start);
      RenderOutside(model, start, 0);
    }
    if (frames_written_ == 0) MatOf(*view.desired).copyTo(desired_);
  }
  const bool due = record.final || iteration % video_.every == 0;
  if (due) {
    // Normally taken one call early; the fallback only runs when the last iteration is not a due
    // one.
    if (outside_iteration_ != iteration) RenderOutside(view.model, view.data, iteration);
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return filled_ - encoded_ < kVideoQueueLength; });
    FrameSlot& slot = slots_[filled_ % kVideoQueueLength];
    lock.unlock();
    MatOf(view.current->gray).copyTo(slot.current);
    const cv::Mat outside_rgb(outside_.height, outside_.width, CV_8UC3, outside_.rgb.data());
    outside_rgb.copyTo(slot.outside);
    slot.record = record;
    lock.lock();
    ++filled_;
    lock.unlock();
    changed_.notify_all();
    ++frames_written_;
  }
  // `view.data` is now the state the next iteration renders: take its outside view if that frame is
  // due.
  if (!record.final && (iteration + 1) % video_.every == 0) {
    RenderOutside(view.model, view.data, iteration + 1);
  }
}

void VideoWriter::ComposeFrame(FrameSlot& slot) {
  const VideoLayout& l = layout_;
  cv::Mat& frame = slot.frame;
  const cv::Mat& current = slot.current;
  const cv::Mat& desired = desired_;
  PVSIM_THROW_UNLESS(current.size() == gray_.size() && desired.size() == gray_.size(), current.cols,
                     current.rows, gray_.cols, gray_.rows);
  cv::addWeighted(current, 0.5, desired, -0.5, 127.5, error_);  // (I − I* + 255)/2

  // Nearest-neighbour up-scaling keeps the camera's pixels visible as they are; area averaging
  // down-scales.
  const bool same_size = gray_.cols == l.panel_width && gray_.rows == l.panel_height;
  const int interpolation = l.panel_width >= gray_.cols ? cv::INTER_NEAREST : cv::INTER_AREA;
  const cv::Mat* sources[] = {&current, &desired, &error_};
  for (int index = 0; index < 3; ++index) {
    sources[index]->convertTo(gray_, CV_8U);  // rounds and saturates to [0, 255]
    if (!same_size) cv::resize(gray_, gray_panel_, gray_panel_.size(), 0.0, 0.0, interpolation);
    cv::Mat panel = frame(cv::Rect(l.PanelOrigin(index), cv::Size(l.panel_width, l.panel_height)));
    cv::cvtColor(same_size ? gray_ : gray_panel_, panel, cv::COLOR_GRAY2BGR);
  }
  cv::Mat outside_panel =
      frame(cv::Rect(l.PanelOrigin(3), cv::Size(l.panel_width, l.panel_height)));
  cv::cvtColor(slot.outside, outside_panel, cv::COLOR_RGB2BGR);

  // The overlay strip: iteration, time, ‖e‖ on line 1, pose error on line 2, the outcome at the
  // end.
  const int strip_top = l.frame_height - l.strip_height;
  frame(cv::Rect(0, strip_top, l.frame_width, l.strip_height)).setTo(kStripBackground);
  const double text_scale = l.strip_height / 96.0;
  const int thickness = std::max(1, static_cast<int>(std::lround(text_scale * 1.6)));
  const int margin = l.strip_height / 4;
  char line[256];
  const episode::IterationRecord& record = slot.record;
  std::snprintf(line, sizeof line, "iteration %d   t = %.2f s   |e| = %.4g", record.servo.iteration,
                record.time_s, record.servo.error_norm);
  cv::putText(frame, line, cv::Point(margin, strip_top + l.strip_height * 2 / 5), kFont, text_scale,
              kTextColour, thickness, cv::LINE_AA);
  const episode::PoseErrorReport& pose = record.pose_error;
  std::snprintf(line, sizeof line, "pose error %.3f mm  %.3f deg   t = [%.2f, %.2f, %.2f] mm",
                pose.translation_norm_mm, pose.rotation_norm_deg, pose.translation_mm.x(),
                pose.translation_mm.y(), pose.translation_mm.z());
  cv::putText(frame, line, cv::Point(margin, strip_top + l.strip_height * 17 / 20), kFont,
              text_scale, kTextColour, thickness, cv::LINE_AA);
  if (record.final) {
    std::snprintf(line, sizeof line, "outcome: %s", ToString(record.outcome));
    int baseline = 0;
    const cv::Size text = cv::getTextSize(line, kFont, text_scale, thickness + 1, &baseline);
    const cv::Scalar colour =
        record.outcome == episode::Outcome::kConverged ? kSuccessColour : kFailureColour;
    cv::putText(frame, line,
                cv::Point(l.frame_width - margin - text.width, strip_top + l.strip_height * 2 / 5),
                kFont, text_scale, colour, thickness + 1, cv::LINE_AA);
  }
}

void VideoWriter::Close() {
  if (closed_) return;
  StopThreads();
  closed_ = true;
  if (!video_error_.empty()) throw InternalError(video_error_);
  PVSIM_THROW_UNLESS(frames_written_ > 0, "no video frame was written", path_);
  mp4_->Finish();
}

}  // namespace pvsim::outputs
