// `pvsim render SPEC --pose desired|start --out IMG.png [--depth DEPTH.exr] [--view CAMERA]`: one
// wrist-camera image, or the view of another scene camera with the arm at that pose.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "cli/commands.h"
#include "core/atomic_file.h"
#include "core/errors.h"
#include "episode/scenario.h"
#include "outputs/image_encoding.h"
#include "render/renderer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"

namespace pvsim::cli {
namespace {

struct RenderArguments {
  std::string spec_path;
  std::vector<std::string> sets;
  std::string pose = "desired";
  std::string out;
  std::string depth_out;
  std::string view;  // a scene camera to render instead of the servo's; empty: the servo's
};

int RunRender(const RenderArguments& arguments, const CommandContext& context) {
  const spec::EpisodeSpec spec =
      spec::LoadSpec(arguments.spec_path, arguments.sets, context.data_dir);
  const world::World world(spec::MakeWorldOptions(spec));
  int camera_id = world.camera_id();
  if (!arguments.view.empty()) {
    camera_id = mj_name2id(world.model(), mjOBJ_CAMERA, arguments.view.c_str());
    if (camera_id < 0) {
      throw InputError("command line", "--view",
                       "no camera '" + arguments.view + "' in the scene " + spec.scene);
    }
  }
  world::WorldState state(world);
  episode::Scenario scenario = episode::SolveScenarioPoses(spec, world, state);
  try {
    episode::RequireReachable(spec, scenario);
    episode::TakeStartInDesiredPosture(spec, world, scenario);  // where the episode starts
  } catch (const InputError& unreachable) {
    // The picture of the arm where the IK left it is the one that shows why.
    std::fprintf(stderr, "pvsim render: warning: %s; drawn at the joints the IK ended at\n",
                 unreachable.what());
  }
  state.SetJointPositions(world, arguments.pose == "start" ? scenario.start.q : scenario.desired.q);

  render::Renderer renderer(world.model());
  render::RenderedImages images(world.intrinsics().width, world.intrinsics().height);
  render::RenderRequest request;
  request.depth = !arguments.depth_out.empty();
  // The servo's camera as the servo sees it, its optics' blur included; another view is a
  // pinhole.
  request.psf_sigma_px = arguments.view.empty() ? spec.camera.psf_sigma_px : 0.0;
  renderer.Render(world.model(), state.data(), camera_id, request, images);

  cv::Mat gray(images.height, images.width, CV_64F, images.gray.data());
  cv::Mat gray8;
  gray.convertTo(gray8, CV_8U);  // rounds to nearest
  // Both encoded, then written together: a bad --depth must not leave a new --out behind.
  std::vector<OutputFile> files = {
      {arguments.out, outputs::EncodeImage(arguments.out, gray8, "--out"), "--out"}};
  if (!arguments.depth_out.empty()) {
    cv::Mat depth64(images.height, images.width, CV_64F, images.depth.data());
    cv::Mat depth32;
    depth64.convertTo(depth32, CV_32F);
    files.push_back({arguments.depth_out,
                     outputs::EncodeImage(arguments.depth_out, depth32, "--depth"), "--depth"});
  }
  WriteFilesAtomically(files);
  std::printf("wrote %s (%s pose, %d×%d)\n", arguments.out.c_str(), arguments.pose.c_str(),
              images.width, images.height);
  if (!arguments.depth_out.empty()) {
    std::printf("wrote %s (metric depth, m)\n", arguments.depth_out.c_str());
  }
  return 0;
}

}  // namespace

void AddRenderCommand(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<RenderArguments>();
  CLI::App* command = app.add_subcommand(
      "render", "Render the wrist camera (or another scene camera) at the desired or start pose");
  command->add_option("spec", arguments->spec_path, "Episode spec (YAML)")->required();
  command->add_option("--pose", arguments->pose, "desired or start")
      ->check(CLI::IsMember({"desired", "start"}));
  command->add_option("--out", arguments->out, "Gray image to write (PNG)")->required();
  command->add_option("--depth", arguments->depth_out, "Metric depth to write (EXR, float, m)");
  command->add_option("--set", arguments->sets, "Override a spec key: key=value (YAML value)");
  command->add_option("--view", arguments->view,
                      "Render this scene camera (e.g. outside) instead of the servo's, the arm "
                      "posed for the servo's camera");
  command->callback([arguments, &context] { context.exit_code = RunRender(*arguments, context); });
}

}  // namespace pvsim::cli
