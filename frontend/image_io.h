// Reading and writing images with errors that name the file.
#ifndef COLLINEAR_FRONTEND_IMAGE_IO_H_
#define COLLINEAR_FRONTEND_IMAGE_IO_H_

#include <string>

#include <opencv2/core.hpp>

namespace collinear {

// Reads an image as stored (8-bit grey or colour); throws InputError naming the path when it
// cannot be read.
cv::Mat ReadImage(const std::string& path);

// Writes an image atomically (a temporary file in the same folder, then rename); throws
// InputError naming the path when it cannot be written.
void WriteImageAtomic(const std::string& path, const cv::Mat& image);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_IMAGE_IO_H_
