#pragma once
// FLIP (NVIDIA's reference implementation, PyPI flip-evaluator) of an image against a master,
// in its LDR mode on the display images (ALGORITHM.md §11), through tools/flip_error.py.
#include <optional>
#include <string>

#include "hw_model/image.hpp"

namespace hab::cli {

struct FlipResult {
    std::optional<double> mean;  // the mean FLIP error, when it could be computed
    std::string problem;         // why not, otherwise
};

// The Python that runs it: $HAB_PYTHON, else the checkout's .venv/bin/python.
FlipResult flip_error(const Image& image, const Image& master);

}  // namespace hab::cli
