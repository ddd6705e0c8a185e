// The PSF's blur and the luma: the same loops for the baseline x86-64 (two doubles a vector),
// AVX2 (four) and AVX-512 (eight). Built with -ffp-contract=off (CMakeLists.txt): a fused
// multiply-add would round differently, and the image must not depend on the machine.
#include "render/psf.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <memory>

#include "core/errors.h"

namespace pvsim::render {
namespace {

// Reflects an index into [0, n) about the edge samples (…, 2, 1, 0, 1, 2, …), as OpenCV's default
// border.
int Reflect(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
  return i;
}

// GCC vector types of `lanes` doubles and of as many 32-bit integers. Each width is spelt out: GCC
// 12 takes a vector_size that depends on a template parameter for the element type alone when it
// reads the template (subscripts and __builtin_convertvector then fail).
template <int lanes>
struct VectorTypes;
template <>
struct VectorTypes<2> {
  using Doubles = double __attribute__((vector_size(16)));
  using Ints = std::int32_t __attribute__((vector_size(8)));
};
template <>
struct VectorTypes<4> {
  using Doubles = double __attribute__((vector_size(32)));
  using Ints = std::int32_t __attribute__((vector_size(16)));
};
template <>
struct VectorTypes<8> {
  using Doubles = double __attribute__((vector_size(64)));
  using Ints = std::int32_t __attribute__((vector_size(32)));
};

// Every function here is inlined into one of the three blurs, which sets its instructions: no
// vector crosses a call, so the ABI note on passing AVX vectors does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

// Sums `count` pixels of output at `out` from the 2·radius + 1 rows `in[i]` (i = -radius…radius)
// that the taps multiply, kBlock vectors of `lanes` pixels at a time.
template <int lanes>
inline __attribute__((always_inline)) void SumTaps(const double* kernel, int radius,
                                                   const double* const* in, int count,
                                                   double* out) {
  using Vector = typename VectorTypes<lanes>::Doubles;
  // Vectors summed at once: 32 pixels with AVX2 and AVX-512, 16 with SSE2; the sums stay in
  // registers.
  constexpr int kBlock = lanes == 8 ? 4 : 8;
  constexpr int kBlockPixels = kBlock * lanes;
  int u = 0;
  for (; u + kBlockPixels <= count; u += kBlockPixels) {
    Vector sums[kBlock] = {};
    for (int i = -radius; i <= radius; ++i) {
      const Vector tap = Vector{} + kernel[i];
      const double* source = in[i] + u;
      for (int b = 0; b < kBlock; ++b) {
        Vector samples;
        std::memcpy(&samples, source + static_cast<std::ptrdiff_t>(b) * lanes, sizeof(samples));
        sums[b] += tap * samples;
      }
    }
    std::memcpy(out + u, sums, sizeof(sums));
  }
  for (; u + lanes <= count; u += lanes) {
    Vector sum = {};
    for (int i = -radius; i <= radius; ++i) {
      Vector samples;
      std::memcpy(&samples, in[i] + u, sizeof(samples));
      sum += (Vector{} + kernel[i]) * samples;
    }
    std::memcpy(out + u, &sum, sizeof(sum));
  }
  for (; u < count; ++u) {
    double sum = 0.0;
    for (int i = -radius; i <= radius; ++i) sum += kernel[i] * in[i][u];
    out[u] = sum;
  }
}

// The gray level of each pixel of one 8-bit RGBA row (ITU-R BT.601 luma).
inline __attribute__((always_inline)) void LumaRow(const std::uint8_t* rgba, int width,
                                                   double* gray) {
  for (std::ptrdiff_t u = 0; u < width; ++u)
    gray[u] = 0.299 * rgba[4 * u] + 0.587 * rgba[4 * u + 1] + 0.114 * rgba[4 * u + 2];
}

// The integers of a vector as doubles. GCC lowers __builtin_convertvector of eight to two halves
// of four; AVX-512's one instruction is a tenth faster for the blur. (GCC 12 warns that
// _mm512_cvtepi32_pd's undefined source is uninitialised; the masked form with every lane set
// converts the same without one.)
inline VectorTypes<2>::Doubles ToDoubles(VectorTypes<2>::Ints ints) {
  return __builtin_convertvector(ints, VectorTypes<2>::Doubles);
}
__attribute__((target("avx2"))) inline VectorTypes<4>::Doubles ToDoubles(
    VectorTypes<4>::Ints ints) {
  return _mm256_cvtepi32_pd(reinterpret_cast<__m128i>(ints));
}
__attribute__((target("avx512f"))) inline VectorTypes<8>::Doubles ToDoubles(
    VectorTypes<8>::Ints ints) {
  return _mm512_maskz_cvtepi32_pd(0xff, reinterpret_cast<__m256i>(ints));
}

// LumaRow `lanes` pixels at a time: R, G and B of each 32-bit RGBA pixel masked out into 32-bit
// lanes, converted and weighted as LumaRow does, so the same bits.
template <int lanes>
inline __attribute__((always_inline)) void LumaRowVector(const std::uint8_t* rgba, int width,
                                                         double* gray) {
  using Ints = typename VectorTypes<lanes>::Ints;
  using Doubles = typename VectorTypes<lanes>::Doubles;
  int u = 0;
  for (; u + lanes <= width; u += lanes) {
    Ints pixels;
    std::memcpy(&pixels, rgba + static_cast<std::ptrdiff_t>(4) * u, sizeof(pixels));
    const Ints red = pixels & 0xff;
    const Ints green = (pixels >> 8) & 0xff;
    const Ints blue = (pixels >> 16) & 0xff;
    const Doubles sum = 0.299 * ToDoubles(red) + 0.587 * ToDoubles(green) + 0.114 * ToDoubles(blue);
    std::memcpy(gray + u, &sum, sizeof(sum));
  }
  LumaRow(rgba + static_cast<std::ptrdiff_t>(4) * u, width - u, gray + u);
}

#pragma GCC diagnostic pop

// Doubles from one row of the blur's ring to the next: whole 64-byte lines, so that with `scratch`
// on a line boundary (GaussianPsf::Blur) the column taps load whole lines (a fifth faster than
// split ones).
inline int RingStride(int width) { return (width + 7) / 8 * 8; }

// The doubles BlurSeparable uses of its scratch: the ring of 2·radius + 1 rows and the padded row.
std::size_t ScratchDoubles(int radius, int width) {
  return static_cast<std::size_t>(2 * radius + 1) * RingStride(width) + width +
         static_cast<std::size_t>(2) * radius;
}

// The PSF's separable Gaussian into `image`; `kernel` points at the centre tap of 2·radius + 1.
// The source rows are the luma of the bottom-up 8-bit RGBA GL rows `rgba`, or, when rgba is null,
// `image`'s own rows, which the blurred ones replace. One pass down the image: each source row is
// padded with its reflected columns, blurred along the row into a ring of 2·radius + 1 rows in
// `scratch` (then the padded row), and each output row sums its column taps from the ring while it
// is still in cache. Every pixel's sum starts at 0 and adds the taps in order, whatever the vector
// width, so that every machine gives the same bits; the sums stay in registers through the taps.
template <int lanes>
inline __attribute__((always_inline)) void BlurSeparable(const double* kernel, int radius,
                                                         int width, int height,
                                                         const std::uint8_t* rgba, double* image,
                                                         double* scratch) {
  const int slots = 2 * radius + 1;
  const std::ptrdiff_t stride = RingStride(width);
  const auto ring_row = [scratch, stride, slots](int row) {
    return scratch + stride * (row % slots);
  };
  // Column u of the source row at padded[radius + u], u = -radius … width + radius - 1, so that
  // every pixel of the row, the end ones too, takes its taps from one contiguous row.
  double* padded = scratch + stride * slots;
  double* source = padded + radius;
  int reflected[2 * GaussianPsf::kMaxRadius];  // the source columns of the padding, left then right
  for (int i = 0; i < radius; ++i) {
    reflected[i] = Reflect(i - radius, width);
    reflected[radius + i] = Reflect(width + i, width);
  }
  const std::size_t rgba_row_bytes = static_cast<std::size_t>(4) * width;
  const double* taps_in[2 * GaussianPsf::kMaxRadius + 1];
  const double** in_of_tap = taps_in + GaussianPsf::kMaxRadius;
  int next_source = 0;
  for (int row = 0; row < height; ++row) {
    // Every row that the column taps of `row` reach, reflected or not, lies within radius of it.
    for (; next_source <= std::min(height - 1, row + radius); ++next_source) {
      if (rgba) {
        const std::uint8_t* rgba_row = rgba + rgba_row_bytes * (height - 1 - next_source);
        LumaRowVector<lanes>(rgba_row, width, source);
      } else {
        std::memcpy(source, image + static_cast<std::ptrdiff_t>(width) * next_source,
                    sizeof(double) * width);
      }
      for (int i = 0; i < radius; ++i) {
        padded[i] = source[reflected[i]];
        source[width + i] = source[reflected[radius + i]];
      }
      for (int i = -radius; i <= radius; ++i) in_of_tap[i] = source + i;
      SumTaps<lanes>(kernel, radius, in_of_tap, width, ring_row(next_source));
    }
    for (int i = -radius; i <= radius; ++i) in_of_tap[i] = ring_row(Reflect(row + i, height));
    SumTaps<lanes>(kernel, radius, in_of_tap, width,
                   image + static_cast<std::ptrdiff_t>(width) * row);
  }
}

void BlurSeparableBaseline(const double* kernel, int radius, int width, int height,
                           const std::uint8_t* rgba, double* image, double* scratch) {
  BlurSeparable<2>(kernel, radius, width, height, rgba, image, scratch);
}
__attribute__((target("avx2"))) void BlurSeparableAvx2(const double* kernel, int radius, int width,
                                                       int height, const std::uint8_t* rgba,
                                                       double* image, double* scratch) {
  BlurSeparable<4>(kernel, radius, width, height, rgba, image, scratch);
}
__attribute__((target("avx512f"))) void BlurSeparableAvx512(const double* kernel, int radius,
                                                            int width, int height,
                                                            const std::uint8_t* rgba, double* image,
                                                            double* scratch) {
  BlurSeparable<8>(kernel, radius, width, height, rgba, image, scratch);
}

using BlurFunction = void (*)(const double* kernel, int radius, int width, int height,
                              const std::uint8_t* rgba, double* image, double* scratch);

BlurFunction BlurFor(VectorInstructions instructions) {
  switch (instructions) {
    case VectorInstructions::kAvx512:
      return BlurSeparableAvx512;
    case VectorInstructions::kAvx2:
      return BlurSeparableAvx2;
    case VectorInstructions::kBaseline:
      break;
  }
  return BlurSeparableBaseline;
}

}  // namespace

bool Supports(VectorInstructions instructions) {
  switch (instructions) {
    case VectorInstructions::kAvx512:
      return __builtin_cpu_supports("avx512f");
    case VectorInstructions::kAvx2:
      return __builtin_cpu_supports("avx2");
    case VectorInstructions::kBaseline:
      break;
  }
  return true;
}

VectorInstructions BestVectorInstructions() {
  static const VectorInstructions best =
      Supports(VectorInstructions::kAvx512) ? VectorInstructions::kAvx512
      : Supports(VectorInstructions::kAvx2) ? VectorInstructions::kAvx2
                                            : VectorInstructions::kBaseline;
  return best;
}

void LumaOfRgbaRows(const std::uint8_t* rgba_bottom_up, int width, int height, double* gray) {
  const std::size_t row_bytes = static_cast<std::size_t>(4) * width;
  for (int row = 0; row < height; ++row) {
    LumaRow(rgba_bottom_up + row_bytes * (height - 1 - row), width,
            gray + static_cast<std::ptrdiff_t>(width) * row);
  }
}

GaussianPsf::GaussianPsf(VectorInstructions instructions) : instructions_(instructions) {
  PVSIM_THROW_UNLESS(Supports(instructions), "this CPU lacks the blur's vector instructions",
                     static_cast<int>(instructions));
}

void GaussianPsf::Prepare(double sigma_px, int max_width) {
  PVSIM_THROW_UNLESS(sigma_px > 0.0 && max_width > 0, sigma_px, max_width);
  // Before the conversion to int, which a huge sigma would overflow.
  PVSIM_THROW_UNLESS(std::ceil(3.0 * sigma_px) <= kMaxRadius, "PSF sigma too large", sigma_px);
  const int radius = static_cast<int>(std::ceil(3.0 * sigma_px));
  if (sigma_px != sigma_px_) {
    kernel_.assign(2 * radius + 1, 0.0);
    double total = 0.0;
    for (int i = -radius; i <= radius; ++i) {
      kernel_[i + radius] = std::exp(-0.5 * i * i / (sigma_px * sigma_px));
      total += kernel_[i + radius];
    }
    for (double& tap : kernel_) tap /= total;
    sigma_px_ = sigma_px;
  }
  max_width_ = std::max(max_width_, max_width);
  // Seven more doubles at most bring the start to a 64-byte line (Blur).
  const std::size_t doubles = ScratchDoubles(radius, max_width_) + 7;
  if (scratch_.size() < doubles) scratch_.assign(doubles, 0.0);
}

void GaussianPsf::BlurLuma(const std::uint8_t* rgba_bottom_up, int width, int height,
                           double* image) {
  PVSIM_THROW_UNLESS(rgba_bottom_up != nullptr, "no RGBA rows");
  Blur(rgba_bottom_up, width, height, image);
}

void GaussianPsf::BlurInPlace(double* image, int width, int height) {
  Blur(nullptr, width, height, image);
}

void GaussianPsf::Blur(const std::uint8_t* rgba_bottom_up, int width, int height, double* image) {
  PVSIM_THROW_UNLESS(sigma_px_ > 0.0, "GaussianPsf::Prepare was not called");
  PVSIM_THROW_UNLESS(width > 0 && height > 0 && width <= max_width_, width, height, max_width_);
  const int radius = static_cast<int>(kernel_.size() / 2);
  void* scratch = scratch_.data();
  std::size_t space = scratch_.size() * sizeof(double);
  PVSIM_THROW_UNLESS(std::align(64, ScratchDoubles(radius, width) * sizeof(double), scratch, space),
                     "PSF scratch too small", scratch_.size(), width);
  BlurFor(instructions_)(kernel_.data() + radius, radius, width, height, rgba_bottom_up, image,
                         static_cast<double*>(scratch));
}

}  // namespace pvsim::render
