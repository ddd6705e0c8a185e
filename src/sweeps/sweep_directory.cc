// Sweep folders: the manifest check that makes reruns resume (and refuse another sweep), the
// append-only logs written one whole line per write(2), and the atomic rewrite of the result files.
#include "sweeps/sweep_directory.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/errors.h"
#include "outputs/json_integer.h"
#include "sweeps/sweep_draws.h"

namespace pvsim::sweeps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kFormat = "pvsim-sweep 1";

std::string PathIn(const std::string& dir, const char* name) {
  return (fs::path(dir) / name).string();
}

// The most a sweep's files hold: sweep.json keeps the spec (at most 1 MiB) and a few numbers; a
// trials.jsonl record is about 1.4 kB, 4.2 GB for 1 000 000 trials of three controllers.
constexpr std::uintmax_t kMaxManifestBytes = std::uintmax_t{16} << 20;
constexpr std::uintmax_t kMaxTrialLogBytes = std::uintmax_t{16} << 30;

// The whole of `path`, refused unread beyond `cap` bytes (it is held in memory, twice for
// trials.jsonl with its records).
std::string ReadText(const std::string& path, std::uintmax_t cap) {
  std::error_code error;
  if (fs::file_size(path, error) > cap) {
    throw InputError(path, "", "is larger than " + std::to_string(cap >> 20) +
                                   " MiB, more than any sweep writes");
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string ManifestJson(const SweepManifest& manifest) {
  const json document = {
      {"format", kFormat},
      {"version", manifest.version},
      {"spec_path", manifest.spec_path},
      {"seed", manifest.seed},
      {"trials", manifest.trials},
      {"shard", {{"index", manifest.shard_index}, {"count", manifest.shard_count}}},
      {"controllers", manifest.controllers},
      {"sweep",
       {{"translation_mm", {manifest.sweep.translation_mm.min, manifest.sweep.translation_mm.max}},
        {"rotation_deg", {manifest.sweep.rotation_deg.min, manifest.sweep.rotation_deg.max}},
        {"levels", manifest.sweep.levels},
        {"random_lighting", manifest.sweep.random_lighting}}},
      {"spec_yaml", manifest.spec_yaml}};
  return document.dump(2) + "\n";
}

// The spec's lines without the comments, which record where the spec came from, not what it is.
std::vector<std::string> SpecLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind('#', 0) != 0) lines.push_back(line);
  }
  return lines;
}

std::string ShardText(int index, int count) {
  return std::to_string(index) + "/" + std::to_string(count);
}

void WriteAll(int fd, const std::string& text, const std::string& path) {
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError(path, "", std::string("cannot append: ") + std::strerror(errno));
    written += static_cast<std::size_t>(n);
  }
}

// O_NOFOLLOW: a symbolic link planted in the folder must not lead a write outside it.
int OpenForAppend(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0)
    throw InputError(path, "", std::string("cannot open for appending: ") + std::strerror(errno));
  return fd;
}

// Files that the sweep opens in place (the others are replaced by rename, which never follows a
// link).
constexpr std::array<const char*, 3> kFilesWrittenInPlace = {".lock", "trials.jsonl", "trials.csv"};

// Refused before anything is opened: resizing or appending would follow a link out of the folder.
void RefuseSymlinks(const std::string& dir) {
  for (const char* name : kFilesWrittenInPlace) {
    const std::string path = PathIn(dir, name);
    std::error_code error;
    if (fs::is_symlink(fs::symlink_status(path, error))) {
      throw InputError(path, "",
                       "is a symbolic link; a sweep folder's logs must be files of its own");
    }
  }
}

// Cuts `path` to `size` bytes without following a symbolic link.
void TruncateFile(const std::string& path, std::size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOFOLLOW);
  const bool cut = fd >= 0 && ::ftruncate(fd, static_cast<off_t>(size)) == 0;
  const std::string problem = std::strerror(errno);
  if (fd >= 0) ::close(fd);
  if (!cut) throw InputError(path, "", "cannot cut the unfinished last line: " + problem);
}

std::string CsvOf(const std::vector<TrialRecord>& records) {
  std::string csv = TrialCsvHeader();
  for (const TrialRecord& record : records) csv += TrialCsvRow(record);
  return csv;
}

}  // namespace

std::string SpecDifference(const std::string& spec_yaml, const std::string& other_spec_yaml) {
  const std::vector<std::string> a = SpecLines(spec_yaml);
  const std::vector<std::string> b = SpecLines(other_spec_yaml);
  for (std::size_t i = 0; i < std::max(a.size(), b.size()); ++i) {
    const std::string x = i < a.size() ? a[i] : "(end)";
    const std::string y = i < b.size() ? b[i] : "(end)";
    if (x != y) return "line " + std::to_string(i + 1) + ": '" + x + "' vs '" + y + "'";
  }
  return "";
}

