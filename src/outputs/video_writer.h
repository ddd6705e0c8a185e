// The episode video (docs/usage.md): wrist, desired, error and outside panels with an overlay,
// encoded on a thread of its own.
#pragma once

#include <opencv2/core.hpp>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "episode/episode_runner.h"
#include "episode/scenario.h"
#include "outputs/mp4_encoder.h"
#include "render/renderer.h"
#include "spec/episode_spec.h"
#include "world/world.h"

namespace pvsim::outputs {

/// The name of the scene camera that films the arm and the target for the video's outside panel.
inline constexpr const char* kOutsideCameraName = "outside";

/// Frames that may be on their way to the file at once (each one frame_height x frame_width BGR).
inline constexpr int kVideoQueueLength = 4;

/// How far (m) any point of a geom, or a light's pose or property, may have moved since the outside
/// view was last rendered for the view to be reused: 0.1 mm, ≈ 0.01 px of the default outside
/// panel (≈ 9 mm a pixel at the target).
inline constexpr double kOutsideStillTolerance = 1e-4;

/// Where the four panels and the text strip sit in a composed frame (px; every size even).
///
///     +-----------------+-----------------+   caption bar: "wrist (I)", "desired (I*)"
///     |  wrist view I   |  desired I*     |
///     +-----------------+-----------------+   caption bar: "error (I - I* + 255)/2", "outside"
///     | (I - I* + 255)/2|  outside view   |
///     +-----------------+-----------------+
///     | overlay: iteration, time, ‖e‖, pose error, outcome  |
///     +-----------------------------------+
struct VideoLayout {
  int panel_width = 0;     // px, half the frame width
  int panel_height = 0;    // px, panel_width scaled by the camera's aspect ratio
  int caption_height = 0;  // px, the label bar above each row of panels
  int strip_height = 0;    // px, the overlay text under the panels
  int frame_width = 0;     // px, video.width
  int frame_height = 0;    // px, 2 (caption + panel) + strip

  /// Top-left corner of panel `index` (0 wrist, 1 desired, 2 error, 3 outside) in the frame, px.
  cv::Point PanelOrigin(int index) const;
};

/// The layout of `video` for a camera of camera_width × camera_height px.
/// @throws InternalError when the sizes are not positive or video.width is odd.
VideoLayout MakeVideoLayout(const spec::VideoSpec& video, int camera_width, int camera_height);

/// A video frame is at most 7680 × 7680 px: video.width's key caps the width, and this the height,
/// which follows from the camera image's aspect ratio (7680 × 6768 for a 4:3 image). Its panels
/// then fit the renderer's off-screen buffer (world::kMaxOffscreenSide).
inline constexpr int kMaxVideoFrameHeight = 7680;

/// Refuses, naming video.width, a video whose frame for `spec`'s camera image is taller than
/// kMaxVideoFrameHeight (video.width=7680 with a 16×240 image asked for 3840×57600 px panels:
/// 2.7 GB before MuJoCo's framebuffer error), telling the widest video.width that fits.
void CheckVideoFrameFits(const spec::EpisodeSpec& spec);

/// Writes one video frame per `video.every` control iterations (and always the last one) into an
/// MP4 file: H.264 (libx264, kX264Preset) when the installed FFmpeg can encode it, else MPEG-4
/// Part 2 (Mp4Encoder).
///
/// The episode's thread renders the outside view and copies what a frame needs (the wrist image,
/// the outside view, the overlay's numbers) into one of kVideoQueueLength preallocated slots; a
/// compose thread composes the panels and an encoder thread encodes the composed frames, in order,
/// so that both overlap the next iterations. OnIteration waits for a free slot when all are in
/// use, so no frame is dropped. A compose or encoding error stops that work (the slots keep
/// draining, so the episode is not held up) and Close() throws it.
///
/// The outside panel is rendered from the scene's `outside` camera with the episode's renderer,
/// whose off-screen buffer must hold a panel (MakeWorldOptions(spec, layout.panel_width,
/// layout.panel_height)). Rendering reads `mjData` only, so the episode's own renders and results
/// do not change. (A renderer of the compose thread's own was tried: its set-up cost 0.16 s, and
/// two contexts of one process share llvmpipe's rasteriser, so it saved nothing per frame.)
/// Episode::Run calls observers after the motion has advanced, so the data an observer sees at
/// iteration k is the state that iteration k + 1 renders (except on the last iteration); the
/// outside view of frame k is therefore taken one call early, and that of frame 0 from the
/// scenario's start joint angles. A green sphere marks the desired camera's optical centre in the
/// outside view. The outside view is rendered again only when the scene moved by more than
/// kOutsideStillTolerance since its last render (a settling servo moves by less for many
/// iterations); the other panels are composed afresh every frame.
class VideoWriter : public episode::EpisodeObserver {
 public:
  /// Opens `path` for writing, allocates every frame buffer and starts the compose and encoder
  /// threads.
  /// @throws InputError naming the scene when it has no `outside` camera; InternalError when the
  /// buffer is too small for a panel, the file cannot be created or no codec can be opened.
  VideoWriter(const std::string& path, const spec::VideoSpec& video, const world::World& world,
              render::Renderer& renderer, const episode::Scenario& scenario);
  ~VideoWriter() override;

  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Hands the frame of this iteration to the compose thread when it is due; does not change the
  /// episode.
  void OnIteration(const episode::IterationView& view) override;

