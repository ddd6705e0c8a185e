// Helpers of the episode spec values: the light fields' kinds, a key's source file, and key-by-key
// equality.
#include "spec/episode_spec.h"

#include <algorithm>

#include "core/errors.h"
#include "spec/spec_keys.h"

namespace pvsim {
namespace spec {

bool IsBooleanLightField(LightField field) {
  return field == LightField::kActive || field == LightField::kCastShadow;
}

bool IsColourLightField(LightField field) {
  return field == LightField::kDiffuse || field == LightField::kAmbient ||
         field == LightField::kSpecular;
}

bool operator==(const SweepController& a, const SweepController& b) {
  return a.name == b.name && a.set == b.set;
}

std::string SpecSource::FileOf(std::string_view field) const {
  return FileOfField(files, field, label());
}

bool operator==(const EpisodeSpec& a, const EpisodeSpec& b) {
  const std::vector<internal::KeyRow>& table = internal::KeyTable();
  return std::all_of(table.begin(), table.end(),
                     [&](const internal::KeyRow& row) { return row.equal(a, b); });
}

}  // namespace spec
}  // namespace pvsim
