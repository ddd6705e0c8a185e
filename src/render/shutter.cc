// The renders of a frame exposed over time and the rows each gives (motion blur, rolling shutter).
#include "render/shutter.h"

#include <algorithm>

#include "core/errors.h"

namespace pvsim::render {

ShutterSchedule::ShutterSchedule(const CameraModelOptions& options, int height) {
  PVSIM_THROW_UNLESS(options.exposure_s >= 0.0 && options.readout_s >= 0.0 &&
                         options.exposure_subframes >= 1 && options.readout_bands >= 1 &&
                         height >= 1,
                     options.exposure_s, options.readout_s, options.exposure_subframes,
                     options.readout_bands, height);
  subframes_ = options.exposure_s > 0.0 ? options.exposure_subframes : 1;
  bands_ = options.readout_s > 0.0 ? std::min(options.readout_bands, height) : 1;
  renders_.reserve(static_cast<std::size_t>(subframes_) * bands_);
  const double last_row = std::max(1, height - 1);
  for (int band = 0; band < bands_; ++band) {
    SubRender render;
    render.row_begin = band * height / bands_;
    render.row_end = (band + 1) * height / bands_;
    const double middle_row = 0.5 * (render.row_begin + render.row_end - 1);
    const double band_age = options.readout_s * (height - 1 - middle_row) / last_row;
    for (int j = 0; j < subframes_; ++j) {
      render.subframe = j;
      render.age_s = band_age + options.exposure_s * (j + 0.5) / subframes_;
      if (options.exposure_s == 0.0) render.age_s = band_age;
      span_s_ = std::max(span_s_, render.age_s);
      renders_.push_back(render);
    }
  }
}

void ShutterSchedule::Accumulate(int index, const RenderedImages& rendered, bool depth,
                                 RenderedImages& frame) const {
  const SubRender& render = renders_[index];
  const int rows = render.row_end - render.row_begin;
  auto gray = frame.gray.middleRows(render.row_begin, rows);
  const auto sub_gray = rendered.gray.middleRows(render.row_begin, rows);
  if (render.subframe == 0) {
    gray = sub_gray;
  } else {
    gray += sub_gray;
  }
  if (render.subframe == subframes_ - 1 && subframes_ > 1) gray /= static_cast<double>(subframes_);
  if (depth && render.subframe == depth_subframe()) {
    frame.depth.middleRows(render.row_begin, rows) =
        rendered.depth.middleRows(render.row_begin, rows);
  }
}

}  // namespace pvsim::render