  /// Waits for both threads and finishes the file.
  /// @throws InternalError when no frame was written or composing, encoding or writing a frame
  /// failed (the message names the file and the reason).
  void Close();

  const VideoLayout& layout() const { return layout_; }
  int frames_written() const { return frames_written_; }
  /// How many times the outside view was rendered (at most one per frame, and once for frame 0).
  int outside_renders() const { return outside_renders_; }
  /// The codec in use: "h264" (libx264) or "mpeg4".
  const std::string& codec() const { return codec_; }

 private:
  // A frame on its way: what the episode's thread copied, then the composed frame.
  struct FrameSlot {
    cv::Mat frame;    // frame_height x frame_width, BGR 8-bit; the captions are drawn once
    cv::Mat current;  // camera height x width, double: the iteration's I
    cv::Mat outside;  // panel_height x panel_width, RGB 8-bit: the outside view
    episode::IterationRecord record;  // the overlay's numbers, copied for the compose thread
  };

  void RenderOutside(const mjModel* model, mjData* data, int iteration);
  void SampleOutsideState(const mjModel* model, const mjData* data);
  void ComposeFrames();  // the compose thread: the panels and the overlay, in order
  void EncodeFrames();   // the encoder thread: writes composed frames in order
  void ComposeFrame(FrameSlot& slot);
  void StopThreads();

  spec::VideoSpec video_;
  const world::World& world_;
  render::Renderer& renderer_;
  world::JointVector start_q_;     // rad, the episode's start joint angles (frame 0's outside view)
  world::WorldState start_state_;  // the arm at start_q_, rendered for frame 0
  int outside_camera_id_ = -1;
  VideoLayout layout_;
  std::string path_;
  std::string codec_;
  std::unique_ptr<Mp4Encoder> mp4_;  // used by the encoder thread only, once it runs
  render::RenderRequest outside_request_;
  render::RenderedImages outside_;  // panel_height x panel_width RGB, the pending outside view
  int outside_iteration_ = -1;      // the iteration whose state `outside_` shows
  int outside_renders_ = 0;
  // What the outside view depends on: per geom its position and its orientation scaled by its
  // bounding radius (12 values, m), per light its pose and properties (23 values).
  std::vector<double> outside_state_;    // 12 ngeom + 23 nlight, the state now
  std::vector<double> rendered_state_;   // as outside_state_, the state `outside_` shows
  std::vector<render::Marker> markers_;  // the desired camera's optical centre
  int frames_written_ = 0;
  bool closed_ = false;

  // The compose thread's: I*, and the 8-bit and error images it composes through.
  cv::Mat desired_;     // camera height x width, double
  cv::Mat gray_;        // camera height x width, 8-bit: I, I* or the error image
  cv::Mat gray_panel_;  // panel_height x panel_width, 8-bit
  cv::Mat error_;       // camera height x width, double: (I − I* + 255)/2

  // Frame n lives in slots_[n % kVideoQueueLength]: filled by the episode's thread, then composed,
  // then encoded; the counts only grow.
  std::vector<FrameSlot> slots_;
  long filled_ = 0, composed_ = 0, encoded_ = 0;
  bool stopping_ = false;    // no more frames will come
  std::string video_error_;  // the first compose or encoding failure; empty while all is well
  std::mutex mutex_;
  std::condition_variable changed_;
  std::thread composer_, encoder_;
};

}  // namespace pvsim::outputs
