// Fuzz target of the URDF importer: a URDF (tool link "tool0") and two mesh files it may refer to
// (mesh.stl, mesh.dae); a refusal must be one line naming the URDF or a mesh, and an accepted
// arm's MJCF must compile in MuJoCo.
#include <mujoco/mujoco.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "import/urdf_import.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const pvsim::fuzz::ScratchFolder scratch;
  if (size > (1 << 20)) return -1;
  const std::vector<std::string> parts = pvsim::fuzz::SplitParts(data, size, 3);
  scratch.Reset();
  const std::string urdf = scratch.Write("arm.urdf", parts[0]);
  const std::string stl = scratch.Write("mesh.stl", parts[1]);
  const std::string dae = scratch.Write("mesh.dae", parts[2]);
  pvsim::import::UrdfImportOptions options;
  options.tool_link = "tool0";
  options.mesh_directory = "arm_meshes";
  pvsim::import::ImportedArm arm;
  try {
    arm = pvsim::import::ImportUrdf(urdf, options);
  } catch (const pvsim::InputError& error) {
    pvsim::fuzz::CheckRefusal(error, {urdf, stl, dae, "command line"});
    return 0;
  } catch (const std::exception& error) {
    pvsim::fuzz::Unexpected("urdf", error);
  }
  const std::string mjcf = (scratch.root() / "out" / "arm.xml").string();
  std::filesystem::create_directories(scratch.root() / "out");
  try {
    pvsim::import::WriteImportedArm(arm, mjcf);
  } catch (const std::exception& error) {
    pvsim::fuzz::Unexpected("urdf write", error);
  }
  char problem[1000] = "";
  mjModel* model = mj_loadXML(mjcf.c_str(), nullptr, problem, sizeof problem);
  if (!model) {
    std::fprintf(stderr, "pvsim fuzz (urdf): the imported MJCF does not compile: %s\n", problem);
    std::abort();
  }
  mj_deleteModel(model);
  return 0;
}
