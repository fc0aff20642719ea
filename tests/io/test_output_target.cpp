#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"

#include <catch2/catch.hpp>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;
using mvnav::io::OutputKind;
using mvnav::io::OutputTarget;

namespace {

/// A fresh scratch directory per test case.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mvnav_test_io_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

}  // namespace

TEST_CASE("OutputTarget: a new path is written as .part and appears only on commit", "[io]") {
  const fs::path dir = scratch("new");
  const std::string path = (dir / "out.csv").string();
  OutputTarget t(path);
  CHECK(t.kind() == OutputKind::kAtomic);
  CHECK(t.write_path() == path + ".part");
  spit(t.write_path(), "a,b\n");
  CHECK_FALSE(fs::exists(path));
  t.commit();
  CHECK(slurp(path) == "a,b\n");
  CHECK_FALSE(fs::exists(path + ".part"));
}

TEST_CASE("OutputTarget: an existing file is kept until commit, and kept when discarded", "[io]") {
  const fs::path dir = scratch("existing");
  const std::string path = (dir / "out.csv").string();
  spit(path, "old\n");
  {
    OutputTarget t(path);
    spit(t.write_path(), "new\n");
    CHECK(slurp(path) == "old\n");
  }  // destroyed uncommitted: the .part goes, the old file stays
  CHECK(slurp(path) == "old\n");
  CHECK_FALSE(fs::exists(path + ".part"));
  OutputTarget t(path);
  spit(t.write_path(), "new\n");
  t.commit();
  CHECK(slurp(path) == "new\n");
}

TEST_CASE("OutputTarget: a symlink stays a symlink and its target gets the bytes", "[io]") {
  const fs::path dir = scratch("symlink");
  fs::create_directories(dir / "real");
  const fs::path target = dir / "real" / "data.csv";
  spit(target.string(), "old\n");
  const fs::path link = dir / "link.csv";
  fs::create_symlink(fs::path("real") / "data.csv", link);  // relative, as `ln -s` makes them
  OutputTarget t(link.string());
  CHECK(t.kind() == OutputKind::kAtomic);
  CHECK(fs::path(t.write_path()).parent_path() == dir / "real");  // .part next to the target
  spit(t.write_path(), "new\n");
  t.commit();
  CHECK(fs::is_symlink(link));
  CHECK(fs::read_symlink(link) == fs::path("real") / "data.csv");
  CHECK(slurp(target) == "new\n");
}

TEST_CASE("OutputTarget: a chain of symlinks and a dangling one reach the final file", "[io]") {
  const fs::path dir = scratch("chain");
  fs::create_symlink(dir / "b", dir / "a");
  fs::create_symlink("c.csv", dir / "b");  // c.csv does not exist yet
  OutputTarget t((dir / "a").string());
  CHECK(t.final_path() == (dir / "c.csv").string());
  spit(t.write_path(), "x\n");
  t.commit();
  CHECK(fs::is_symlink(dir / "a"));
  CHECK(fs::is_symlink(dir / "b"));
  CHECK(slurp(dir / "c.csv") == "x\n");
}

TEST_CASE("OutputTarget: a FIFO is written in place and is still a FIFO", "[io]") {
  const fs::path dir = scratch("fifo");
  const std::string fifo = (dir / "rows").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  std::string got;
  std::thread reader([&] { got = slurp(fifo); });
  {
    OutputTarget t(fifo);
    CHECK(t.kind() == OutputKind::kInPlace);
    CHECK(t.write_path() == fifo);
    spit(t.write_path(), "row 1\nrow 2\n");
    t.commit();
  }
  reader.join();
  CHECK(got == "row 1\nrow 2\n");
  struct stat st {};
  REQUIRE(::lstat(fifo.c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
  CHECK_FALSE(fs::exists(fifo + ".part"));
}

TEST_CASE("OutputTarget: a character device is written in place, never renamed over", "[io]") {
  // As root, a private null device: a broken OutputTarget must not get to replace /dev/null.
  const fs::path dir = scratch("chardev");
  std::string dev = "/dev/null";
  if (::geteuid() == 0 && ::mknod((dir / "null").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0)
    dev = (dir / "null").string();
  OutputTarget t(dev);
  CHECK(t.kind() == OutputKind::kInPlace);
  t.commit();
  mvnav::io::write_whole_file(dev, "abc", 3);
  struct stat st {};
  REQUIRE(::lstat(dev.c_str(), &st) == 0);
  CHECK(S_ISCHR(st.st_mode));
  CHECK_FALSE(fs::exists(dev + ".part"));
}

TEST_CASE("OutputTarget: a symlink to a FIFO writes the FIFO", "[io]") {
  const fs::path dir = scratch("link_fifo");
  const std::string fifo = (dir / "rows").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  fs::create_symlink(fifo, dir / "link");
  std::string got;
  std::thread reader([&] { got = slurp(fifo); });
  mvnav::io::write_whole_file((dir / "link").string(), "r\n", 2);
  reader.join();
  CHECK(got == "r\n");
  CHECK(fs::is_symlink(dir / "link"));
}

TEST_CASE("OutputTarget: refuses a directory, a missing directory and a symlink loop", "[io]") {
  const fs::path dir = scratch("refuse");
  CHECK_THROWS_AS(OutputTarget(dir.string()), mvnav::OutputError);
  CHECK_THROWS_WITH(OutputTarget((dir / "nope" / "out.csv").string()), Catch::Contains("does not exist"));
  fs::create_symlink(dir / "loop2", dir / "loop1");
  fs::create_symlink(dir / "loop1", dir / "loop2");
  CHECK_THROWS_WITH(OutputTarget((dir / "loop1").string()), Catch::Contains("too many levels of symlinks"));
  OutputTarget none;
  CHECK(none.kind() == OutputKind::kNone);
  none.commit();  // nothing to do
}

TEST_CASE("check_output_path: a FIFO or a file in an existing directory, else named", "[io][output]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MVNAV_TEST_TMP_DIR) / "check_output_path";
  fs::create_directories(dir);
  CHECK_NOTHROW(mvnav::io::check_output_path((dir / "new.raw").string(), "--render-to"));
  CHECK_NOTHROW(mvnav::io::check_output_path("relative_name.raw", "--render-to"));
  CHECK_THROWS_WITH(mvnav::io::check_output_path(dir.string(), "--render-to"),
                    "--render-to '" + dir.string() + "': is a directory");
  const std::string missing = (dir / "nowhere" / "x.raw").string();
  CHECK_THROWS_WITH(mvnav::io::check_output_path(missing, "--out"),
                    "--out '" + missing + "': directory '" + (dir / "nowhere").string() + "' does not exist");
  const std::string fifo = (dir / "frames.fifo").string();
  fs::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_NOTHROW(mvnav::io::check_output_path(fifo, "--render-to"));
}
