// Atomic outputs: every file dimkit writes goes to a temporary name in the destination folder
// and is renamed into place only when complete, so an error or an interrupt never leaves a
// half-written output under the final name. Temporary names are registered so that SIGINT /
// SIGTERM remove them before the process dies.
#pragma once

#include <string>

namespace dimkit::io {

class AtomicOutput {
 public:
  // Creates the folder of final_path if needed (throws InputError when it cannot).
  explicit AtomicOutput(std::string final_path);
  ~AtomicOutput();  // removes the temporary file unless Commit() succeeded
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  // Where to write.
  const std::string& TempPath() const { return temp_path_; }
  const std::string& FinalPath() const { return final_path_; }
  // Renames the temporary file to the final path (replacing it).
  void Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
  int slot_ = -1;  // entry in the interrupt-cleanup table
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
