// Atomic outputs: every file dimkit writes goes to a temporary name in the destination folder
// and is renamed into place only when complete, so an error or an interrupt never leaves a
// half-written output under the final name. Temporary names are registered so that SIGINT /
// SIGTERM remove them before the process dies.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace dimkit::io {

// Several outputs of one command committed as a unit: a failure, or SIGINT / SIGTERM before
// Commit(), leaves every earlier output as it was and no new one; Commit() moves them all in
// with the signals deferred, so an interrupt cannot leave some new and some old.
//   io::OutputSet outs;
//   io::WriteFloatRaster(outs.File(a.out), depth);
//   io::WriteJsonFile(outs.File(sidecar), j);
//   outs.Commit();
class OutputSet {
 public:
  OutputSet() = default;
  ~OutputSet();  // uncommitted: removes every temporary file and staging folder
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Where to write the file `final_path`: a temporary name in its folder that keeps its
  // extension last (GDAL and PCL choose drivers by it). Creates the folder (InputError when it
  // cannot). The same final path twice is an InputError.
  std::string File(const std::string& final_path);
  // A folder staged whole beside `final_dir`. An existing `final_dir` is replaced only when it
  // holds no file, or holds `marker` (an earlier output of the same command; "" accepts none),
  // or every file in it has an extension in `replaceable_extensions` (e.g. {".json"});
  // InputError otherwise, at this call, before any work.
  std::string Folder(const std::string& final_dir, const std::string& marker,
                     const std::vector<std::string>& replaceable_extensions = {});
  // Moves every earlier output aside, every new one into place, then removes the earlier ones;
  // when a move fails, what was moved is put back and Error is thrown.
  void Commit();

 private:
  struct Entry {
    std::filesystem::path final_path, temp, old;
    bool folder = false;
    int slot = -1;
  };
  // Creates `dir` and its missing parents, remembering those it made: an output set that never
  // commits removes them again (when empty), so a refused or failed command leaves no folder.
  void MakeFolders(const std::filesystem::path& dir, const std::string& what);
  std::vector<Entry> entries_;
  std::vector<std::filesystem::path> created_;  // in the order made (parents first)
  bool committed_ = false;
};

// One file written whole or not at all: an OutputSet of one file, so that temporary names,
// interrupt clean-up and the replacement of an earlier file follow one rule. A path that is
// already a temporary of an OutputSet (or lies in one's staging folder) is written in place:
// the set it belongs to commits it, and no second temporary is nested in the first.
class AtomicOutput {
 public:
  // Creates the folder of final_path if needed (throws InputError when it cannot).
  explicit AtomicOutput(std::string final_path);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  // Where to write.
  const std::string& TempPath() const { return temp_path_; }
  const std::string& FinalPath() const { return final_path_; }
  // Moves the temporary file to the final path (replacing it); nothing for a staged path.
  void Commit();

 private:
  std::string final_path_;
  OutputSet set_;
  bool staged_ = false;  // final_path_ is an OutputSet's temporary already
  std::string temp_path_;
};

// True when `path` is a temporary file of an OutputSet still uncommitted, or lies inside one's
// staging folder.
bool IsStagedPath(const std::string& path);

// One folder written whole or not at all (an OutputSet of one folder).
class StagedFolder {
 public:
  StagedFolder(const std::string& final_dir, const std::string& marker) : path_(set_.Folder(final_dir, marker)) {}
  const std::string& Path() const { return path_; }
  void Commit() { set_.Commit(); }

 private:
  OutputSet set_;
  std::string path_;
};

// A file name's extension, lower case, with its dot (".laz" for "TILE.LAZ"; "" without one).
std::string LowerExtension(const std::string& path);

// Writes text (JSON, CSV, HTML...) atomically.
void WriteTextFile(const std::string& path, const std::string& content);
// Reads a whole file; InputError naming the path when it cannot be read.
std::string ReadTextFile(const std::string& path);

// A digest of the file's bytes, "fnv1a64:<16 hex digits>": enough to tell inputs apart in
// sidecars (not a security hash).
std::string HashFile(const std::string& path);

// Installs SIGINT/SIGTERM handlers that delete registered temporary files, then re-raise.
void InstallInterruptCleanup();

}  // namespace dimkit::io
