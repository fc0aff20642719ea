// FrameStream (frames to a FIFO or a file, never blocking) and the symlink helpers: a FIFO
// taken once its reader comes, a frame larger than the pipe written over several turns, a
// reader that leaves, the errors naming the path; a symlink replaced only when it is one.
#include "mvnav/error.hpp"
#include "mvnav/io/frame_stream.hpp"
#include "mvnav/io/symlink.hpp"

#include <catch2/catch.hpp>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using mvnav::io::FrameStream;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mvnav_test_frames_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::uint8_t> frame_of(std::size_t size, std::uint8_t value) { return std::vector<std::uint8_t>(size, value); }

/// Reads what is there without blocking.
std::size_t drain(int fd) {
  std::vector<char> buf(1 << 16);
  std::size_t total = 0;
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n <= 0) return total;
    total += static_cast<std::size_t>(n);
  }
}

}  // namespace

TEST_CASE("FrameStream: a regular file takes every frame at once", "[io][frame-stream]") {
  const fs::path dir = scratch("file");
  const std::string path = (dir / "frames.raw").string();
  FrameStream out(path);
  CHECK_FALSE(out.is_fifo());
  REQUIRE(out.ready());
  out.write(frame_of(1000, 7));
  CHECK(out.ready());
  out.write(frame_of(500, 9));
  out.close();
  CHECK(fs::file_size(path) == 1500);
  CHECK(out.error().empty());
  CHECK_FALSE(out.ready());
}

TEST_CASE("FrameStream: a FIFO is taken once its reader comes, a large frame over several turns",
          "[io][frame-stream]") {
  std::signal(SIGPIPE, SIG_IGN);
  const fs::path dir = scratch("fifo");
  const std::string path = (dir / "frames.fifo").string();
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
  FrameStream out(path);
  CHECK(out.is_fifo());
  CHECK_FALSE(out.ready());  // no reader yet
  out.service();
  CHECK_FALSE(out.ready());
  const int reader = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
  REQUIRE(reader >= 0);
  out.service();
  REQUIRE(out.ready());
  const std::size_t big = 1 << 20;  // more than a pipe holds
  out.write(frame_of(big, 1));
  CHECK_FALSE(out.ready());
  std::size_t read = 0;
  for (int turn = 0; turn < 1000 && !out.ready(); ++turn) {
    read += drain(reader);
    out.service();
  }
  read += drain(reader);
  CHECK(out.ready());
  CHECK(read == big);
  // The reader leaves: the next frame ends the writing for good (EPIPE), without an exception.
  ::close(reader);
  out.write(frame_of(100, 2));
  CHECK_FALSE(out.error().empty());
  CHECK_FALSE(out.ready());
  out.service();
  CHECK_FALSE(out.ready());
  out.close();
}

TEST_CASE("FrameStream: an output that cannot be opened is an OutputError naming it", "[io][frame-stream]") {
  const fs::path dir = scratch("bad");
  const std::string path = (dir / "no" / "such" / "frames.raw").string();
  CHECK_THROWS_AS(FrameStream(path), mvnav::OutputError);
  CHECK_THROWS_WITH(FrameStream(path), Catch::Contains(path) && Catch::Contains("cannot open"));
}

TEST_CASE("symlink: made and replaced atomically, never over something else, removed only while ours",
          "[io][symlink]") {
  const fs::path dir = scratch("link");
  const std::string link = (dir / "robot").string();
  mvnav::io::replace_symlink(link, "/dev/pts/7");
  CHECK(fs::read_symlink(link) == "/dev/pts/7");
  mvnav::io::replace_symlink(link, "/dev/pts/8");  // a previous run's link
  CHECK(fs::read_symlink(link) == "/dev/pts/8");
  mvnav::io::remove_symlink_to(link, "/dev/pts/7");  // not ours any more: left
  CHECK(fs::is_symlink(link));
  mvnav::io::remove_symlink_to(link, "/dev/pts/8");
  CHECK_FALSE(fs::exists(fs::symlink_status(link)));
  const std::string file = (dir / "notes.txt").string();
  std::ofstream(file) << "keep me";
  CHECK_THROWS_WITH(mvnav::io::replace_symlink(file, "/dev/pts/9"), Catch::Contains("not a symlink"));
  CHECK(fs::is_regular_file(file));
  CHECK_THROWS_AS(mvnav::io::replace_symlink((dir / "missing" / "robot").string(), "/dev/pts/9"), mvnav::OutputError);
}
