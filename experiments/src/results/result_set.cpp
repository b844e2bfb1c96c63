#include "mssfem/experiments/results/result_set.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>

#include "mssfem/experiments/results/results.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {
namespace fs = std::filesystem;
namespace {

constexpr const char* kManifest = ".manifest.json";
constexpr const char* kStagingPrefix = ".staging-";

/// CRC-32 (zlib) of a file's bytes, as 8 hex digits; throws std::runtime_error if unreadable.
std::string crc32_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + p.string() + "'");
  uLong crc = crc32(0L, Z_NULL, 0);
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize n = in.gcount();
    if (n > 0) crc = crc32(crc, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(n));
  }
  if (in.bad()) throw std::runtime_error("failed reading '" + p.string() + "'");
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08lx", static_cast<unsigned long>(crc));
  return hex;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f) return nlohmann::json();
  return nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
}

/// A listed path stays inside its folder: relative, no "..".
bool safe(const std::string& rel) {
  const fs::path p(rel);
  if (rel.empty() || p.is_absolute()) return false;
  return std::none_of(p.begin(), p.end(), [](const fs::path& c) { return c == ".."; });
}

/// The paths (relative to the output folder) the records of the current set list.
std::set<std::string> listed_by(const fs::path& out, const std::vector<std::string>& records) {
  std::set<std::string> listed;
  for (const auto& r : records) {
    const nlohmann::json j = read_json(out / r);
    if (j.is_discarded() || !j.is_object() || !j.contains("files") || !j["files"].is_array())
      continue;
    const fs::path folder = fs::path(r).parent_path();
    for (const auto& f : j["files"])
      if (f.is_object() && f.contains("path") && f["path"].is_string() &&
          safe(f["path"].get<std::string>()))
        listed.insert((folder / f["path"].get<std::string>()).generic_string());
  }
  return listed;
}

/// Renames every file the staging folder's manifest lists into the output folder, in its order
/// (records last), removes what the previous records listed and this set does not, and removes
/// the staging folder.
void roll_forward(const fs::path& staging, const fs::path& out) {
  const nlohmann::json m = read_json(staging / kManifest);
  if (m.is_discarded() || !m.is_object() || !m.contains("files") || !m.contains("records"))
    throw std::runtime_error("the manifest of '" + staging.string() + "' is unreadable");
  std::vector<std::string> names, records;
  for (const auto& f : m["files"]) names.push_back(f.get<std::string>());
  for (const auto& r : m["records"]) records.push_back(r.get<std::string>());
  const std::set<std::string> before = listed_by(out, records);
  for (const auto& n : names) {
    if (!safe(n)) continue;
    const fs::path src = staging / n, dst = out / n;
    if (!fs::exists(src)) continue;  // renamed before an interruption
    fs::create_directories(dst.parent_path());
    fs::rename(src, dst);
  }
  const std::set<std::string> now(names.begin(), names.end());
  std::error_code ec;
  for (const auto& b : before)
    if (!now.count(b)) fs::remove(out / b, ec);
  fs::remove_all(staging, ec);
}

void remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.size() > 1 && name[0] == '.' &&
        name.find(".tmp") != std::string::npos)
      fs::remove(e.path(), ec);
  }
}

}  // namespace

