// One frame of a recorded dataset as the pipeline sees it: decoded to grey
// and flat-field corrected. For the offline tools (error-surface,
// optimizers); replay has its own reader thread.
#pragma once

#include <cstddef>

#include "dataset/euroc_dataset.h"
#include "drivers/mjpeg_decoder.h"
#include "vo/flat_field.h"
#include "vo/image.h"

namespace suelo {

// Decodes frame k of ds into img (ds.width x ds.height). False, printed as
// "suelo TOOL: path: reason", when the file cannot be read or decoded.
bool load_dataset_frame(const hal::EurocDataset& ds, size_t k, drivers::MjpegDecoder& dec,
                        const vo::FlatField& flat, vo::Image& img, const char* tool);

}  // namespace suelo
