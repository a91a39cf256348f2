// pdeanim tools — the outputs of one command: never an input, never each other, and
// all or nothing.
//
// Every command that writes files
//   1. checks its outputs against its inputs and against each other by the file itself
//      (device + inode, via stat; a path that does not exist yet by its directory's
//      device + inode and its name), before anything is written — checkOutputs();
//   2. writes each output to a temporary file next to it — OutputFiles::stage();
//   3. renames every temporary over its target only after all of them were written —
//      OutputFiles::commit().
// A command that fails before commit() leaves nothing behind: the destructor removes
// every temporary it made, and existing files at the target paths are untouched.
// Errors carry the system's reason (strerror(errno)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "format/status.h"

namespace pdeanim::io {

// BadInput naming both paths if an output is the same file as an input, or two outputs
// are the same file. "-" (stdout) and empty paths are skipped. Io if an input cannot be
// stat()ed or an output's directory does not exist.
Status checkOutputs(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs);

class OutputFiles {
 public:
  OutputFiles() = default;
  ~OutputFiles();  // removes the temporaries of an uncommitted set
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;

  // Creates an empty temporary file next to `path` (same directory, so the rename is
  // atomic) and stores its name in *temp_path; the caller writes it by name (it is
  // closed). Io with strerror if it cannot be created.
  Status stage(const std::string& path, std::string* temp_path);
  // stage() + write `size` bytes (commit() flushes them to disk).
  Status stageBytes(const std::string& path, const void* data, size_t size);
  // Flushes every staged file to disk (fsync), renames each over its target in staging
  // order, then flushes the directories (best effort: the files are already in place).
  // On a failure the files not yet renamed are removed, and the ones already renamed
  // too, if they did not exist before.
  Status commit();
  size_t size() const { return files_.size(); }

 private:
  struct File {
    std::string target, temp;
    bool existed = false;  // the target existed when staged
    bool renamed = false;
  };
  std::vector<File> files_;
  bool committed_ = false;
};

// One output written atomically (an OutputFiles of one file): a temporary next to
// `path`, created with the mode of the file it replaces or 0644 under the umask, fsync,
// rename over `path`, fsync of the directory. On failure the temporary is removed and
// an existing file at `path` is untouched. Io with strerror on failure.
Status writeFileAtomic(const std::string& path, const void* data, size_t size);

}  // namespace pdeanim::io
