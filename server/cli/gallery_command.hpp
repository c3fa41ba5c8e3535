// `vantage gallery MODELS_DIR OUT_DIR`: every model found under MODELS_DIR through the pipeline,
// with its regions of interest, its chosen views and, for comparison, the fixed directions other
// thumbnailers use; OUT_DIR/index.html (static, opens from disk) and OUT_DIR/contact-sheet.png.
#pragma once

#include <string>

namespace vantage::cli {

struct GalleryOptions {
    int size = 160;             // pixels per image
    int samplesPerPixel = 10;
};

/// Returns the number of models that failed (their rows show the error; the run goes on).
int runGallery(const std::string& modelsDir, const std::string& outDir, const GalleryOptions& = {});

}  // namespace vantage::cli
