// Output files that are never half-written: everything goes to a temporary file beside the
// target, which is renamed over the target only on Commit(). A job that fails (or throws) before
// Commit() leaves no output file behind, and an earlier file of the same name untouched.
#ifndef COLLINEAR_ESTIMATION_ATOMIC_FILE_H_
#define COLLINEAR_ESTIMATION_ATOMIC_FILE_H_

#include <fstream>
#include <string>

namespace collinear {

class AtomicFile {
 public:
  // Opens a temporary file in the target's folder; throws InputError naming the path when the
  // folder does not exist or is not writable.
  explicit AtomicFile(std::string path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Removes the temporary file unless committed.
  ~AtomicFile();

  std::ostream& stream() { return out_; }
  const std::string& path() const { return path_; }
  // Flushes, closes and renames onto the target; throws InputError when any write failed.
  void Commit();

 private:
  std::string path_;
  std::string tmp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

// Writes text to path atomically.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// Creates a folder's parents as needed; throws InputError naming the folder on failure.
void EnsureParentDirectory(const std::string& path);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_ATOMIC_FILE_H_
