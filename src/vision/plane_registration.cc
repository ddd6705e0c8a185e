#include "vision/plane_registration.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"

namespace pvsim::vision {
namespace {

// The spectra: images zero-padded to kSpectrumSize², their log-magnitude resampled on a log-polar
// grid of kAngles angles over 180° (the magnitude of a real image's spectrum is symmetric) and
// kRadii radii from kMinRadius to kMaxRadius frequency bins (the lowest bins hold the window's
// own spectrum, the highest the aliasing).
constexpr int kSpectrumSize = 256;
constexpr int kAngles = 360;
constexpr int kRadii = 128;
constexpr double kMinRadius = 3.0;
constexpr double kMaxRadius = 100.0;
// Warped pixels outside the source image get this value, so that bilinear samples mixing in more
// than about 2 % of it are negative and fall outside the mask (a rim of samples that mix in less
// stays inside, a few percent dark).
constexpr double kOutside = -1e4;
// normalize_light: the local mean's blur (px of the downsampled images), and the scale of I/G(I)
// (so that the images stay in the gray levels' range, for the refinement's thresholds).
constexpr double kLightNormalizationSigma = 8.0;
constexpr double kNormalizedScale = 128.0;
// The refinement: blurs of the downsampled images (px), coarse to fine, and its iterations.
constexpr double kRefineSigmas[] = {2.0, 1.0};
constexpr int kRefineIterations = 25;
constexpr int kRefineAttempts = 6;          // damping increases before an iteration gives up
constexpr double kRefineTolerance = 1e-6;   // a ZNCC gain below this ends a blur's iterations
constexpr int kRefineBorder = 2;  // px of I* left out at its edges

using Matx33 = cv::Matx33d;

Matx33 Translation(double x, double y) { return Matx33(1, 0, x, 0, 1, y, 0, 0, 1); }

// Sums of the moments of two signals a, b over the pixels both see.
struct PairMoments {
  double sa = 0.0, sb = 0.0, saa = 0.0, sbb = 0.0, sab = 0.0;
  int n = 0;

  void Add(double a, double b) {
    sa += a;
    sb += b;
    saa += a * a;
    sbb += b * b;
    sab += a * b;
    ++n;
  }
  // Zero-mean normalised cross-correlation; -1 with fewer than min_pixels or a flat signal.
  double Correlation(double min_pixels) const {
    if (n == 0 || n < min_pixels) return -1.0;
    const double cov = sab - sa * sb / n;
    const double va = saa - sa * sa / n;
    const double vb = sbb - sb * sb / n;
    return va > 0.0 && vb > 0.0 ? cov / std::sqrt(va * vb) : -1.0;
  }
  // a ≈ gain·b + offset, least squares.
  double Gain() const {
    const double vb = sbb - sb * sb / n;
    return vb > 0.0 ? (sab - sa * sb / n) / vb : 1.0;
  }
  double Offset(double gain) const { return (sa - gain * sb) / n; }
};

// ZNCC of a and b over mask (non-zero).
double MaskedCorrelation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask, int min_pixels) {
  PairMoments moments;
  for (int r = 0; r < a.rows; ++r) {
    const float* pa = a.ptr<float>(r);
    const float* pb = b.ptr<float>(r);
    const unsigned char* pm = mask.ptr<unsigned char>(r);
    for (int c = 0; c < a.cols; ++c) {
      if (pm[c]) moments.Add(pa[c], pb[c]);
    }
  }
  return moments.Correlation(min_pixels);
}

// A registration's rank: its ZNCC, and any that sees at least kConfidentOverlap of I* before
// any that sees less. The correlation alone favours matches of a small part of I*: on a sparse
// texture a wrong homography that lays a disc or two of I on I*'s own correlates at 0.99 over 40 %
// of I*, where the true one correlates as well over 75 %.
// On an I* of sparse detail, where wrong poses correlate within a few thousandths of the true one,
// the overlap breaks the tie as well: a tenth more of I* in view outweighs a ZNCC lower by 0.001.
double Rank(double correlation, double overlap, bool sparse_detail) {
  const double rank =
      overlap >= PlaneRegistration::kConfidentOverlap ? correlation + 2.0 : correlation;
  return sparse_detail ? rank + PlaneRegistration::kSparseOverlapWeight * overlap : rank;
}

// A registration that correlates well enough over enough of I* to end the search.
bool Confident(const PlaneRegistrationResult& result) {
  return result.correlation >= PlaneRegistration::kConfidentCorrelation &&
         result.overlap >= PlaneRegistration::kConfidentOverlap;
}

// A camera pose c T c*: X = R X* + t.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

Eigen::Matrix3d ToEigen(const Matx33& m) {
  Eigen::Matrix3d e;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) e(r, c) = m(r, c);
  return e;
}

