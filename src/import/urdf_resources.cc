// URDF resources: package lookup (--package, ROS_PACKAGE_PATH, package.xml above the URDF) and
// mesh reading or Assimp conversion for MuJoCo.
#include "import/urdf_resources.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/child_process.h"

namespace pvsim::import {
namespace {

namespace fs = std::filesystem;

constexpr char kPackageScheme[] = "package://";
constexpr char kFileScheme[] = "file://";
constexpr std::uintmax_t kMaxPackageXmlBytes = 1 << 20;
constexpr std::uintmax_t kMaxMeshBytes =
    256u << 20;                          // far above any arm's mesh, below a stray disk image
constexpr int kRosPackagePathDepth = 4;  // folder levels searched below each ROS_PACKAGE_PATH entry
/// The longest Assimp may take over one mesh; an arm's meshes convert in well under a second.
constexpr int kMaxConversionSeconds = 20;
// The conversion child's address space: Assimp 5.2 asks for gigabytes on some malformed files
// (4.8 GB in one allocation for a 14 kB COLLADA file, found by fuzzing) or grows without end
// while it loops; a well-formed mesh of kMaxMeshBytes needs far less.
constexpr std::uint64_t kMaxConversionBytes = std::uint64_t{4} << 30;
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kLimitConversionMemory = false;  // ASan's shadow alone exceeds any such limit
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kLimitConversionMemory = false;
#else
constexpr bool kLimitConversionMemory = true;
#endif
#else
constexpr bool kLimitConversionMemory = true;
#endif

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

std::string Lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

bool IsPackageNamed(const fs::path& folder, const std::string& name) {
  std::error_code error;
  const fs::path manifest = folder / "package.xml";
  return fs::is_regular_file(manifest, error) && PackageName(manifest) == name;
}

/// The folder at or below `folder` (at most `depth` levels down, hidden folders skipped) whose
/// package.xml names `name`, or empty.
fs::path FindPackageBelow(const fs::path& folder, const std::string& name, int depth) {
  if (IsPackageNamed(folder, name)) return folder;
  if (depth == 0) return {};
  std::error_code error;
  fs::directory_iterator entries(folder, fs::directory_options::skip_permission_denied, error);
  if (error) return {};
  std::vector<fs::path> children;
  for (const fs::directory_entry& entry : entries) {
    const std::string leaf = entry.path().filename().string();
    if (!leaf.empty() && leaf[0] != '.' && entry.is_directory(error)) {
      children.push_back(entry.path());
    }
  }
  std::sort(children.begin(), children.end());  // deterministic whatever the file system's order
  for (const fs::path& child : children) {
    fs::path found = FindPackageBelow(child, name, depth - 1);
    if (!found.empty()) return found;
  }
  return {};
}

fs::path FindPackage(const std::string& name, const fs::path& urdf_path,
                     const PackageLocations& locations) {
  for (const auto& [package, folder] : locations.packages) {
    if (package == name) return folder;
  }
  std::stringstream folders(locations.ros_package_path);
  for (std::string folder; std::getline(folders, folder, ':');) {
    if (folder.empty()) continue;
    fs::path found = FindPackageBelow(folder, name, kRosPackagePathDepth);
    if (!found.empty()) return found;
  }
  std::error_code error;
  fs::path folder = fs::absolute(urdf_path, error).parent_path();
  for (fs::path above = folder; !above.empty(); above = above.parent_path()) {
    if (IsPackageNamed(above, name)) return above;
    if (above == above.root_path()) break;
  }
  // A package folder whose package.xml says another name (a repository renamed, a metapackage's
  // file copied): the folder above the URDF named NAME, if it holds a package.xml.
  for (; !folder.empty(); folder = folder.parent_path()) {
    if (folder.filename() == name && fs::is_regular_file(folder / "package.xml", error)) {
      return folder;
    }
    if (folder == folder.root_path()) break;
  }
  return {};
}

// Assimp turns an allocation failure (in the child, at kMaxConversionBytes) into this error text.
std::string AssimpReadProblem(const std::string& assimp_error) {
  if (assimp_error == "std::bad_alloc") {
    return "Assimp needed more than " + std::to_string(kMaxConversionBytes >> 30) +
           " GiB of memory to read it: a malformed file";
  }
  return "Assimp cannot read it: " + assimp_error;
}

std::string ReadWhole(const fs::path& path, std::uintmax_t max_bytes) {
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (error == std::errc::too_many_symbolic_link_levels) {
    throw ResourceError("a loop of symbolic links");  // it said "no such file"
  }
  if (!fs::exists(status)) throw ResourceError("no such file");
  if (!fs::is_regular_file(status)) throw ResourceError("not a regular file");
  const std::uintmax_t size = fs::file_size(path, error);
  if (error) throw ResourceError("cannot read it (" + error.message() + ")");
  if (size == 0) throw ResourceError("the file is empty");
  if (size > max_bytes) {
    throw ResourceError("the file is larger than " + std::to_string(max_bytes >> 20) + " MiB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ResourceError(std::string("cannot read it (") + std::strerror(errno) + ")");
  std::string bytes(size, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) throw ResourceError("cannot read it");
  return bytes;
}

/// True when the bytes are a binary STL (header, count, 50 bytes per triangle); `triangles` gets
/// the count.
bool IsBinaryStl(const std::string& bytes, long& triangles) {
  if (bytes.size() < 84) return false;
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, sizeof(count));
  triangles = static_cast<long>(count);
  return bytes.size() == 84 + 50 * static_cast<std::uint64_t>(count);
}

long CountTriangles(const aiScene& scene, bool& only_triangles) {
  long triangles = 0;
  only_triangles = true;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[m];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        throw ResourceError("a vertex is not finite");
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      if (mesh.mFaces[f].mNumIndices == 3) {
        ++triangles;
      } else if (mesh.mFaces[f].mNumIndices > 3) {
        only_triangles = false;
      }
    }
  }
  return triangles;
}

/// Reads the mesh with Assimp and, unless `keep_if_triangles` and the file has only triangles,
/// writes it as binary STL.
MeshFile ConvertWithAssimp(const std::string& bytes, const std::string& hint,
                           bool keep_if_triangles, const std::string& extension) {
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  if (keep_if_triangles) {
    const aiScene* as_is =
        importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0u, hint.c_str());
    if (!as_is) throw ResourceError(AssimpReadProblem(importer.GetErrorString()));
    bool only_triangles = true;
    const long triangles = CountTriangles(*as_is, only_triangles);
    if (triangles == 0 && only_triangles) throw ResourceError("the mesh has no triangles");
    // MuJoCo 2.2 reads only the first object (o or g) of an OBJ file: a file of several, which
    // Assimp reads as several meshes, is merged into one binary STL.
    if (only_triangles && as_is->mNumMeshes == 1) return MeshFile{extension, bytes, triangles};
  }
  const aiScene* scene = importer.ReadFileFromMemory(
      bytes.data(), bytes.size(),
      aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType, hint.c_str());
  if (!scene) throw ResourceError(AssimpReadProblem(importer.GetErrorString()));
  bool only_triangles = true;
  const long triangles = CountTriangles(*scene, only_triangles);
  if (triangles == 0) throw ResourceError("the mesh has no triangles");
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene, "stlb");
  if (!blob) {
    throw ResourceError(std::string("Assimp cannot convert it to STL: ") +
                        exporter.GetErrorString());
  }
  return MeshFile{".stl", std::string(static_cast<const char*>(blob->data), blob->size), triangles};
}

