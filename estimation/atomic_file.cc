#include "estimation/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>

#include "estimation/errors.h"

namespace collinear {
namespace {
std::atomic<int> g_counter{0};
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw InputError("", 0, "", "empty output path");
  const std::filesystem::path p(path_);
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError(path_, 0, "", "the output folder '" + dir.string() + "' does not exist");
  }
  tmp_path_ = (dir / ("." + p.filename().string() + ".tmp." + std::to_string(getpid()) + "." +
                      std::to_string(g_counter++)))
                  .string();
  out_.open(tmp_path_, std::ios::out | std::ios::trunc);
  if (!out_) throw InputError(path_, 0, "", "cannot write in the output folder");
  out_.precision(17);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::remove(tmp_path_.c_str());
  }
}

void AtomicFile::Commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) {
    std::remove(tmp_path_.c_str());
    committed_ = true;
    throw InputError(path_, 0, "", "writing failed (disk full?)");
  }
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    std::remove(tmp_path_.c_str());
    committed_ = true;
    throw InputError(path_, 0, "", "cannot rename the temporary file onto the output");
  }
  committed_ = true;
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  AtomicFile file(path);
  file.stream() << contents;
  file.Commit();
}

void EnsureParentDirectory(const std::string& path) {
  const std::filesystem::path p(path);
  if (!p.has_parent_path()) return;
  std::error_code ec;
  std::filesystem::create_directories(p.parent_path(), ec);
  if (ec) throw InputError(path, 0, "", "cannot create folder '" + p.parent_path().string() + "'");
}

}  // namespace collinear