std::pair<int, int> ShardTrials(int trials, int index, int count) {
  PVSIM_THROW_UNLESS(trials >= 0 && count >= 1 && index >= 0 && index < count, trials, index,
                     count);
  const auto begin = static_cast<int>(static_cast<long long>(trials) * index / count);
  const auto end = static_cast<int>(static_cast<long long>(trials) * (index + 1) / count);
  return {begin, end};
}

std::pair<int, int> SweepManifest::ShardTrials() const {
  return sweeps::ShardTrials(trials, shard_index, shard_count);
}

SweepManifest ReadManifest(const std::string& dir) {
  const std::string path = PathIn(dir, "sweep.json");
  if (!fs::is_regular_file(path)) {
    throw InputError(path, "", "missing: " + dir + " is not a pvsim sweep folder");
  }
  try {
    const json document = json::parse(ReadText(path, kMaxManifestBytes));
    if (document.at("format").get<std::string>() != kFormat) {
      throw InputError(path, "format", "expected \"" + std::string(kFormat) + "\"");
    }
    SweepManifest manifest;
    manifest.version = document.at("version").get<std::string>();
    manifest.spec_path = document.at("spec_path").get<std::string>();
    manifest.spec_yaml = document.at("spec_yaml").get<std::string>();
    manifest.seed = outputs::ExactJsonInteger<std::int64_t>(document.at("seed"), path, "seed");
    manifest.trials = outputs::ExactJsonInteger<int>(document.at("trials"), path, "trials");
    manifest.shard_index =
        outputs::ExactJsonInteger<int>(document.at("shard").at("index"), path, "shard.index");
    manifest.shard_count =
        outputs::ExactJsonInteger<int>(document.at("shard").at("count"), path, "shard.count");
    manifest.controllers = document.at("controllers").get<std::vector<std::string>>();
    const json& sweep = document.at("sweep");
    manifest.sweep.translation_mm = {sweep.at("translation_mm").at(0).get<double>(),
                                     sweep.at("translation_mm").at(1).get<double>()};
    manifest.sweep.rotation_deg = {sweep.at("rotation_deg").at(0).get<double>(),
                                   sweep.at("rotation_deg").at(1).get<double>()};
    manifest.sweep.levels =
        outputs::ExactJsonInteger<int>(sweep.at("levels"), path, "sweep.levels");
    manifest.sweep.random_lighting = sweep.at("random_lighting").get<bool>();
    if (manifest.trials < 1 || manifest.shard_count < 1 || manifest.shard_index < 0 ||
        manifest.shard_index >= manifest.shard_count || manifest.sweep.levels < 1 ||
        manifest.controllers.empty()) {
      throw InputError(path, "", "inconsistent trials, shard, levels or controllers");
    }
    return manifest;
  } catch (const json::exception& error) {
    throw InputError(path, "", std::string("not a sweep manifest: ") + error.what());
  }
}

std::vector<TrialRecord> ReadTrialRecords(const std::string& path, bool repair) {
  std::vector<TrialRecord> records;
  if (!fs::exists(path)) return records;
  std::string text = ReadText(path, kMaxTrialLogBytes);
  const std::size_t last_newline = text.rfind('\n');
  const std::size_t whole = last_newline == std::string::npos ? 0 : last_newline + 1;
  if (whole < text.size()) {
    // A write cut short: the line was never finished, so its episode counts as not run.
    text.resize(whole);
    if (repair) TruncateFile(path, whole);
  }
  std::map<std::pair<int, std::string>, std::size_t> seen;
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    if (line.empty()) continue;
    TrialRecord record = ParseTrialJson(line, path, number);
    const auto key = std::make_pair(record.draw.trial, record.controller);
    const auto found = seen.find(key);
    if (found != seen.end()) {
      if (!SameResult(records[found->second], record)) {
        throw InputError(path, "line " + std::to_string(number),
                         "trial " + std::to_string(key.first) + " of controller \"" + key.second +
                             "\" appears twice with different results");
      }
      continue;
    }
    seen.emplace(key, records.size());
    records.push_back(std::move(record));
  }
  return records;
}

void CheckRecordLevel(const SweepManifest& manifest, const TrialRecord& record,
                      const std::string& path) {
  const int trial = record.draw.trial;
  const int level = LevelOfTrial(manifest.sweep, trial);
  if (record.draw.level != level) {
    throw InputError(path, "trial " + std::to_string(trial),
                     "level " + std::to_string(record.draw.level) + ", but the trial is at level " +
                         std::to_string(level) + " of the sweep's " +
                         std::to_string(manifest.sweep.levels));
  }
}

