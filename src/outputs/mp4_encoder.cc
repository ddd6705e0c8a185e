// Opening libx264 (or the MPEG-4 Part 2 encoder) and the MP4 muxer, and feeding them frames.
#include "outputs/mp4_encoder.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
}

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <mutex>
#include <string>

#include "core/errors.h"

namespace pvsim::outputs {
namespace {

std::string AvError(int status) {
  std::array<char, AV_ERROR_MAX_STRING_SIZE> text{};
  av_strerror(status, text.data(), text.size());
  return text.data();
}

}  // namespace

Mp4Encoder::Mp4Encoder(const std::string& path, int width, int height, int fps) : path_(path) {
  // FFmpeg's errors reach the caller as exceptions; x264's statistics and notes are not wanted on
  // stderr (the level is process-wide, as OpenCV's FFmpeg backend sets it too).
  static std::once_flag quiet;
  std::call_once(quiet, [] { av_log_set_level(AV_LOG_ERROR); });
  PVSIM_THROW_UNLESS(width > 0 && height > 0 && width % 2 == 0 && height % 2 == 0 && fps > 0, width,
                     height, fps);
  try {
    Check(avformat_alloc_output_context2(&format_, nullptr, "mp4", path_.c_str()),
          "allocating the MP4 muxer");
    // H.264 plays everywhere; MPEG-4 Part 2 is the fallback every FFmpeg build can write.
    if (!OpenCodec("libx264", width, height, fps) && !OpenCodec("mpeg4", width, height, fps)) {
      throw InternalError("video " + path_ + ": FFmpeg can open neither libx264 nor mpeg4");
    }
    stream_ = avformat_new_stream(format_, nullptr);
    PVSIM_THROW_UNLESS(stream_ != nullptr, "avformat_new_stream failed", path_);
    stream_->time_base = encoder_->time_base;
    stream_->avg_frame_rate = encoder_->framerate;
    Check(avcodec_parameters_from_context(stream_->codecpar, encoder_), "copying codec parameters");
    Check(avio_open(&format_->pb, path_.c_str(), AVIO_FLAG_WRITE), "creating the file");
    // Each packet goes to the file as it comes (one write a frame; the file's buffer would hold
    // 256 kB), so that a failing write is reported with the frame that met it.
    format_->flush_packets = 1;
    Check(avformat_write_header(format_, nullptr), "writing the header");

    picture_ = av_frame_alloc();
    packet_ = av_packet_alloc();
    PVSIM_THROW_UNLESS(picture_ != nullptr && packet_ != nullptr, "FFmpeg allocation failed");
    picture_->format = AV_PIX_FMT_YUV420P;
    picture_->width = width;
    picture_->height = height;
    Check(av_frame_get_buffer(picture_, 0), "allocating the picture");
    i420_ = cv::Mat(height * 3 / 2, width, CV_8U);
  } catch (...) {
    Free();
    throw;
  }
}

Mp4Encoder::~Mp4Encoder() { Free(); }

bool Mp4Encoder::OpenCodec(const char* name, int width, int height, int fps) {
  const AVCodec* found = avcodec_find_encoder_by_name(name);
  if (found == nullptr) return false;
  encoder_ = avcodec_alloc_context3(found);
  PVSIM_THROW_UNLESS(encoder_ != nullptr, "avcodec_alloc_context3 failed", name);
  encoder_->width = width;
  encoder_->height = height;
  encoder_->time_base = AVRational{1, fps};
  encoder_->framerate = AVRational{fps, 1};
  encoder_->pix_fmt = AV_PIX_FMT_YUV420P;
  // What OpenCV's BGR → I420 conversion writes: BT.601 coefficients, limited (MPEG) range.
  encoder_->colorspace = AVCOL_SPC_SMPTE170M;
  encoder_->color_range = AVCOL_RANGE_MPEG;
  // One thread: the encoder already runs beside the episode, and frame threads would add latency
  // and CPU on a machine whose cores the episode and llvmpipe use.
  encoder_->thread_count = 1;
  if ((format_->oformat->flags & AVFMT_GLOBALHEADER) != 0) {
    encoder_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  }
  const bool x264 = std::string(name) == "libx264";
  if (x264) {
    av_opt_set(encoder_->priv_data, "preset", kX264Preset, 0);
    av_opt_set(encoder_->priv_data, "crf", "23", 0);
  } else {
    encoder_->flags |= AV_CODEC_FLAG_QSCALE;  // constant quality, as x264's CRF
    encoder_->global_quality = FF_QP2LAMBDA * 3;
  }
  if (avcodec_open2(encoder_, found, nullptr) < 0) {
    avcodec_free_context(&encoder_);
    return false;
  }
  codec_ = x264 ? "h264" : "mpeg4";
  return true;
}

void Mp4Encoder::Write(const cv::Mat& bgr) {
  PVSIM_THROW_UNLESS(!finished_, "Mp4Encoder::Write after Finish", path_);
  PVSIM_THROW_UNLESS(
      bgr.type() == CV_8UC3 && bgr.cols == encoder_->width && bgr.rows == encoder_->height,
      bgr.type(), bgr.cols, bgr.rows, encoder_->width, encoder_->height);
  // The encoder may still reference the picture of an earlier frame.
  Check(av_frame_make_writable(picture_), "making the picture writable");
  // OpenCV's conversion rounds exactly and is ≈ 10 × as fast as libswscale's accurate one (0.2 ms
  // against 2.1 ms a 640 × 564 frame); I420 is the Y plane, then U and V at half size.
  cv::cvtColor(bgr, i420_, cv::COLOR_BGR2YUV_I420);
  const int width = bgr.cols, height = bgr.rows;
  const std::uint8_t* plane = i420_.data;
  for (int p = 0; p < 3; ++p) {
    const int plane_width = p == 0 ? width : width / 2;
    const int plane_height = p == 0 ? height : height / 2;
    for (int row = 0; row < plane_height; ++row) {
      std::copy(plane, plane + plane_width, picture_->data[p] + row * picture_->linesize[p]);
      plane += plane_width;
    }
  }
  picture_->pts = frames_;
  Check(avcodec_send_frame(encoder_, picture_), "encoding");
  ++frames_;
  WritePackets(false);
}

void Mp4Encoder::WritePackets(bool flushing) {
  for (;;) {
    const int status = avcodec_receive_packet(encoder_, packet_);
    if (status == AVERROR(EAGAIN) && !flushing) return;
    if (status == AVERROR_EOF) return;
    Check(status, flushing ? "flushing the encoder" : "encoding");
    if (packet_->duration == 0) packet_->duration = 1;  // one frame, in the codec's time base
    av_packet_rescale_ts(packet_, encoder_->time_base, stream_->time_base);
    packet_->stream_index = stream_->index;
    const char* what = flushing ? "writing the last frames" : "writing";
    Check(av_interleaved_write_frame(format_, packet_), what);  // unreferences the packet
    // A failed write is kept in the I/O context, not always returned.
    Check(format_->pb->error, what);
  }
}

void Mp4Encoder::Finish() {
  if (finished_) return;
  finished_ = true;
  Check(avcodec_send_frame(encoder_, nullptr), "flushing the encoder");
  WritePackets(true);
  Check(av_write_trailer(format_), "writing the trailer");
  Check(avio_closep(&format_->pb), "closing the file");
}

void Mp4Encoder::Check(int status, const char* what) const {
  if (status >= 0) return;
  throw InternalError("video " + path_ + ": " + what + " failed after " + std::to_string(frames_) +
                      " frames: " + AvError(status));
}

void Mp4Encoder::Free() {
  av_packet_free(&packet_);
  av_frame_free(&picture_);
  avcodec_free_context(&encoder_);
  if (format_ != nullptr) {
    if (format_->pb != nullptr) avio_closep(&format_->pb);
    avformat_free_context(format_);
    format_ = nullptr;
  }
}

}  // namespace pvsim::outputs