/// ConvertWithAssimp in a child process, so that a mesh on which Assimp never returns (Assimp 5.2
/// loops forever, allocating, on a COLLADA <p> index list holding "$0") or crashes costs at most
/// kMaxConversionSeconds and cannot take pvsim down with it. The child sends back 'K' triangles
/// '\n' extension '\n' bytes, or 'E' and the ResourceError's text.
MeshFile ConvertInChildProcess(const std::string& bytes, const std::string& hint,
                               bool keep_if_triangles, const std::string& extension) {
  ForkedChild conversion;
  if (!ForkWithPipe(conversion)) {
    throw ResourceError(std::string("cannot start the mesh conversion: ") + std::strerror(errno));
  }
  if (conversion.pid == 0) {
    if (kLimitConversionMemory) {
      const rlimit limit{kMaxConversionBytes, kMaxConversionBytes};
      ::setrlimit(RLIMIT_AS, &limit);
    }
    std::string reply;
    try {
      const MeshFile mesh = ConvertWithAssimp(bytes, hint, keep_if_triangles, extension);
      reply = "K" + std::to_string(mesh.triangles) + "\n" + mesh.extension + "\n" + mesh.bytes;
    } catch (const std::bad_alloc&) {
      reply = "E" + AssimpReadProblem("std::bad_alloc");
    } catch (const std::exception& error) {
      reply = std::string("E") + error.what();
    }
    ::_exit(WriteAll(conversion.write_fd, reply.data(), reply.size()) ? 0 : 1);
  }
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(kMaxConversionSeconds);
  std::string reply;
  bool timed_out = false;
  std::array<char, 1 << 16> buffer;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd readable{conversion.read_fd, POLLIN, 0};
    const int ready = left.count() > 0 ? ::poll(&readable, 1, static_cast<int>(left.count())) : 0;
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) timed_out = true;
    if (ready <= 0) break;
    const ssize_t got = ::read(conversion.read_fd, buffer.data(), buffer.size());
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;  // end of the reply, or the child's end closed
    reply.append(buffer.data(), static_cast<std::size_t>(got));
  }
  ::close(conversion.read_fd);
  if (timed_out) ::kill(conversion.pid, SIGKILL);
  int status = 0;
  while (::waitpid(conversion.pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    throw ResourceError("Assimp did not finish reading it within " +
                        std::to_string(kMaxConversionSeconds) +
                        " s (a malformed file; or convert it to binary STL beforehand)");
  }
  if (WIFSIGNALED(status)) {
    throw ResourceError("Assimp crashed reading it (signal " + std::to_string(WTERMSIG(status)) +
                        "): a malformed file");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || reply.empty()) {
    throw ResourceError("the mesh conversion failed without a reply");
  }
  if (reply[0] == 'E') throw ResourceError(reply.substr(1));
  const std::size_t first = reply.find('\n');
  const std::size_t second = first == std::string::npos ? first : reply.find('\n', first + 1);
  if (reply[0] != 'K' || second == std::string::npos) {
    throw ResourceError("the mesh conversion sent a malformed reply");
  }
  return MeshFile{reply.substr(first + 1, second - first - 1), reply.substr(second + 1),
                  std::stol(reply.substr(1, first - 1))};
}

}  // namespace