void SortRecords(std::vector<TrialRecord>& records, const std::vector<std::string>& controllers) {
  auto rank = [&controllers](const std::string& name) {
    return std::find(controllers.begin(), controllers.end(), name) - controllers.begin();
  };
  std::stable_sort(records.begin(), records.end(),
                   [&rank](const TrialRecord& a, const TrialRecord& b) {
                     if (a.draw.trial != b.draw.trial) return a.draw.trial < b.draw.trial;
                     return rank(a.controller) < rank(b.controller);
                   });
}

void WriteSweepFolder(const std::string& dir, const SweepManifest& manifest,
                      std::vector<TrialRecord> records, const SweepResults& results) {
  SortRecords(records, manifest.controllers);
  std::string jsonl;
  for (const TrialRecord& record : records) jsonl += TrialJsonLine(record);
  WriteFileAtomically(PathIn(dir, "sweep.json"), ManifestJson(manifest), "--out");
  WriteFileAtomically(PathIn(dir, "spec.yaml"), manifest.spec_yaml, "--out");
  WriteFileAtomically(PathIn(dir, "trials.jsonl"), jsonl, "--out");
  WriteFileAtomically(PathIn(dir, "trials.csv"), CsvOf(records), "--out");
  WriteFileAtomically(PathIn(dir, "results.csv"), ResultsCsv(results), "--out");
  WriteFileAtomically(PathIn(dir, "results.json"), ResultsJson(results), "--out");
  WriteFileAtomically(PathIn(dir, "results.md"), ResultsMarkdown(results), "--out");
}

namespace {

// The folders of `dir` and its parents that do not exist yet, innermost first.
std::vector<fs::path> MissingFolders(const std::string& dir) {
  std::vector<fs::path> missing;
  std::error_code error;
  for (fs::path at = fs::absolute(dir, error).lexically_normal(); !at.empty() && !fs::exists(at, error);
       at = at.parent_path()) {
    missing.push_back(at);
    if (at == at.parent_path()) break;
  }
  return missing;
}

// True when `dir` holds anything but a sweep's lock file.
bool HoldsOtherThanALock(const std::string& dir) {
  return std::any_of(
      fs::directory_iterator(dir), fs::directory_iterator(),
      [](const fs::directory_entry& entry) { return entry.path().filename() != ".lock"; });
}

}  // namespace

SweepDirectory::SweepDirectory(const std::string& dir, const SweepManifest& manifest)
    : dir_(dir), manifest_(manifest), created_folders_(MissingFolders(dir)) {
  std::error_code error;
  fs::create_directories(dir_, error);
  if (!fs::is_directory(dir_)) {
    throw InputError("command line", "--out",
                     "cannot create folder " + dir_ + ": " + error.message());
  }
  try {
    Open();
  } catch (const InputError&) {
    Discard();
    throw;
  }
}

void SweepDirectory::Open() {
  RefuseSymlinks(dir_);
  const std::string manifest_path = PathIn(dir_, "sweep.json");
  const std::string foreign = dir_ + " is not empty and holds no sweep.json: not a sweep folder";
  // Checked before the lock is made, so that a refused folder is left as it was.
  if (!fs::exists(manifest_path) && HoldsOtherThanALock(dir_)) {
    throw InputError("command line", "--out", foreign);
  }
  const std::string lock_path = PathIn(dir_, ".lock");
  const bool lock_existed = fs::exists(fs::symlink_status(lock_path));
  lock_.Reset(::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644));
  if (lock_.get() < 0) throw InputError("command line", "--out", "cannot write into " + dir_);
  if (::flock(lock_.get(), LOCK_EX | LOCK_NB) != 0) {
    throw InputError("command line", "--out", dir_ + " is in use by another pvsim sweep");
  }
  if (fs::exists(manifest_path)) {
    created_folders_.clear();  // another sweep made the folder meanwhile: it is not this one's
    Resume();
    return;
  }
  if (HoldsOtherThanALock(dir_)) throw InputError("command line", "--out", foreign);
  // From here a refusal takes back what this sweep wrote (Discard).
  started_ = true;
  lock_created_ = !lock_existed;
  // The manifest is what makes the folder a sweep: renamed into place last, after every file was
  // written whole, so that a full disk leaves a folder the same command starts again.
  WriteFilesAtomically({{PathIn(dir_, "spec.yaml"), manifest_.spec_yaml, "--out"},
                        {PathIn(dir_, "trials.csv"), TrialCsvHeader(), "--out"},
                        {manifest_path, ManifestJson(manifest_), "--out"}});
  jsonl_.Reset(OpenForAppend(PathIn(dir_, "trials.jsonl")));
  csv_.Reset(OpenForAppend(PathIn(dir_, "trials.csv")));
}

