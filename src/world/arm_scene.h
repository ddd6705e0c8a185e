// A scene's text with its arm swapped for another MJCF (an arm written by `pvsim import-urdf`).
#pragma once

#include <string>
#include <vector>

namespace pvsim::world {

/// The scene's text rewritten for another arm, to be loaded as if it lay in the arm's folder.
struct ArmScene {
  std::string text;  // the scene with its one <include> naming the arm file, without <keyframe>
  std::vector<double> home_qpos;  // the qpos of the scene's `home` key (empty without one)
};

/// Replaces the one `<include file=.../>` of `scene_text` (the scene's own arm) by an include of
/// `arm_file_name` and removes the `<keyframe>` section (its `home` key is returned apart: the
/// world uses it only when it fits the new arm). XML comments are skipped.
/// @throws InputError (`spec_file`, field `arm`) when the scene does not include exactly one file.
ArmScene ComposeArmScene(const std::string& scene_text, const std::string& arm_file_name,
                         const std::string& scene_path, const std::string& spec_file);

/// A file an MJCF text names for MuJoCo to read.
struct ModelFile {
  std::string path;     // as written, joined to <compiler> meshdir or texturedir for an asset
  bool include = false;  // an <include>d MJCF, which names files of its own
};

/// The files `mjcf_text` names: the `file` of each <include>, and of each <mesh>, <hfield>, <skin>
/// and <texture> (with a cube texture's six `file*` sides), an asset's joined to the text's
/// <compiler> meshdir or texturedir, else to `asset_dir` (that of the file including it). XML
/// comments are skipped. MuJoCo reads every path relative to the main file's folder.
std::vector<ModelFile> ModelFiles(const std::string& mjcf_text, const std::string& mesh_dir = "",
                                  const std::string& texture_dir = "");

}  // namespace pvsim::world
