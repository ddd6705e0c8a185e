// URDF resources: package://, file:// and relative mesh addresses resolved to files, and mesh files
// read (or converted with Assimp) into what MuJoCo 2.2.2 loads.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pvsim::import {

/// A resource that cannot be found or used; what() is the problem alone (the importer adds the
/// URDF, the link and the file).
class ResourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where `package://NAME/...` addresses are looked up, in this order: `packages` (the first entry
/// of NAME wins), the folders of `ros_package_path`, then the nearest folder above the URDF that
/// holds a package.xml whose <name> is NAME.
struct PackageLocations {
  std::vector<std::pair<std::string, std::string>> packages;  // NAME, DIR (from --package NAME=DIR)
  std::string ros_package_path;  // colon-separated folders, as $ROS_PACKAGE_PATH; may be empty
};

/// The file that a URDF filename attribute names: package://NAME/PATH, file://PATH, an absolute
/// path, or a path relative to the URDF's folder.
/// @throws ResourceError when the scheme is unknown or the package is not found.
std::filesystem::path ResolveResource(const std::string& address,
                                      const std::filesystem::path& urdf_path,
                                      const PackageLocations& locations);

/// The package name in a package.xml's <name> element, or empty when the file has none.
std::string PackageName(const std::filesystem::path& package_xml);

/// A mesh as MuJoCo 2.2.2 will read it.
struct MeshFile {
  std::string extension;  // ".stl" (binary) or ".obj"
  std::string bytes;      // the file's content
  long triangles = 0;     // faces in the mesh, > 0
};

/// Reads a mesh file for MuJoCo: binary STL and triangle-only OBJ are kept byte for byte; ASCII
/// STL, OBJ with polygons and COLLADA (.dae) are converted with Assimp into binary STL. COLLADA's
/// node transforms and <unit> are applied and its <up_axis> ignored, as ROS tools do (the vertices
/// are in the link frame).
/// @throws ResourceError when the file is missing, unreadable, empty, of another format, or has no
/// triangles.
MeshFile ReadMeshForMujoco(const std::filesystem::path& path);

}  // namespace pvsim::import