void SweepDirectory::Resume() {
  const SweepManifest old = ReadManifest(dir_);
  const std::string use_another = "; resume with the same arguments or use another --out";
  const std::string difference = SpecDifference(old.spec_yaml, manifest_.spec_yaml);
  if (!difference.empty()) {
    throw InputError(
        "command line", "--out",
        dir_ + " holds a sweep of another spec (resolved spec " + difference + ")" + use_another);
  }
  if (old.seed != manifest_.seed) {
    throw InputError("command line", "--seed",
                     dir_ + " holds the sweep with --seed " + std::to_string(old.seed) + ", not " +
                         std::to_string(manifest_.seed) + use_another);
  }
  if (old.trials != manifest_.trials) {
    throw InputError("command line", "--trials",
                     dir_ + " holds the sweep with --trials " + std::to_string(old.trials) +
                         ", not " + std::to_string(manifest_.trials) + use_another);
  }
  if (old.shard_index != manifest_.shard_index || old.shard_count != manifest_.shard_count) {
    throw InputError("command line", "--shard",
                     dir_ + " holds shard " + ShardText(old.shard_index, old.shard_count) +
                         ", not " + ShardText(manifest_.shard_index, manifest_.shard_count) +
                         use_another);
  }
  manifest_.version = old.version;
  previous_ = ReadTrialRecords(PathIn(dir_, "trials.jsonl"), /*repair=*/true);
  const auto [begin, end] = manifest_.ShardTrials();
  for (const TrialRecord& record : previous_) {
    const bool known = std::find(manifest_.controllers.begin(), manifest_.controllers.end(),
                                 record.controller) != manifest_.controllers.end();
    if (record.seed != manifest_.seed || record.draw.trial < begin || record.draw.trial >= end ||
        !known) {
      throw InputError(PathIn(dir_, "trials.jsonl"), "trial " + std::to_string(record.draw.trial),
                       "does not belong to this sweep (seed, shard or controller)");
    }
    CheckRecordLevel(manifest_, record, PathIn(dir_, "trials.jsonl"));
  }
  // The CSV follows the JSON lines, which are the record of what finished.
  WriteFileAtomically(PathIn(dir_, "trials.csv"), CsvOf(previous_), "--out");
  jsonl_.Reset(OpenForAppend(PathIn(dir_, "trials.jsonl")));
  csv_.Reset(OpenForAppend(PathIn(dir_, "trials.csv")));
}

void SweepDirectory::Discard() {
  std::lock_guard<std::mutex> lock(mutex_);
  CloseLogs();
  if (started_) {
    for (const char* name : {"sweep.json", "spec.yaml", "trials.jsonl", "trials.csv", "results.csv",
                             "results.json", "results.md"}) {
      std::remove(PathIn(dir_, name).c_str());
    }
    if (lock_created_) std::remove(PathIn(dir_, ".lock").c_str());
  }
  lock_.Close();
  // Only folders this object made, and only while empty (fs::remove leaves a folder with files).
  std::error_code ignored;
  for (const fs::path& folder : created_folders_) fs::remove(folder, ignored);
  started_ = false;
  appended_.clear();
}

SweepDirectory::~SweepDirectory() = default;

void SweepDirectory::Descriptor::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SweepDirectory::CloseLogs() {
  jsonl_.Close();
  csv_.Close();
}

void SweepDirectory::Append(const TrialRecord& record) {
  const std::string json_line = TrialJsonLine(record);
  const std::string csv_row = TrialCsvRow(record);
  std::lock_guard<std::mutex> lock(mutex_);
  PVSIM_THROW_UNLESS(jsonl_.get() >= 0, "Append after Finish");
  WriteAll(jsonl_.get(), json_line, PathIn(dir_, "trials.jsonl"));
  WriteAll(csv_.get(), csv_row, PathIn(dir_, "trials.csv"));
  appended_.push_back(record);
}

std::vector<TrialRecord> SweepDirectory::Records() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<TrialRecord> records = previous_;
  records.insert(records.end(), appended_.begin(), appended_.end());
  SortRecords(records, manifest_.controllers);
  return records;
}

void SweepDirectory::Finish(const SweepResults& results) {
  std::vector<TrialRecord> records = Records();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    CloseLogs();
  }
  WriteSweepFolder(dir_, manifest_, std::move(records), results);
}

}  // namespace pvsim::sweeps