std::string PackageName(const fs::path& package_xml) {
  std::string text;
  try {
    text = ReadWhole(package_xml, kMaxPackageXmlBytes);
  } catch (const ResourceError&) {
    return {};
  }
  static const std::regex kName(R"(<name>\s*([^<\s]+)\s*</name>)");
  std::smatch match;
  return std::regex_search(text, match, kName) ? match[1].str() : std::string();
}

fs::path ResolveResource(const std::string& address, const fs::path& urdf_path,
                         const PackageLocations& locations) {
  if (StartsWith(address, kPackageScheme)) {
    const std::string rest = address.substr(std::strlen(kPackageScheme));
    const size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    if (name.empty() || slash == std::string::npos || slash + 1 == rest.size()) {
      throw ResourceError("expected package://NAME/PATH");
    }
    const fs::path folder = FindPackage(name, urdf_path, locations);
    if (folder.empty()) {
      throw ResourceError("package " + name + " not found (give --package " + name +
                          "=DIR, set ROS_PACKAGE_PATH, or keep the URDF inside the package, below "
                          "its package.xml)");
    }
    return folder / rest.substr(slash + 1);
  }
  fs::path path;
  if (StartsWith(address, kFileScheme)) {
    path = address.substr(std::strlen(kFileScheme));
  } else {
    const size_t scheme = address.find("://");
    if (scheme != std::string::npos) {
      throw ResourceError("unsupported address scheme " + address.substr(0, scheme + 3) +
                          " (package://, file:// and paths are)");
    }
    path = address;
  }
  if (path.empty()) throw ResourceError("empty file name");
  return path.is_absolute() ? path : urdf_path.parent_path() / path;
}

MeshFile ReadMeshForMujoco(const fs::path& path) {
  const std::string extension = Lowercase(path.extension().string());
  if (extension != ".stl" && extension != ".obj" && extension != ".dae") {
    throw ResourceError("unsupported mesh format '" + path.extension().string() +
                        "' (STL, OBJ and COLLADA .dae are)");
  }
  const std::string bytes = ReadWhole(path, kMaxMeshBytes);
  if (extension == ".stl") {
    long triangles = 0;
    if (IsBinaryStl(bytes, triangles)) {
      if (triangles == 0) throw ResourceError("the mesh has no triangles");
      return MeshFile{".stl", bytes, triangles};
    }
    if (!StartsWith(Lowercase(bytes.substr(0, 5)), "solid")) {
      throw ResourceError(
          "neither binary STL (size does not match its triangle count) nor ASCII STL");
    }
    return ConvertInChildProcess(bytes, "stl", false, ".stl");
  }
  if (extension == ".obj") return ConvertInChildProcess(bytes, "obj", true, ".obj");
  return ConvertInChildProcess(bytes, "dae", false, ".stl");
}

}  // namespace pvsim::import
