#include "mvnav/io/symlink.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

namespace mvnav::io {

void replace_symlink(const std::string& link, const std::string& target) {
  struct stat st {};
  if (::lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
    throw OutputError(fmt::format("'{}': something that is not a symlink is there; refusing to replace it", link));
  const std::string tmp = fmt::format("{}.tmp{}", link, ::getpid());
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  std::filesystem::create_symlink(target, tmp, ec);
  if (!ec) std::filesystem::rename(tmp, link, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw OutputError(fmt::format("'{}': cannot create the symlink: {}", link, ec.message()));
  }
}

void remove_symlink_to(const std::string& link, const std::string& target) noexcept {
  std::error_code ec;
  if (std::filesystem::is_symlink(link, ec) && std::filesystem::read_symlink(link, ec) == target && !ec)
    std::filesystem::remove(link, ec);
}

}  // namespace mvnav::io
