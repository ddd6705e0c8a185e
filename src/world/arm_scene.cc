// Swapping a scene's arm in its text: the one include replaced, the keyframe section taken out.
#include "world/arm_scene.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <sstream>

#include "core/errors.h"

namespace pvsim::world {
namespace {

/// `text` with every XML comment blanked out (same length), so that searches skip them.
std::string WithoutComments(const std::string& text) {
  std::string plain = text;
  for (size_t at = plain.find("<!--"); at != std::string::npos; at = plain.find("<!--", at)) {
    const size_t end = plain.find("-->", at + 4);
    const size_t stop = end == std::string::npos ? plain.size() : end + 3;
    for (size_t i = at; i < stop; ++i) plain[i] = ' ';
    at = stop;
  }
  return plain;
}

/// Position of the next element named `name` (`<name` then a space, `/` or `>`) from `from`.
size_t FindElement(const std::string& plain, const std::string& name, size_t from) {
  const std::string open = "<" + name;
  for (size_t at = plain.find(open, from); at != std::string::npos; at = plain.find(open, at + 1)) {
    const char next = at + open.size() < plain.size() ? plain[at + open.size()] : '\0';
    if (next == ' ' || next == '/' || next == '>' || next == '\t' || next == '\n' || next == '\r')
      return at;
  }
  return std::string::npos;
}

/// The value of attribute `name` inside the tag text `tag`, or empty.
std::string Attribute(const std::string& tag, const std::string& name) {
  const std::string key = name + "=";
  for (size_t at = tag.find(key); at != std::string::npos; at = tag.find(key, at + 1)) {
    if (at == 0 || !std::isspace(static_cast<unsigned char>(tag[at - 1]))) continue;
    const size_t begin = at + key.size();
    if (begin >= tag.size() || (tag[begin] != '"' && tag[begin] != '\'')) continue;
    const size_t end = tag.find(tag[begin], begin + 1);
    if (end != std::string::npos) return tag.substr(begin + 1, end - begin - 1);
  }
  return "";
}

}  // namespace

ArmScene ComposeArmScene(const std::string& scene_text, const std::string& arm_file_name,
                         const std::string& scene_path, const std::string& spec_file) {
  const std::string plain = WithoutComments(scene_text);
  std::vector<size_t> includes;
  for (size_t at = FindElement(plain, "include", 0); at != std::string::npos;
       at = FindElement(plain, "include", at + 1)) {
    includes.push_back(at);
  }
  if (includes.size() != 1) {
    throw InputError(spec_file, "arm",
                     "the scene " + scene_path +
                         " must include its arm with exactly one <include file=\"...\"/>, which "
                         "`arm` replaces; it has " +
                         std::to_string(includes.size()));
  }
  const size_t include_end = plain.find('>', includes[0]);
  if (include_end == std::string::npos) {
    throw InputError(spec_file, "arm", "the scene " + scene_path + ": unterminated <include>");
  }
  ArmScene scene;
  struct Edit {
    size_t begin;
    size_t end;
    std::string text;
  };
  std::vector<Edit> edits = {
      {includes[0], include_end + 1, "<include file=\"" + arm_file_name + "\"/>"}};
  const size_t keyframe = FindElement(plain, "keyframe", 0);
  if (keyframe != std::string::npos) {
    const size_t open_end = plain.find('>', keyframe);
    size_t end = std::string::npos;
    if (open_end != std::string::npos && plain[open_end - 1] == '/') {
      end = open_end + 1;
    } else if (open_end != std::string::npos) {
      const size_t close = plain.find("</keyframe>", open_end);
      if (close != std::string::npos) end = close + std::strlen("</keyframe>");
    }
    if (end == std::string::npos) {
      throw InputError(spec_file, "arm", "the scene " + scene_path + ": unterminated <keyframe>");
    }
    for (size_t key = FindElement(plain, "key", keyframe); key != std::string::npos && key < end;
         key = FindElement(plain, "key", key + 1)) {
      const std::string tag = plain.substr(key, plain.find('>', key) - key);
      if (Attribute(tag, "name") != "home") continue;
      std::istringstream values(Attribute(tag, "qpos"));
      for (double value; values >> value;) scene.home_qpos.push_back(value);
    }
    edits.push_back({keyframe, end, ""});
  }
  // Applied from the back, so that the positions of the earlier ones stay valid.
  std::sort(edits.begin(), edits.end(),
            [](const Edit& a, const Edit& b) { return a.begin > b.begin; });
  scene.text = scene_text;
  for (const Edit& edit : edits) scene.text.replace(edit.begin, edit.end - edit.begin, edit.text);
  return scene;
}

std::vector<ModelFile> ModelFiles(const std::string& mjcf_text, const std::string& mesh_dir,
                                  const std::string& texture_dir) {
  const std::string plain = WithoutComments(mjcf_text);
  const auto tag_at = [&plain](size_t at) { return plain.substr(at, plain.find('>', at) - at); };
  std::string meshes = mesh_dir;
  std::string textures = texture_dir;
  for (size_t at = FindElement(plain, "compiler", 0); at != std::string::npos;
       at = FindElement(plain, "compiler", at + 1)) {
    const std::string tag = tag_at(at);
    if (!Attribute(tag, "meshdir").empty()) meshes = Attribute(tag, "meshdir");
    if (!Attribute(tag, "texturedir").empty()) textures = Attribute(tag, "texturedir");
  }
  const auto joined = [](const std::string& dir, const std::string& file) {
    if (dir.empty() || file.front() == '/') return file;
    return dir.back() == '/' ? dir + file : dir + "/" + file;
  };
  std::vector<ModelFile> files;
  struct Kind {
    const char* element;
    const std::string& dir;
  };
  const std::string none;
  const Kind kinds[] = {{"include", none}, {"mesh", meshes},      {"hfield", meshes},
                        {"skin", meshes},  {"texture", textures}};
  for (const Kind& kind : kinds) {
    const bool include = std::strcmp(kind.element, "include") == 0;
    for (size_t at = FindElement(plain, kind.element, 0); at != std::string::npos;
         at = FindElement(plain, kind.element, at + 1)) {
      const std::string tag = tag_at(at);
      for (const char* attribute : {"file", "fileright", "fileleft", "fileup", "filedown",
                                    "filefront", "fileback"}) {
        const std::string file = Attribute(tag, attribute);
        if (!file.empty()) files.push_back({include ? file : joined(kind.dir, file), include});
      }
    }
  }
  return files;
}

}  // namespace pvsim::world
