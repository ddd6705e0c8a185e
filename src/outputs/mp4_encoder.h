// An MP4 file of BGR frames encoded through FFmpeg's libavcodec: H.264 (libx264) or MPEG-4 Part 2.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

struct AVCodecContext;
struct AVFormatContext;
struct AVFrame;
struct AVPacket;
struct AVStream;

namespace pvsim::outputs {

/// The x264 preset of the H.264 stream. On one core, 259 frames of the small case at 640 × 564
/// (docs/inspection.md): `medium` (OpenCV's) 5.0 ms a frame, `veryfast` 2.3 ms, `ultrafast` 1.4 ms;
/// at CRF 23 `ultrafast` keeps the PSNR of `medium` (its Constrained Baseline stream is ≈ 2.5 × as
/// large, ≈ 0.4 Mbit/s) and every player opens it. The tune stays the default (no zerolatency).
inline constexpr const char* kX264Preset = "ultrafast";

/// Writes frames of one size into an MP4 file: H.264 (libx264, yuv420p, kX264Preset, CRF 23, one
/// thread) when FFmpeg has libx264, else MPEG-4 Part 2. Frames are converted from BGR by OpenCV
/// (BT.601, limited range) into one preallocated picture; use an encoder from one thread at a time.
class Mp4Encoder {
 public:
  /// Creates `path` and writes the file header for frames of width × height px (even) at `fps`.
  /// @throws InternalError naming `path` and FFmpeg's reason when neither codec can be opened or
  /// the file cannot be created.
  Mp4Encoder(const std::string& path, int width, int height, int fps);
  /// Frees the encoder; a file not Finish()ed is left incomplete (callers write it into a staging
  /// folder that is removed then).
  ~Mp4Encoder();

  Mp4Encoder(const Mp4Encoder&) = delete;
  Mp4Encoder& operator=(const Mp4Encoder&) = delete;

  /// Encodes `bgr` (height × width, CV_8UC3) as the next frame and writes the packets it yields.
  /// @throws InternalError naming the file, the frame and FFmpeg's reason when encoding or writing
  /// fails.
  void Write(const cv::Mat& bgr);
  /// Flushes the frames the encoder still holds and writes the trailer; the file is then complete.
  /// @throws InternalError as Write does.
  void Finish();

  /// "h264" (libx264) or "mpeg4".
  const std::string& codec() const { return codec_; }
  /// Frames passed to Write so far.
  std::int64_t frames() const { return frames_; }

 private:
  bool OpenCodec(const char* name, int width, int height, int fps);
  void WritePackets(bool flushing);
  void Check(int status, const char* what) const;
  void Free();

  std::string path_;
  std::string codec_;
  AVFormatContext* format_ = nullptr;
  AVCodecContext* encoder_ = nullptr;
  AVStream* stream_ = nullptr;
  AVFrame* picture_ = nullptr;  // height x width, yuv420p: the frame being encoded
  AVPacket* packet_ = nullptr;
  cv::Mat
      i420_;  // (height · 3/2) x width, 8-bit: the frame in I420 before it is copied into picture_
  std::int64_t frames_ = 0;
  bool finished_ = false;
};

}  // namespace pvsim::outputs
