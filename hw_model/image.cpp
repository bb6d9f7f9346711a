#include "hw_model/image.hpp"

#include <cmath>
#include <string>

namespace hab {

double rmse_in_rect(const Image& image, const Image& reference, int x0, int y0, int x1, int y1) {
    if (image.width != reference.width || image.height != reference.height) {
        throw std::invalid_argument("image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                    " but the reference is " + std::to_string(reference.width) + "x" +
                                    std::to_string(reference.height));
    }
    if (x0 < 0 || y0 < 0 || x1 > image.width || y1 > image.height || x0 >= x1 || y0 >= y1) {
        throw std::invalid_argument("RMSE rectangle is empty or outside the image");
    }
    double sum = 0.0;
    for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
            for (int c = 0; c < kChannels; ++c) {
                const double d = static_cast<double>(image.at(x, y)[c]) - static_cast<double>(reference.at(x, y)[c]);
                sum += d * d;
            }
        }
    }
    const double count = static_cast<double>(x1 - x0) * static_cast<double>(y1 - y0) * kChannels;
    return std::sqrt(sum / count);
}

double rmse(const Image& image, const Image& reference) {
    return rmse_in_rect(image, reference, 0, 0, image.width, image.height);
}

}  // namespace hab
