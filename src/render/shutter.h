// The exposure of one frame over time: motion blur over the exposure and a rolling shutter's rows
// exposed one after another, as a list of renders at past instants and the rows each one gives.
#pragma once

#include <vector>

#include "render/camera_model.h"
#include "render/renderer.h"

namespace pvsim::render {

/// Which renders make a frame captured at time t, and how (CameraModelOptions' exposure_s,
/// exposure_subframes, readout_s, readout_bands). Row r of an H-row frame ends its exposure at
///   t_r = t − readout_s·(H − 1 − r)/(H − 1)
/// (the bottom row at t) and integrates the scene over [t_r − exposure_s, t_r]. The rows are taken
/// in B bands (B = readout_bands with a rolling shutter, else 1), every row of a band at the time
/// of the band's middle row; a band's exposure is the mean of N renders (N = exposure_subframes
/// with an exposure, else 1) at the midpoints t_b − exposure_s·(j + ½)/N, j = 0 … N − 1.
/// Sized at construction; the calls allocate nothing.
class ShutterSchedule {
 public:
  /// One render of the frame: `age_s` before the capture, giving rows [row_begin, row_end).
  struct SubRender {
    double age_s = 0.0;
    int row_begin = 0;
    int row_end = 0;
    int subframe = 0;  // j: 0 is the newest of its band
  };

  ShutterSchedule(const CameraModelOptions& options, int height);

  /// The renders, band by band from the top, each band's from the newest.
  const std::vector<SubRender>& renders() const { return renders_; }
  /// The oldest instant any render looks back to (s before the capture).
  double span_s() const { return span_s_; }
  int subframes() const { return subframes_; }
  int bands() const { return bands_; }
  /// The subframe whose depth image a band keeps (the features' depth cannot be averaged): the
  /// one nearest the exposure's middle, the older of the two for an even count.
  int depth_subframe() const { return subframes_ / 2; }

  /// Adds render `index`'s rows of `rendered` into `frame` (gray; depth from the depth subframe
  /// when `depth`): the first subframe of a band sets its rows, the last divides their sum by N.
  void Accumulate(int index, const RenderedImages& rendered, bool depth,
                  RenderedImages& frame) const;

 private:
  int subframes_ = 1;
  int bands_ = 1;
  double span_s_ = 0.0;
  std::vector<SubRender> renders_;
};

}  // namespace pvsim::render
