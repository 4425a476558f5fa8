// A dataset folder that appears whole or not at all: simulate writes into OUT.partial and, once every file is
// there, moves it onto OUT. A run killed before that leaves OUT as it was (or absent) and OUT.partial, which the
// next run removes; never a folder under OUT that reads as a dataset with parts missing.
#pragma once
#include <string>

namespace ratbody::sim {

class StagedFolder {
 public:
  // Removes a stale OUT.partial (a killed run's) and makes it anew; an InputError naming it when it cannot.
  explicit StagedFolder(std::string out);
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  ~StagedFolder();  // not committed (an exception on the way): the staged folder is removed

  const std::string& path() const { return stage_; }  // where the files are written

  // OUT absent or empty: one rename. OUT holding files (simulating into an existing folder): its dataset.json goes
  // first, then each staged entry replaces the entry of its name, dataset.json last, so that a kill in between
  // leaves no dataset.json under OUT; the folder's other files stay.
  void commit();

 private:
  std::string out_, stage_;
  bool committed_ = false;
};

}  // namespace ratbody::sim
