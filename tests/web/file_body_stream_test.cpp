// web::FileBodyStream: a written file (the HDF5 export) streamed 64 kB a part, readable after its
// name is removed; a read error throws, so that the download is cut, not taken as complete.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "tests/support/temp_dir.hpp"
#include "web/sample_stream.hpp"

namespace jointrig::web {
namespace {

TEST(FileBodyStream, StreamsTheWholeFileInPartsAfterItsNameIsGone) {
  test::TempDir dir;
  const std::string path = dir.file("export.h5");
  std::string bytes;
  for (int i = 0; i < 150000; ++i) bytes.push_back(static_cast<char>(i * 7 % 251));
  std::ofstream(path, std::ios::binary) << bytes;
  const int fd = ::open(path.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  std::filesystem::remove(path);  // as the daemon does: the open file stays readable
  FileBodyStream stream(fd);
  std::string out;
  std::vector<std::size_t> parts;
  for (int guard = 0; guard < 10; ++guard) {
    const std::size_t before = out.size();
    const bool more = stream.next(out);
    if (out.size() > before) parts.push_back(out.size() - before);
    if (!more) break;
  }
  EXPECT_EQ(out, bytes);
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0], FileBodyStream::kPartBytes);
  EXPECT_EQ(parts[1], FileBodyStream::kPartBytes);
  EXPECT_EQ(parts[2], 150000 - 2 * FileBodyStream::kPartBytes);
}

TEST(FileBodyStream, AReadErrorThrows) {
  test::TempDir dir;
  const std::string folder = dir.file("folder");
  std::filesystem::create_directory(folder);
  const int fd = ::open(folder.c_str(), O_RDONLY);  // read() on a directory: EISDIR
  ASSERT_GE(fd, 0);
  FileBodyStream stream(fd);
  std::string out = "kept";
  EXPECT_THROW(stream.next(out), std::runtime_error);
  EXPECT_EQ(out, "kept");
}

}  // namespace
}  // namespace jointrig::web