OutputLock::OutputLock(const std::string& out) : out_(out) {
  std::error_code ec;
  created_ = !fs::exists(out, ec);
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw InputError("--out '" + out + "': the output folder cannot be created (" +
                     (ec ? ec.message() : std::string("not a folder")) + ")");
  const std::string lock = (fs::path(out) / ".mssfem.lock").string();
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw InputError("--out '" + out + "': the output folder is not writable (" +
                     std::strerror(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {0};
    const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
    ::close(fd_);
    fd_ = -1;
    std::string holder = n > 0 ? std::string(pid, static_cast<size_t>(n)) : std::string("?");
    holder.erase(std::remove(holder.begin(), holder.end(), '\n'), holder.end());
    throw InputError("--out '" + out +
                     "': the output folder is in use by another mssfem run (pid " + holder +
                     "); wait for it to finish or choose another folder");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // the pid is informative only: the lock itself is held
  }
  // An interrupted run's staging folders: completed when committed, else discarded.
  for (const auto& e : fs::directory_iterator(out, ec)) {
    const std::string name = e.path().filename().string();
    if (!e.is_directory() || name.rfind(kStagingPrefix, 0) != 0) continue;
    if (fs::exists(e.path() / kManifest)) {
      roll_forward(e.path(), out);
    } else {
      std::error_code rm;
      fs::remove_all(e.path(), rm);
    }
  }
  remove_stale_temporaries(out);
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  // A folder this command created and wrote nothing into (it was refused) is removed again.
  std::error_code ec;
  const fs::path lock = fs::path(out_) / ".mssfem.lock";
  bool only_lock = created_;
  for (const auto& e : fs::directory_iterator(out_, ec)) only_lock = only_lock && e.path() == lock;
  if (only_lock && !ec) {
    fs::remove(lock, ec);
    ::close(fd_);  // releases the flock
    fs::remove(out_, ec);
    return;
  }
  ::close(fd_);
}

ResultSet::ResultSet(const std::string& out, const std::string& name)
    : out_(out), staging_((fs::path(out) / (kStagingPrefix + name)).string()) {
  fs::remove_all(staging_);
  fs::create_directories(staging_);
}

ResultSet::~ResultSet() {
  if (published_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void ResultSet::publish() {
  const fs::path staging(staging_);
  std::vector<std::string> files, records;
  for (const auto& e : fs::recursive_directory_iterator(staging)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), staging).generic_string();
    if (rel == kManifest) continue;
    const fs::path p(rel), parent = p.parent_path();
    // Records: the JSON files at the top, or <name>/<name>.json (a simulation's folder).
    const bool record = p.extension() == ".json" &&
                        (parent.empty() ||
                         (std::distance(parent.begin(), parent.end()) == 1 && parent == p.stem()));
    (record ? records : files).push_back(rel);
  }
  std::sort(files.begin(), files.end());
  std::sort(records.begin(), records.end());
  for (const auto& r : records) {
    const fs::path folder = fs::path(r).parent_path();
    nlohmann::json list = nlohmann::json::array();
    for (const auto& f : files) {
      const fs::path rel = fs::relative(fs::path(f), folder);
      if (rel.empty() || *rel.begin() == "..") continue;  // outside the record's folder
      list.push_back({{"path", rel.generic_string()},
                      {"bytes", fs::file_size(staging / f)},
                      {"crc32", crc32_of(staging / f)}});
    }
    nlohmann::json j = read_json(staging / r);
    if (j.is_discarded() || !j.is_object())
      throw std::runtime_error("result record '" + r + "' is not a JSON object");
    j["files"] = list;
    write_json((staging / r).string(), j);
  }
  std::vector<std::string> order = files;
  order.insert(order.end(), records.begin(), records.end());
  write_json((staging / kManifest).string(), {{"files", order}, {"records", records}});  // commit
  roll_forward(staging, out_);
  published_ = true;
}

void write_result_set(const std::string& out, const std::string& name,
                      const std::function<void(const std::string&)>& write) {
  ResultSet set(out, name);
  write(set.staging());
  set.publish();
}

bool result_set_intact(const std::string& json_path, std::string* why) {
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  const nlohmann::json j = read_json(json_path);
  if (j.is_null() || j.is_discarded() || !j.is_object()) return fail("no readable " + json_path);
  if (!j.contains("files") || !j["files"].is_array())
    return fail(json_path + " lists no files (written before result sets were checksummed)");
  const fs::path folder = fs::path(json_path).parent_path();
  for (const auto& f : j["files"]) {
    if (!f.is_object() || !f.contains("path") || !f["path"].is_string() ||
        !safe(f["path"].get<std::string>()))
      return fail(json_path + ": a malformed file entry");
    const fs::path p = folder / f["path"].get<std::string>();
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) return fail(p.string() + " is missing");
    if (fs::file_size(p, ec) != f.value("bytes", std::uintmax_t{0}))
      return fail(p.string() + " has another size than its record lists");
    try {
      if (crc32_of(p) != f.value("crc32", std::string()))
        return fail(p.string() + " has another CRC-32 than its record lists");
    } catch (const std::exception& e) {
      return fail(e.what());
    }
  }
  return true;
}

}  // namespace mssfem::experiments
