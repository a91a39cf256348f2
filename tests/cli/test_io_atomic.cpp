// The one atomic writer (tools/io/output_files.h, io::writeFileAtomic) and format's readFile.
#include <gtest/gtest.h>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "format/pdeanim_format.h"
#include "tools/io/output_files.h"

namespace pdeanim {
namespace {

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/pdeanim_atomic_XXXXXX";
    path_ = ::mkdtemp(tmpl);
  }
  ~TempDir() {
    for (const std::string& f : files()) ::unlink((path_ + "/" + f).c_str());
    ::chmod(path_.c_str(), 0700);
    ::rmdir(path_.c_str());
  }
  const std::string& path() const { return path_; }
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    if (DIR* d = ::opendir(path_.c_str())) {
      while (dirent* e = ::readdir(d)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") out.push_back(n);
      }
      ::closedir(d);
    }
    return out;
  }

 private:
  std::string path_;
};

TEST(AtomicWrite, WritesAndReplaces) {
  TempDir dir;
  const std::string path = dir.path() + "/a.pdeanim";
  const std::vector<uint8_t> first = {1, 2, 3}, second(100000, 7);
  ASSERT_TRUE(io::writeFileAtomic(path, first.data(), first.size()).ok());
  std::vector<uint8_t> got;
  ASSERT_TRUE(readFile(path, &got).ok());
  EXPECT_EQ(got, first);
  ASSERT_TRUE(io::writeFileAtomic(path, second.data(), second.size()).ok());
  ASSERT_TRUE(readFile(path, &got).ok());
  EXPECT_EQ(got, second);
  EXPECT_EQ(dir.files(), std::vector<std::string>{"a.pdeanim"});  // no temporary left
  ASSERT_TRUE(io::writeFileAtomic(path, nullptr, 0).ok());  // empty file
  ASSERT_TRUE(readFile(path, &got).ok());
  EXPECT_TRUE(got.empty());
}

TEST(AtomicWrite, FailureIntoMissingDirectoryLeavesNothing) {
  TempDir dir;
  const std::string path = dir.path() + "/missing/sub/a.pdeanim";
  const std::vector<uint8_t> data = {1, 2, 3};
  const Status s = io::writeFileAtomic(path, data.data(), data.size());
  EXPECT_EQ(s.code(), ErrorCode::Io);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.toString();
  EXPECT_TRUE(dir.files().empty());
}

TEST(AtomicWrite, FailedRenameKeepsTheTargetAndRemovesTheTemporary) {
  TempDir dir;
  // The target is a non-empty directory: the temporary file is written, fsynced, and
  // then rename() fails; the target must survive and the temporary must be gone.
  const std::string path = dir.path() + "/target";
  ASSERT_EQ(::mkdir(path.c_str(), 0700), 0);
  const std::string inside = path + "/keep";
  const std::vector<uint8_t> keep = {42};
  ASSERT_TRUE(io::writeFileAtomic(inside, keep.data(), keep.size()).ok());
  const std::vector<uint8_t> data(1000, 1);
  EXPECT_EQ(io::writeFileAtomic(path, data.data(), data.size()).code(), ErrorCode::Io);
  EXPECT_EQ(dir.files(), std::vector<std::string>{"target"});
  std::vector<uint8_t> got;
  ASSERT_TRUE(readFile(inside, &got).ok());
  EXPECT_EQ(got, keep);
  ::unlink(inside.c_str());
  ::rmdir(path.c_str());
}

TEST(AtomicWrite, ReadOnlyDirectoryKeepsExistingFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores directory permissions";
  TempDir dir;
  const std::string path = dir.path() + "/a.pdeanim";
  const std::vector<uint8_t> old_data = {9, 9}, new_data = {1, 2, 3};
  ASSERT_TRUE(io::writeFileAtomic(path, old_data.data(), old_data.size()).ok());
  ASSERT_EQ(::chmod(dir.path().c_str(), 0500), 0);
  EXPECT_EQ(io::writeFileAtomic(path, new_data.data(), new_data.size()).code(), ErrorCode::Io);
  ::chmod(dir.path().c_str(), 0700);
  std::vector<uint8_t> got;
  ASSERT_TRUE(readFile(path, &got).ok());
  EXPECT_EQ(got, old_data);
  EXPECT_EQ(dir.files(), std::vector<std::string>{"a.pdeanim"});
}

TEST(AtomicWrite, NewFilesHonourTheUmaskAndReplacedFilesKeepTheirMode) {
  TempDir dir;
  const std::string fresh = dir.path() + "/new.pdeanim", kept = dir.path() + "/kept.pdeanim";
  const std::vector<uint8_t> data = {1, 2, 3};
  const mode_t old_mask = ::umask(027);
  const Status st = io::writeFileAtomic(fresh, data.data(), data.size());
  ::umask(old_mask);
  ASSERT_TRUE(st.ok()) << st.toString();
  struct stat s;
  ASSERT_EQ(::stat(fresh.c_str(), &s), 0);
  EXPECT_EQ(s.st_mode & 07777, 0640u);
  ASSERT_TRUE(io::writeFileAtomic(kept, data.data(), data.size()).ok());
  ASSERT_EQ(::chmod(kept.c_str(), 0600), 0);
  ASSERT_TRUE(io::writeFileAtomic(kept, data.data(), data.size()).ok());
  ASSERT_EQ(::stat(kept.c_str(), &s), 0);
  EXPECT_EQ(s.st_mode & 07777, 0600u);
}

TEST(AtomicWrite, ReadFileErrors) {
  std::vector<uint8_t> got;
  EXPECT_EQ(readFile("/nonexistent/x.pdeanim", &got).code(), ErrorCode::Io);
  EXPECT_EQ(readFile("/tmp", &got).code(), ErrorCode::Io);
}

}  // namespace
}  // namespace pdeanim
