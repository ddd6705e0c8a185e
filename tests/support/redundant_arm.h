// Test helper: the 7-joint Panda-like test arm, imported into a temporary folder, in the
// repository's scene in place of the UR10e.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "import/urdf_import.h"
#include "support/scene.h"
#include "world/world.h"

namespace pvsim::testing {

/// tests/data/urdf/panda_like.urdf (Franka Panda kinematics and limits) imported with the default
/// options; the folder is removed with the object.
class PandaLikeArm {
 public:
  PandaLikeArm()
      : folder_(
            std::filesystem::temp_directory_path() /
            ("pvsim_panda_like_" + std::to_string(::getpid()) + "_" + std::to_string(count_++))) {
    std::filesystem::create_directories(folder_);
    import::UrdfImportOptions options;
    options.tool_link = "tool0";
    import::WriteImportedArm(
        import::ImportUrdf(SourcePath("tests/data/urdf/panda_like.urdf"), options), mjcf());
  }
  ~PandaLikeArm() {
    std::error_code ignored;
    std::filesystem::remove_all(folder_, ignored);
  }
  PandaLikeArm(const PandaLikeArm&) = delete;
  PandaLikeArm& operator=(const PandaLikeArm&) = delete;

  /// The imported MJCF.
  std::string mjcf() const { return (folder_ / "panda_like.xml").string(); }

  /// `options` with the scene's arm replaced by this one.
  world::WorldOptions In(world::WorldOptions options) const {
    options.arm_path = mjcf();
    return options;
  }

 private:
  static inline int count_ = 0;
  std::filesystem::path folder_;
};

}  // namespace pvsim::testing
