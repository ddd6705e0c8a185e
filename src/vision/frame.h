// Frame: a view of one camera image (gray levels, optional metric depth) with the camera's
// intrinsics.
#pragma once

#include "core/types.h"

namespace pvsim::vision {

/// A non-owning view of one rendered camera image: gray levels in [0, 255], optional per-pixel
/// depth (m).
struct Frame {
  const GrayImage* gray = nullptr;    // H×W gray levels, row 0 at the top; required
  const DepthImage* depth = nullptr;  // H×W metric depth along the optical axis (m); may be null
  Intrinsics intrinsics;              // of the camera that took the image (px)
};

}  // namespace pvsim::vision
