// Image error as a viewer sees it, shared by bench_render --quality and compare_baseline:
// display-space RMSE and SSIM of images already tone-mapped and sRGB-encoded, premultiplied by
// their alpha (over black), values 0..1.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace vantage::bench {

/// An image as displayed: sRGB values × alpha, and the alpha (what the model covers).
struct DisplayImage {
    int width = 0, height = 0;
    std::vector<std::array<float, 3>> rgb;  // width × height, rows top to bottom
    std::vector<float> alpha;               // width × height
};

/// Root-mean-square difference of the displayed values over every pixel and channel.
inline double displayRmse(const DisplayImage& a, const DisplayImage& b) {
    double sum = 0;
    const size_t n = a.rgb.size();
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
            const double d = double(a.rgb[i][size_t(c)]) - double(b.rgb[i][size_t(c)]);
            sum += d * d / 3;
        }
    return n ? std::sqrt(sum / double(n)) : 0;
}

/// Mean SSIM (Wang, Bovik, Sheikh and Simoncelli 2004: an 11 × 11 Gaussian window of σ = 1.5,
/// K1 = 0.01, K2 = 0.03, dynamic range 1) of the displayed luminance, over the pixels the
/// reference `a` covers (the empty background would count as perfect). Written here: neither
/// OpenImageIO nor libpng has SSIM, and the formula is a few lines of separable blurs.
inline double displaySsim(const DisplayImage& a, const DisplayImage& b) {
    const int w = a.width, h = a.height;
    const size_t n = size_t(w) * size_t(h);
    std::vector<double> x(n), y(n);
    auto luma = [](const std::array<float, 3>& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
    for (size_t i = 0; i < n; ++i) x[i] = luma(a.rgb[i]), y[i] = luma(b.rgb[i]);
    double kernel[11], ksum = 0;
    for (int k = -5; k <= 5; ++k) ksum += kernel[k + 5] = std::exp(-k * k / (2 * 1.5 * 1.5));
    for (double& k : kernel) k /= ksum;
    auto blur = [&](const std::vector<double>& in) {  // separable, clamped at the borders
        std::vector<double> tmp(n), out(n);
        for (int r = 0; r < h; ++r)
            for (int c = 0; c < w; ++c) {
                double s = 0;
                for (int k = -5; k <= 5; ++k) s += kernel[k + 5] * in[size_t(r) * size_t(w) + size_t(std::clamp(c + k, 0, w - 1))];
                tmp[size_t(r) * size_t(w) + size_t(c)] = s;
            }
        for (int r = 0; r < h; ++r)
            for (int c = 0; c < w; ++c) {
                double s = 0;
                for (int k = -5; k <= 5; ++k) s += kernel[k + 5] * tmp[size_t(std::clamp(r + k, 0, h - 1)) * size_t(w) + size_t(c)];
                out[size_t(r) * size_t(w) + size_t(c)] = s;
            }
        return out;
    };
    std::vector<double> xx(n), yy(n), xy(n);
    for (size_t i = 0; i < n; ++i) xx[i] = x[i] * x[i], yy[i] = y[i] * y[i], xy[i] = x[i] * y[i];
    const std::vector<double> mx = blur(x), my = blur(y), sxx = blur(xx), syy = blur(yy), sxy = blur(xy);
    const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    double sum = 0;
    size_t counted = 0;
    for (size_t i = 0; i < n; ++i) {
        if (a.alpha[i] <= 0) continue;
        const double vx = sxx[i] - mx[i] * mx[i], vy = syy[i] - my[i] * my[i], cov = sxy[i] - mx[i] * my[i];
        sum += (2 * mx[i] * my[i] + c1) * (2 * cov + c2) / ((mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2));
        ++counted;
    }
    return counted ? sum / double(counted) : 1;
}

}  // namespace vantage::bench
