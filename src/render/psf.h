// The camera's point-spread function: a separable Gaussian blur of the gray image, and the luma of
// 8-bit RGBA rows, in code that gives the same bits on every x86-64 machine.
#pragma once

#include <cstdint>
#include <vector>

namespace pvsim::render {

/// The vector instructions a blur runs on. Each gives the same bits: every sum starts at 0 and adds
/// its taps in the same order, and no multiply-add is fused.
enum class VectorInstructions { kBaseline, kAvx2, kAvx512 };

/// The widest of VectorInstructions that this CPU has.
VectorInstructions BestVectorInstructions();
bool Supports(VectorInstructions instructions);

/// The gray level of each pixel of 8-bit RGBA rows stored bottom row first (GL's order), into
/// `gray`, top row first: 0.299 R + 0.587 G + 0.114 B (ITU-R BT.601 luma).
void LumaOfRgbaRows(const std::uint8_t* rgba_bottom_up, int width, int height, double* gray);

/// A Gaussian of standard deviation sigma px, 2·ceil(3 σ) + 1 taps normalised to sum 1, applied
/// along the rows and then the columns with reflected borders (…, 2, 1, 0, 1, 2, …: OpenCV's
/// default). Holds its scratch rows: blurring allocates nothing once Prepare has sized them.
class GaussianPsf {
 public:
  /// Taps each side of the centre: sigma up to 21 px.
  static constexpr int kMaxRadius = 64;

  explicit GaussianPsf(VectorInstructions instructions = BestVectorInstructions());

  /// Sets sigma (> 0, px) and the widest row the blurs will get; allocates only when either grows
  /// or sigma changes. Throws InternalError when sigma is too large for kMaxRadius.
  void Prepare(double sigma_px, int max_width);
  double sigma_px() const { return sigma_px_; }

  /// `image` (width x height, top row first) := the blurred luma of the 8-bit RGBA rows
  /// `rgba_bottom_up` (bottom row first), in one pass down the rows.
  void BlurLuma(const std::uint8_t* rgba_bottom_up, int width, int height, double* image);
  /// Blurs `image` (width x height) where it is.
  void BlurInPlace(double* image, int width, int height);

 private:
  void Blur(const std::uint8_t* rgba_bottom_up, int width, int height, double* image);

  VectorInstructions instructions_;
  double sigma_px_ = 0.0;
  int max_width_ = 0;
  std::vector<double> kernel_;  // 2r + 1 taps
  // The ring of 2r + 1 row-blurred rows and the padded source row, with room to start on a 64-byte
  // line.
  std::vector<double> scratch_;
};

}  // namespace pvsim::render
