#pragma once
// Crash-consistent output folders (docs/reliability.md). A command holds an advisory lock on its
// output folder for as long as it runs; each study writes its files into a staging folder inside
// it and publishes them together: a manifest is written into the staging folder (the commit
// point), then every file is renamed into place, the study's JSON records last, each listing
// every file of the set with its size and CRC-32. A run killed before the commit point leaves the
// old set untouched (its staging folder is discarded by the next command on the folder); one
// killed after it is completed by the next command (roll forward).
#include <functional>
#include <string>
#include <vector>

namespace mssfem::experiments {

/// The advisory lock (flock) on <out>/.mssfem.lock, held by one command at a time. Creates the
/// folder (InputError naming it when it cannot be created or written), refuses a folder another
/// run holds (InputError naming it and that run's pid), then completes or discards the staging
/// folders an interrupted run left and removes stale temporaries. Released, it removes a folder
/// it created if nothing but the lock file is in it (a refused command leaves no folder).
class OutputLock {
 public:
  explicit OutputLock(const std::string& out);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::string out_;
  bool created_ = false;
  int fd_ = -1;
};

/// One study's result set under an OutputLock: the study writes into staging(); publish() moves
/// the set into the output folder. Destroyed unpublished (the study threw), the staging folder
/// is removed and the folder keeps its previous set.
class ResultSet {
 public:
  ResultSet(const std::string& out, const std::string& name);
  ~ResultSet();
  ResultSet(const ResultSet&) = delete;
  ResultSet& operator=(const ResultSet&) = delete;

  const std::string& staging() const { return staging_; }
  /// Lists every file (size, CRC-32) in each top-level JSON record, writes the manifest, renames
  /// the files into the output folder (records last) and removes the files the previous set
  /// listed that this one does not.
  void publish();

 private:
  std::string out_, staging_;
  bool published_ = false;
};

/// Runs `write(staging folder)` in a ResultSet of `out` named `name` and publishes the set when
/// it returns; if it throws, nothing is published. The caller holds the OutputLock of `out`.
void write_result_set(const std::string& out, const std::string& name,
                      const std::function<void(const std::string& staging)>& write);

/// Whether every file a JSON record lists (its "files") is present with its size and CRC-32.
/// False with the reason in *why for a missing or unreadable record, one without a list, or a
/// missing, resized or changed file.
bool result_set_intact(const std::string& json_path, std::string* why = nullptr);

}  // namespace mssfem::experiments
