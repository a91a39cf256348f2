#include "tools/io/output_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <tuple>

namespace pdeanim::io {
namespace {

// What identifies a file: its device and inode; a file that does not exist yet, its
// directory's device and inode and its name within it.
struct FileKey {
  dev_t dev = 0;
  ino_t ino = 0;
  std::string name;  // empty for an existing file
};

void splitPath(const std::string& path, std::string* dir, std::string* name) {
  const size_t slash = path.find_last_of('/');
  *dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  *name = slash == std::string::npos ? path : path.substr(slash + 1);
}

Status sysError(const std::string& what, const std::string& path, int err) {
  return Status(ErrorCode::Io, path + ": " + what + ": " + std::strerror(err));
}

Status keyOf(const std::string& path, bool must_exist, FileKey* key) {
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) {
    key->dev = st.st_dev;
    key->ino = st.st_ino;
    key->name.clear();
    return Status();
  }
  if (must_exist || errno != ENOENT) return sysError("cannot stat", path, errno);
  std::string dir, name;
  splitPath(path, &dir, &name);
  if (::stat(dir.c_str(), &st) != 0) return sysError("cannot write into directory '" + dir + "'", path, errno);
  if (!S_ISDIR(st.st_mode)) return sysError("cannot write into '" + dir + "'", path, ENOTDIR);
  key->dev = st.st_dev;
  key->ino = st.st_ino;
  key->name = name;
  return Status();
}

bool skipped(const std::string& path) { return path.empty() || path == "-"; }

}  // namespace

Status checkOutputs(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs) {
  // Keys in a map: a decode may write a million frames, so no pairwise comparison.
  std::map<std::tuple<dev_t, ino_t, std::string>, size_t> in_keys, out_keys;
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (skipped(inputs[i])) continue;
    FileKey k;
    PDEANIM_RETURN_IF_ERROR(keyOf(inputs[i], true, &k));
    in_keys.emplace(std::make_tuple(k.dev, k.ino, k.name), i);
  }
  for (size_t o = 0; o < outputs.size(); ++o) {
    if (skipped(outputs[o])) continue;
    FileKey k;
    PDEANIM_RETURN_IF_ERROR(keyOf(outputs[o], false, &k));
    const auto key = std::make_tuple(k.dev, k.ino, k.name);
    const auto in = in_keys.find(key);
    if (in != in_keys.end())
      return Status(ErrorCode::BadInput, "output '" + outputs[o] + "' is the input '" + inputs[in->second] +
                                             "' (the same file); refusing to overwrite an input");
    const auto [it, fresh] = out_keys.emplace(key, o);
    if (!fresh)
      return Status(ErrorCode::BadInput,
                    "outputs '" + outputs[it->second] + "' and '" + outputs[o] + "' are the same file");
  }
  return Status();
}

OutputFiles::~OutputFiles() {
  if (committed_) return;
  for (const File& f : files_)
    if (!f.renamed) ::unlink(f.temp.c_str());
}

Status OutputFiles::stage(const std::string& path, std::string* temp_path) {
  if (committed_) return Status(ErrorCode::Internal, "OutputFiles: stage after commit");
  std::string dir, name;
  splitPath(path, &dir, &name);
  // A hidden name in the target's directory: the rename stays on one filesystem.
  std::string tmpl = (dir == "." && path.find('/') == std::string::npos ? "" : dir + "/") + "." + name + ".tmp.XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const int fd = ::mkstemp(buf.data());
  if (fd < 0) return sysError("cannot create a temporary file next to it", path, errno);
  File f;
  f.target = path;
  f.temp.assign(buf.data());
  struct stat st;
  f.existed = ::stat(path.c_str(), &st) == 0;
  // mkstemp creates 0600; keep the mode of a file we replace, else the usual 0644 under the umask.
  mode_t mode = 0644;
  if (f.existed) {
    mode = st.st_mode & 07777;
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode &= ~mask;
  }
  const int chmod_rc = ::fchmod(fd, mode);
  const int chmod_err = errno;
  ::close(fd);
  files_.push_back(f);  // from here on the destructor removes it
  if (chmod_rc != 0) return sysError("cannot set the mode of the temporary file", path, chmod_err);
  *temp_path = f.temp;
  return Status();
}

Status OutputFiles::stageBytes(const std::string& path, const void* data, size_t size) {
  std::string temp;
  PDEANIM_RETURN_IF_ERROR(stage(path, &temp));
  const int fd = ::open(temp.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return sysError("cannot open for writing", path, errno);
  const auto* p = static_cast<const uint8_t*>(data);
  size_t written = 0;
  while (written < size) {
    const ssize_t n = ::write(fd, p + written, size - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      return sysError("cannot write", path, err);
    }
    written += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) return sysError("cannot write", path, errno);  // commit() flushes it to disk
  return Status();
}

Status OutputFiles::commit() {
  // Durable before visible: a crash after a rename must not leave an empty target.
  for (const File& f : files_) {
    const int fd = ::open(f.temp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return sysError("cannot reopen the temporary file", f.target, errno);
    const int rc = ::fsync(fd), err = errno;
    ::close(fd);
    if (rc != 0) return sysError("cannot flush to disk", f.target, err);
  }
  for (File& f : files_) {
    if (::rename(f.temp.c_str(), f.target.c_str()) != 0) {
      const int err = errno;
      for (File& g : files_) {
        if (!g.renamed) ::unlink(g.temp.c_str());
        else if (!g.existed) ::unlink(g.target.c_str());
        g.renamed = true;  // nothing left for the destructor
      }
      return sysError("cannot rename the temporary file into place", f.target, err);
    }
    f.renamed = true;
  }
  committed_ = true;
  // Make the renames durable. Best effort: the files are in place, a failure cannot be undone.
  std::vector<std::string> dirs;
  for (const File& f : files_) {
    std::string dir, name;
    splitPath(f.target, &dir, &name);
    if (std::find(dirs.begin(), dirs.end(), dir) == dirs.end()) dirs.push_back(dir);
  }
  for (const std::string& dir : dirs) {
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
  }
  return Status();
}

Status writeFileAtomic(const std::string& path, const void* data, size_t size) {
  if (path.empty() || (data == nullptr && size != 0))
    return Status(ErrorCode::InvalidArgument, "writeFileAtomic: empty path or null data");
  OutputFiles out;
  PDEANIM_RETURN_IF_ERROR(out.stageBytes(path, data, size));
  return out.commit();
}

}  // namespace pdeanim::io