Matx33 ToCv(const Eigen::Matrix3d& e) {
  Matx33 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = e(r, c);
  return m;
}

// The pose of a plane-induced homography x̄ ~ H x̄* (normalised coordinates) with the plane
// Z* = depth of the desired frame: H = s(R + t e₃ᵀ/Z*).
Pose PoseOfHomography(const Eigen::Matrix3d& homography, double depth) {
  Eigen::Matrix3d h = homography;
  const double scale = 0.5 * (h.col(0).norm() + h.col(1).norm());
  h /= scale;
  if (h(2, 2) < 0.0) h = -h;  // I*'s centre is in front of the camera
  Eigen::Matrix3d basis;
  basis.col(0) = h.col(0);
  basis.col(1) = h.col(1);
  basis.col(2) = h.col(0).cross(h.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(basis, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Pose pose;
  pose.rotation = svd.matrixU() * svd.matrixV().transpose();
  if (pose.rotation.determinant() < 0.0) pose.rotation = -pose.rotation;
  pose.translation = depth * (h.col(2) - pose.rotation.col(2));
  return pose;
}

// The pose that sees the plane tilted the other way about the line of sight to I*'s centre, with
// that centre where it was: through a narrow field of view the two images differ only by a slight
// perspective (under an affine camera they are the same), so the search may find either. It is
// R' = Rot(d, π) R Rot(e₃, π), d the direction to the centre P = R (0, 0, Z*) + t, and
// t' = P − R' (0, 0, Z*).
Pose MirroredTilt(const Pose& pose, double depth) {
  const Eigen::Vector3d ahead(0.0, 0.0, depth);
  const Eigen::Vector3d centre = pose.rotation * ahead + pose.translation;
  Pose mirrored;
  mirrored.rotation = Eigen::AngleAxisd(M_PI, centre.normalized()).toRotationMatrix() *
                      pose.rotation *
                      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  mirrored.translation = centre - mirrored.rotation * ahead;
  return mirrored;
}

// Bilinear sample of a float image at (u, v), inside [0, cols-1) × [0, rows-1).
inline double Sample(const cv::Mat& image, double u, double v) {
  const int u0 = static_cast<int>(u);
  const int v0 = static_cast<int>(v);
  const double fu = u - u0;
  const double fv = v - v0;
  const float* row0 = image.ptr<float>(v0) + u0;
  const float* row1 = image.ptr<float>(v0 + 1) + u0;
  return (1.0 - fv) * ((1.0 - fu) * row0[0] + fu * row0[1]) +
         fv * ((1.0 - fu) * row1[0] + fu * row1[1]);
}

// cv::phaseCorrelate(reference, image) with the reference's spectrum kept and the buffers reused:
// the search correlates every hypothesis with the same two references, and cv::phaseCorrelate's
// own buffers, allocated anew each call, cost as much as its transforms. Sizes must be even.
class PhaseCorrelator {
 public:
  void SetReference(const cv::Mat& reference) {
    PVSIM_THROW_UNLESS(reference.rows % 2 == 0 && reference.cols % 2 == 0, reference.rows,
                       reference.cols);
    cv::dft(reference, reference_spectrum_, cv::DFT_COMPLEX_OUTPUT);
  }

  // The shift d with image(p) ≈ reference(p − d) (px).
  cv::Point2d Shift(const cv::Mat& image) {
    Correlate(image);
    return Peak();
  }

  // Up to `count` shifts, the highest peak's first: each next peak is the highest outside 5 × 5
  // samples of those before. A repetitive texture (lines of text, bricks) correlates almost as well
  // at a period's shift as at the true one, which may be the second peak.
  void Shifts(const cv::Mat& image, int count, std::vector<cv::Point2d>& shifts) {
    Correlate(image);
    shifts.clear();
    for (int k = 0; k < count; ++k) {
      shifts.push_back(Peak());
      cv::Mat around = shifted_(Window(last_peak_));
      around.setTo(-std::numeric_limits<double>::infinity());
    }
  }

 private:
  // The phase correlation of image with the reference, its zero shift at the centre, into shifted_.
  void Correlate(const cv::Mat& image) {
    cv::dft(image, spectrum_, cv::DFT_COMPLEX_OUTPUT);
    cv::mulSpectrums(reference_spectrum_, spectrum_, cross_, 0, true);
    // The cross-power spectrum normalised to unit magnitude: its inverse is a peak at the shift.
    for (int r = 0; r < cross_.rows; ++r) {
      auto* row = cross_.ptr<cv::Vec2d>(r);
      for (int c = 0; c < cross_.cols; ++c) {
        const double magnitude = std::hypot(row[c][0], row[c][1]) + 1e-300;
        row[c][0] /= magnitude;
        row[c][1] /= magnitude;
      }
    }
    cv::idft(cross_, correlation_, cv::DFT_REAL_OUTPUT);
    const int half_rows = correlation_.rows / 2;
    const int half_cols = correlation_.cols / 2;
    // The zero shift to the centre (fftshift).
    shifted_.create(correlation_.size(), correlation_.type());
    for (int r = 0; r < correlation_.rows; ++r) {
      const double* in = correlation_.ptr<double>(r);
      double* out = shifted_.ptr<double>((r + half_rows) % correlation_.rows);
      std::copy(in, in + half_cols, out + half_cols);
      std::copy(in + half_cols, in + correlation_.cols, out);
    }
  }

  // The 5 × 5 samples around `peak` that lie inside shifted_.
  cv::Rect Window(const cv::Point& peak) const {
    const cv::Rect around(peak.x - 2, peak.y - 2, 5, 5);
    return around & cv::Rect(0, 0, shifted_.cols, shifted_.rows);
  }

  // The highest sample of shifted_ and the shift of its centroid over the 5 × 5 samples around it.
  cv::Point2d Peak() {
    cv::minMaxLoc(shifted_, nullptr, nullptr, nullptr, &last_peak_);
    const cv::Rect window = Window(last_peak_);
    double sum = 0.0, x = 0.0, y = 0.0;
    for (int r = window.y; r < window.y + window.height; ++r) {
      const double* row = shifted_.ptr<double>(r);
      for (int c = window.x; c < window.x + window.width; ++c) {
        // A sample already taken by an earlier peak does not weigh.
        if (!std::isfinite(row[c])) continue;
        x += c * row[c];
        y += r * row[c];
        sum += row[c];
      }
    }
    sum += std::numeric_limits<double>::epsilon();
    // The zero shift sits at the centre sample (fftshift's).
    const int half_cols = shifted_.cols / 2;
    const int half_rows = shifted_.rows / 2;
    return {half_cols - x / sum, half_rows - y / sum};
  }

  cv::Mat reference_spectrum_, spectrum_, cross_, correlation_, shifted_;
  cv::Point last_peak_;
};

}  // namespace

struct PlaneRegistration::Impl {
  Impl(const Intrinsics& full, double desired_depth, bool normalize);

  // `image` area-downsampled to `intrinsics`, divided by its local mean with normalize_light.
  void Downsample(const GrayImage& image, cv::Mat& out) const;
  // `current` from `image`, the refinement's blurs of it and their gradients.
  void PrepareCurrent(const GrayImage& image);
  // out(p) = source(M p) for M mapping out's pixels to source's, and the mask of those inside.
  void Warp(const cv::Mat& source, const Matx33& map, cv::Mat& out, cv::Mat& mask) const;
  // (image − its windowed mean over mask)·window·mask into out; false when mask is empty.
  bool WindowCentred(const cv::Mat& image, const cv::Mat& mask, cv::Mat& out);
  // The log-polar log-magnitude spectrum of image over mask (windowed).
  void LogPolarSpectrum(const cv::Mat& image, const cv::Mat& mask, cv::Mat& out);
  // The hypotheses of the tilt search on `current`, best first: (ZNCC, pixel homography I* -> I).
  // The passes of the search (PlaneRegistration's steps 1, 4 and 5).
  enum class Pass { kGrid, kFiner, kRotations };
  std::vector<std::pair<double, Matx33>> Search(Pass pass);
  // Levenberg–Marquardt on the pose; returns the ZNCC at the finest blur (-1: lost).
  double Refine(Pose& pose, double& overlap);
  // The moments of the current image at `level` warped by `pose` onto I*'s, over the pixels seen.
  PairMoments PoseMoments(const Pose& pose, int level) const;
  // visit(u, v, uc, vc, x, y, 1/Z) for every pixel (u, v) of I* (but a border) that `pose` puts
  // inside `image`, at (uc, vc) there, (x, y) normalised.
  template <typename Visit>
  void ForEachSeenPixel(const Pose& pose, const cv::Mat& image, Visit&& visit) const;

  Intrinsics intrinsics;  // of the downsampled images
  double depth;
  int refined_pixels;     // of I* but a border: what ForEachSeenPixel looks at
  bool normalize_light;
  Matx33 k;
  Matx33 k_inverse;
  cv::Mat window;          // Hann window, rows × cols
  cv::Mat high_pass;       // kSpectrumSize², emphasis of the spectra's high frequencies
  cv::Mat polar_x;         // log-polar sampling maps of the shifted spectrum
  cv::Mat polar_y;
  cv::Mat radial_window;   // kAngles × kRadii
  double log_radius_per_column;
  cv::Mat desired;                // downsampled I*
  cv::Mat desired_windowed;       // (I* - mean)·window
  cv::Mat desired_spectrum;       // its log-polar spectrum
  bool sparse_detail = false;     // PlaneRegistration::kSparseDetailShare
  PhaseCorrelator spectrum_correlator;  // with desired_spectrum
  PhaseCorrelator image_correlator;     // with desired_windowed
  cv::Mat full_mask;              // every pixel
  cv::Mat current;                // downsampled I
  // The refinement's images per blur: I*, I and I's gradients.
  std::vector<cv::Mat> desired_levels;
  std::vector<cv::Mat> current_levels;
  std::vector<cv::Mat> gradient_u;
  std::vector<cv::Mat> gradient_v;
  // Scratch.
  cv::Mat padded, complex_spectrum, magnitude, shifted, polar, weight, derotated, derotated_mask,
      warped, warped_mask;
  std::vector<cv::Mat> parts;
};

PlaneRegistration::Impl::Impl(const Intrinsics& full, double desired_depth, bool normalize)
    : depth(desired_depth), normalize_light(normalize) {
  PVSIM_THROW_UNLESS(SupportedCamera(full), full.width, full.height);
  // Even sides (phase correlation's), each at most 1/factor of the camera's.
  const int factor = DownsampleFactor(full);
  intrinsics.width = 2 * (full.width / (2 * factor));
  intrinsics.height = 2 * (full.height / (2 * factor));
  // Pixel centres at integers: the area resampling maps the edges of the images onto each other.
  const double scale_u = static_cast<double>(intrinsics.width) / full.width;
  const double scale_v = static_cast<double>(intrinsics.height) / full.height;
  intrinsics.fx = full.fx * scale_u;
  intrinsics.fy = full.fy * scale_v;
  intrinsics.cx = (full.cx + 0.5) * scale_u - 0.5;
  intrinsics.cy = (full.cy + 0.5) * scale_v - 0.5;
  refined_pixels =
      (intrinsics.width - 2 * kRefineBorder) * (intrinsics.height - 2 * kRefineBorder);
  k = ToCv(intrinsics.K());
  k_inverse = k.inv();
  cv::createHanningWindow(window, cv::Size(intrinsics.width, intrinsics.height), CV_32F);
  full_mask = cv::Mat(intrinsics.height, intrinsics.width, CV_8U, cv::Scalar(255));

  high_pass.create(kSpectrumSize, kSpectrumSize, CV_32F);
  for (int r = 0; r < kSpectrumSize; ++r) {
    for (int c = 0; c < kSpectrumSize; ++c) {
      const double y = (r - 0.5 * kSpectrumSize) / kSpectrumSize;
      const double x = (c - 0.5 * kSpectrumSize) / kSpectrumSize;
      const double low = std::cos(M_PI * x) * std::cos(M_PI * y);
      high_pass.at<float>(r, c) = static_cast<float>((1.0 - low) * (2.0 - low));
    }
  }
  polar_x.create(kAngles, kRadii, CV_32F);
  polar_y.create(kAngles, kRadii, CV_32F);
  radial_window.create(kAngles, kRadii, CV_32F);
  const double log_min = std::log(kMinRadius);
  const double log_step = (std::log(kMaxRadius) - log_min) / kRadii;
  log_radius_per_column = log_step;
  for (int a = 0; a < kAngles; ++a) {
    const double angle = M_PI * a / kAngles;
    for (int i = 0; i < kRadii; ++i) {
      const double radius = std::exp(log_min + i * log_step);
      polar_x.at<float>(a, i) = static_cast<float>(0.5 * kSpectrumSize + radius * std::cos(angle));
      polar_y.at<float>(a, i) = static_cast<float>(0.5 * kSpectrumSize + radius * std::sin(angle));
      radial_window.at<float>(a, i) =
          static_cast<float>(0.5 - 0.5 * std::cos(2.0 * M_PI * i / (kRadii - 1)));
    }
  }
}

void PlaneRegistration::Impl::Downsample(const GrayImage& image, cv::Mat& out) const {
  // cv::Mat views the row-major Eigen image without copying; resize does not write its source.
  const cv::Mat view(static_cast<int>(image.rows()), static_cast<int>(image.cols()), CV_64F,
                     const_cast<double*>(image.data()));
  cv::Mat area;
  cv::resize(view, area, cv::Size(intrinsics.width, intrinsics.height), 0, 0, cv::INTER_AREA);
  area.convertTo(out, CV_32F);
  if (!normalize_light) return;
  // A gain field g smooth at the scale of the blur cancels in I / G(I) = g I* / (g G(I*)).
  cv::Mat local_mean;
  cv::GaussianBlur(out, local_mean, cv::Size(0, 0), kLightNormalizationSigma,
                   kLightNormalizationSigma, cv::BORDER_REPLICATE);
  cv::max(local_mean, 1.0, local_mean);
  cv::divide(out, local_mean, out, kNormalizedScale);
}

void PlaneRegistration::Impl::Warp(const cv::Mat& source, const Matx33& map, cv::Mat& out,
                                   cv::Mat& mask) const {
  cv::warpPerspective(source, out, cv::Mat(map), cv::Size(intrinsics.width, intrinsics.height),
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                      cv::Scalar(kOutside));
  cv::compare(out, 0.0, mask, cv::CMP_GE);  // 255 inside
  cv::max(out, 0.0, out);
}

bool PlaneRegistration::Impl::WindowCentred(const cv::Mat& image, const cv::Mat& mask,
                                            cv::Mat& out) {
  mask.convertTo(weight, CV_32F, 1.0 / 255.0);
  cv::multiply(weight, window, weight);
  const double total = cv::sum(weight)[0];
  if (total <= 0.0) return false;
  cv::subtract(image, cv::Scalar(image.dot(weight) / total), out);
  cv::multiply(out, weight, out);
  return true;
}

void PlaneRegistration::Impl::LogPolarSpectrum(const cv::Mat& image, const cv::Mat& mask,
                                               cv::Mat& out) {
  padded.create(kSpectrumSize, kSpectrumSize, CV_32F);
  padded.setTo(0.0f);
  cv::Mat top_left = padded(cv::Rect(0, 0, image.cols, image.rows));
  WindowCentred(image, mask, top_left);
  cv::dft(padded, complex_spectrum, cv::DFT_COMPLEX_OUTPUT);
  cv::split(complex_spectrum, parts);
  cv::magnitude(parts[0], parts[1], magnitude);
  // fftshift: the zero frequency to the centre (kSpectrumSize is even).
  const int half = kSpectrumSize / 2;
  shifted.create(kSpectrumSize, kSpectrumSize, CV_32F);
  magnitude(cv::Rect(half, half, half, half)).copyTo(shifted(cv::Rect(0, 0, half, half)));
  magnitude(cv::Rect(0, 0, half, half)).copyTo(shifted(cv::Rect(half, half, half, half)));
  magnitude(cv::Rect(half, 0, half, half)).copyTo(shifted(cv::Rect(0, half, half, half)));
  magnitude(cv::Rect(0, half, half, half)).copyTo(shifted(cv::Rect(half, 0, half, half)));
  shifted += 1.0f;
  cv::log(shifted, shifted);
  cv::multiply(shifted, high_pass, shifted);
  cv::remap(shifted, polar, polar_x, polar_y, cv::INTER_LINEAR);
  // Each angle's row zero-mean, the radii windowed: phase correlation then matches the spectra's
  // shape, not their overall level.
  for (int a = 0; a < polar.rows; ++a) {
    cv::Mat row = polar.row(a);
    row -= cv::mean(row)[0];
  }
  cv::multiply(polar, radial_window, polar);
  polar.convertTo(out, CV_64F);
}

std::vector<std::pair<double, Matx33>> PlaneRegistration::Impl::Search(Pass pass) {
  const bool fine = pass == Pass::kFiner;
  const bool rotations = pass == Pass::kRotations;
  std::vector<std::pair<double, Matx33>> hypotheses;
  const int pixels = intrinsics.width * intrinsics.height;
  const int min_pixels = static_cast<int>(kMinOverlap * pixels);
  // The grid: kTiltStepDeg apart with the phase correlations' highest peaks; fine, half as far
  // apart with the images' kFineShiftPeaks highest, without the hypotheses the grid had (the
  // highest peak at the tilts whose indices are both even); rotations, the grid's tilts with the
  // spectra's next kRotationPeaks − 1 peaks, each with the images' kFineShiftPeaks highest.
  const double step_deg = fine ? 0.5 * kTiltStepDeg : kTiltStepDeg;
  const int peaks = fine || rotations ? kFineShiftPeaks : 1;
  const int rotation_peaks = rotations ? kRotationPeaks : 1;
  const int steps = static_cast<int>(kMaxTiltDeg / step_deg);
  const Eigen::Vector3d centre(intrinsics.cx, intrinsics.cy, 1.0);
  const Eigen::Matrix3d k_e = ToEigen(k);
  const Eigen::Matrix3d k_inverse_e = ToEigen(k_inverse);
  cv::Mat spectrum, shifted_image, shifted_mask, centred, centred_64;
  std::vector<cv::Point2d> shifts;
  std::vector<cv::Point2d> polar_shifts;
  for (int i = -steps; i <= steps; ++i) {
    for (int j = -steps; j <= steps; ++j) {
      const bool on_grid = fine && i % 2 == 0 && j % 2 == 0;
      const double a = i * step_deg / kRadToDeg;
      const double b = j * step_deg / kRadToDeg;
      if (std::hypot(a, b) > kMaxTiltDeg / kRadToDeg + 1e-9) continue;
      const Eigen::Matrix3d tilt = RotationFromThetaU(Eigen::Vector3d(a, b, 0.0));
      // The derotated view is recentred on where I's centre goes, so that it stays on the canvas.
      const Eigen::Vector3d moved = k_e * tilt.transpose() * k_inverse_e * centre;
      const double offset_u = moved.x() / moved.z() - intrinsics.cx;
      const double offset_v = moved.y() / moved.z() - intrinsics.cy;
      if (moved.z() <= 0.0) continue;
      const Matx33 derotation = ToCv(k_e * tilt * k_inverse_e) * Translation(offset_u, offset_v);
      Warp(current, derotation, derotated, derotated_mask);
      if (cv::countNonZero(derotated_mask) < min_pixels) continue;
      LogPolarSpectrum(derotated, derotated_mask, spectrum);
      spectrum_correlator.Shifts(spectrum, rotation_peaks, polar_shifts);
      // The rotations pass has the grid's hypotheses of the highest spectral peak.
      for (int rotation = rotations ? 1 : 0; rotation < rotation_peaks; ++rotation) {
        const cv::Point2d& polar_shift = polar_shifts[rotation];
        const double angle = polar_shift.y * M_PI / kAngles;
        const double scale = std::exp(-polar_shift.x * log_radius_per_column);
        for (const double theta : {angle, angle + M_PI}) {
          const double c = std::cos(theta) * scale;
          const double s = std::sin(theta) * scale;
          const Matx33 similarity = Translation(intrinsics.cx, intrinsics.cy) *
                                    Matx33(c, -s, 0, s, c, 0, 0, 0, 1) *
                                    Translation(-intrinsics.cx, -intrinsics.cy);
          Warp(derotated, similarity, shifted_image, shifted_mask);
          if (!WindowCentred(shifted_image, shifted_mask, centred)) continue;
          centred.convertTo(centred_64, CV_64F);
          // shifted(p) ≈ I*(p − d): I*'s pixel p is the shifted image's p + d.
          image_correlator.Shifts(centred_64, peaks, shifts);
          for (int peak = on_grid ? 1 : 0; peak < peaks; ++peak) {
            const cv::Point2d d = shifts[peak];
            const Matx33 homography = derotation * similarity * Translation(d.x, d.y);
            Warp(current, homography, warped, warped_mask);
            hypotheses.emplace_back(MaskedCorrelation(warped, desired, warped_mask, min_pixels),
                                    homography);
          }
        }
      }
    }
  }
  std::sort(hypotheses.begin(), hypotheses.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  return hypotheses;
}

template <typename Visit>
void PlaneRegistration::Impl::ForEachSeenPixel(const Pose& pose, const cv::Mat& image,
                                               Visit&& visit) const {
  const double fx = intrinsics.fx, fy = intrinsics.fy, cx = intrinsics.cx, cy = intrinsics.cy;
  for (int v = kRefineBorder; v < intrinsics.height - kRefineBorder; ++v) {
    for (int u = kRefineBorder; u < intrinsics.width - kRefineBorder; ++u) {
      const Eigen::Vector3d point =
          pose.rotation * Eigen::Vector3d((u - cx) / fx * depth, (v - cy) / fy * depth, depth) +
          pose.translation;
      if (point.z() <= 1e-6) continue;
      const double inverse_z = 1.0 / point.z();
      const double x = point.x() * inverse_z;
      const double y = point.y() * inverse_z;
      const double uc = fx * x + cx;
      const double vc = fy * y + cy;
      if (!(uc >= 0.0 && vc >= 0.0 && uc < image.cols - 1 && vc < image.rows - 1)) continue;
      visit(u, v, uc, vc, x, y, inverse_z);
    }
  }
}

PairMoments PlaneRegistration::Impl::PoseMoments(const Pose& pose, int level) const {
  const cv::Mat& image = current_levels[level];
  const cv::Mat& target = desired_levels[level];
  PairMoments moments;
  ForEachSeenPixel(pose, image, [&](int u, int v, double uc, double vc, double, double, double) {
    moments.Add(Sample(image, uc, vc), target.at<float>(v, u));
  });
  return moments;
}

double PlaneRegistration::Impl::Refine(Pose& pose, double& overlap) {
  const double fx = intrinsics.fx, fy = intrinsics.fy;
  const int levels = static_cast<int>(std::size(kRefineSigmas));
  const double min_pixels = kMinOverlap * refined_pixels;
  PairMoments moments;  // of the pose in force, at the level in force
  for (int level = 0; level < levels; ++level) {
    const cv::Mat& image = current_levels[level];
    const cv::Mat& target = desired_levels[level];
    const cv::Mat& du = gradient_u[level];
    const cv::Mat& dv = gradient_v[level];
    moments = PoseMoments(pose, level);
    double correlation = moments.Correlation(min_pixels);
    if (correlation <= -1.0) return -1.0;
    double damping = 1e-3;
    for (int iteration = 0; iteration < kRefineIterations; ++iteration) {
      // The light's gain and offset at this pose, I(w(p)) ≈ α I*(p) + β, then the normal
      // equations of the residual I(w(p)) − α I*(p) − β.
      const double alpha = moments.Gain();
      const double beta = moments.Offset(alpha);
      Matrix6d hessian = Matrix6d::Zero();
      Vector6d gradient = Vector6d::Zero();
      ForEachSeenPixel(pose, image, [&](int u, int v, double uc, double vc, double x, double y,
                                        double inverse_z) {
        const double residual = Sample(image, uc, vc) - alpha * target.at<float>(v, u) - beta;
        const double gu = fx * Sample(du, uc, vc);
        const double gv = fy * Sample(dv, uc, vc);
        // The image motion of a point of the plane when the pose moves by δ = (δv, δω) in the
        // current frame (X → X + δv + δω × X): the point's interaction matrix, sign flipped.
        Vector6d jacobian;
        jacobian << gu * inverse_z, gv * inverse_z, -(gu * x + gv * y) * inverse_z,
            -gu * x * y - gv * (1.0 + y * y), gu * (1.0 + x * x) + gv * x * y, -gu * y + gv * x;
        hessian.noalias() += jacobian * jacobian.transpose();
        gradient += jacobian * residual;
      });
      bool improved = false;
      bool converged = false;
      for (int attempt = 0; attempt < kRefineAttempts && !improved; ++attempt) {
        Matrix6d damped = hessian;
        damped.diagonal() *= 1.0 + damping;
        const Vector6d delta = -damped.ldlt().solve(gradient);
        if (!delta.allFinite()) return -1.0;
        Pose trial = pose;
        const Eigen::Matrix3d step = RotationFromThetaU(delta.tail<3>());
        trial.rotation = step * pose.rotation;
        trial.translation = step * pose.translation + delta.head<3>();
        const PairMoments trial_moments = PoseMoments(trial, level);
        const double trial_correlation = trial_moments.Correlation(min_pixels);
        if (trial_correlation > correlation) {
          pose = trial;
          moments = trial_moments;  // the next iteration's gain and offset
          converged = trial_correlation - correlation < kRefineTolerance;
          correlation = trial_correlation;
          damping = std::max(1e-6, damping * 0.3);
          improved = true;
        } else {
          damping *= 10.0;
        }
      }
      if (!improved || converged) break;
    }
  }
  // `moments` are the final pose's at the finest blur.
  overlap = static_cast<double>(moments.n) / refined_pixels;
  return moments.Correlation(min_pixels);
}

PlaneRegistration::PlaneRegistration(const Intrinsics& intrinsics, double desired_depth,
                                     bool normalize_light)
    : impl_(std::make_unique<Impl>(intrinsics, desired_depth, normalize_light)) {}

PlaneRegistration::~PlaneRegistration() = default;

namespace {
// The share of `image`'s pixels, the fewest, whose squared deviations from its mean hold `energy`
// of their sum (1 for a uniform image).
double DetailShare(const cv::Mat& image, double energy) {
  const double mean = cv::mean(image)[0];
  std::vector<double> squares;
  squares.reserve(image.total());
  for (int r = 0; r < image.rows; ++r) {
    const float* row = image.ptr<float>(r);
    for (int c = 0; c < image.cols; ++c) squares.push_back((row[c] - mean) * (row[c] - mean));
  }
  std::sort(squares.begin(), squares.end(), std::greater<>());
  const double total = std::accumulate(squares.begin(), squares.end(), 0.0);
  if (!(total > 0.0)) return 1.0;
  double held = 0.0;
  for (std::size_t i = 0; i < squares.size(); ++i) {
    held += squares[i];
    if (held >= energy * total) return static_cast<double>(i + 1) / squares.size();
  }
  return 1.0;
}
}  // namespace

bool PlaneRegistration::SparseDetail() const { return impl_->sparse_detail; }

void PlaneRegistration::SetDesired(const GrayImage& desired) {
  Impl& im = *impl_;
  im.Downsample(desired, im.desired);
  im.sparse_detail = DetailShare(im.desired, kDetailEnergy) < kSparseDetailShare;
  const double mean = cv::mean(im.desired)[0];
  cv::subtract(im.desired, cv::Scalar(mean), im.desired_windowed);
  cv::multiply(im.desired_windowed, im.window, im.desired_windowed);
  im.desired_windowed.convertTo(im.desired_windowed, CV_64F);
  im.LogPolarSpectrum(im.desired, im.full_mask, im.desired_spectrum);
  im.spectrum_correlator.SetReference(im.desired_spectrum);
  im.image_correlator.SetReference(im.desired_windowed);
  im.desired_levels.clear();
  for (const double sigma : kRefineSigmas) {
    cv::Mat blurred;
    cv::GaussianBlur(im.desired, blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    im.desired_levels.push_back(blurred);
  }
}

void PlaneRegistration::Impl::PrepareCurrent(const GrayImage& image) {
  PVSIM_THROW_UNLESS(!desired.empty(), "registration before SetDesired");
  Downsample(image, current);
  current_levels.clear();
  gradient_u.clear();
  gradient_v.clear();
  for (const double sigma : kRefineSigmas) {
    cv::Mat blurred, du, dv;
    cv::GaussianBlur(current, blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    // Central differences: (I(u+1) - I(u-1)) / 2.
    cv::Sobel(blurred, du, CV_32F, 1, 0, 1, 0.5, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(blurred, dv, CV_32F, 0, 1, 1, 0.5, 0.0, cv::BORDER_REPLICATE);
    current_levels.push_back(blurred);
    gradient_u.push_back(du);
    gradient_v.push_back(dv);
  }
}

namespace {
PlaneRegistrationResult ResultOf(const Pose& pose, double correlation, double overlap) {
  PlaneRegistrationResult result;
  result.correlation = correlation;
  result.overlap = overlap;
  result.current_T_desired.linear() = pose.rotation;
  result.current_T_desired.translation() = pose.translation;
  return result;
}
}  // namespace

PlaneRegistrationResult PlaneRegistration::Refine(const GrayImage& current,
                                                  const Eigen::Isometry3d& guess) {
  Impl& im = *impl_;
  im.PrepareCurrent(current);
  Pose pose;
  pose.rotation = guess.linear();
  pose.translation = guess.translation();
  double overlap = 0.0;
  const double correlation = im.Refine(pose, overlap);
  return ResultOf(pose, correlation, overlap);
}

PlaneRegistrationResult PlaneRegistration::Register(const GrayImage& current) {
  Impl& im = *impl_;
  im.PrepareCurrent(current);
  PlaneRegistrationResult best;
  // The start itself first: a camera that is already near its goal needs no search.
  {
    Pose start;
    double overlap = 0.0;
    const double correlation = im.Refine(start, overlap);
    best = ResultOf(start, correlation, overlap);
    if (Confident(best)) return best;
  }
  const Eigen::Matrix3d k = ToEigen(im.k);
  const Eigen::Matrix3d k_inverse = ToEigen(im.k_inverse);
  // The grid, then, if none of its hypotheses refines to a confident registration, the tilts
  // between its points: at 35–46° of tilt with little more than half of I* in view, a tilt 3.5° off
  // leaves the similarity too far from the view for phase correlation to find it. Then the grid's
  // tilts with the spectra's lower peaks: a few round details give nearly round spectra.
  // On an I* of sparse detail a confident refinement can be wrong: every pass runs, each refining
  // more hypotheses, and the best of them all wins.
  const bool end_when_confident = !im.sparse_detail;
  const int candidates = im.sparse_detail ? kSparseRefinedCandidates : kRefinedCandidates;
  for (const Impl::Pass pass : {Impl::Pass::kGrid, Impl::Pass::kFiner, Impl::Pass::kRotations}) {
    const auto hypotheses = im.Search(pass);
    const int refined = std::min<int>(candidates, static_cast<int>(hypotheses.size()));
    for (int h = 0; h < refined; ++h) {
      if (hypotheses[h].first <= -1.0) break;  // no overlap
      // The hypothesis refined, then its mirror (refined too): the refinement sharpens the tilt the
      // mirror is made from.
      Pose pose = PoseOfHomography(k_inverse * ToEigen(hypotheses[h].second) * k, im.depth);
      for (int mirror = 0; mirror < 2; ++mirror) {
        if (mirror == 1) pose = MirroredTilt(pose, im.depth);
        double overlap = 0.0;
        const double correlation = im.Refine(pose, overlap);
        if (Rank(correlation, overlap, im.sparse_detail) >
            Rank(best.correlation, best.overlap, im.sparse_detail))
          best = ResultOf(pose, correlation, overlap);
        if (correlation <= -1.0) break;
      }
      if (end_when_confident && Confident(best)) break;
    }
    if (end_when_confident && Confident(best)) break;
  }
  best.searched = true;
  return best;
}

}  // namespace pvsim::vision
