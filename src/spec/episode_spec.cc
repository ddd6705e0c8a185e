// Helpers of the episode spec values: subband names, light field shapes and key-by-key equality.
#include "spec/episode_spec.h"

#include <algorithm>
#include <charconv>

#include "core/errors.h"
#include "spec/spec_keys.h"

namespace pvsim {
namespace episode {

std::string Subband::name() const { return ToString(orientation) + std::to_string(level); }

std::optional<Subband> Subband::Parse(std::string_view text) {
  if (text.size() < 2) return std::nullopt;
  const std::optional<SubbandOrientation> orientation =
      ParseEnum<SubbandOrientation>(text.substr(0, 1));
  if (!orientation) return std::nullopt;
  int level = 0;
  const char* first = text.data() + 1;
  const char* last = text.data() + text.size();
  const auto [end, error] = std::from_chars(first, last, level);
  // Only the canonical spelling ("H1", not "H01" or "H+1") names a subband.
  if (error != std::errc() || end != last || level < 1 || text[1] == '0') return std::nullopt;
  return Subband{*orientation, level};
}

bool operator==(const Subband& a, const Subband& b) {
  return a.orientation == b.orientation && a.level == b.level;
}

std::vector<Subband> AllSubbands(int levels) {
  std::vector<Subband> subbands;
  if (levels < 1) return subbands;
  subbands.push_back({SubbandOrientation::kA, levels});
  for (int level = levels; level >= 1; --level) {
    for (const SubbandOrientation orientation :
         {SubbandOrientation::kH, SubbandOrientation::kV, SubbandOrientation::kD}) {
      subbands.push_back({orientation, level});
    }
  }
  return subbands;
}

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

}  // namespace episode
}  // namespace pvsim
