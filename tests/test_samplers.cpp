// Tests of the sample sequences of ALGORITHM.md §2 (hw_model/sampler.hpp). No expected value
// below was copied from the implementation: every check is a property of the sequences
// (range, determinism, stratification, net structure, quadrature error, decorrelation).
#include "hw_model/sampler.hpp"
#include "hw_model/sampler_kinds.hpp"
#include "hw_model/sampler_sobol.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

using hab::SamplerKind;

namespace {

constexpr std::array<SamplerKind, 3> kAllKinds{SamplerKind::random, SamplerKind::halton,
                                               SamplerKind::sobol};

std::string name_of(SamplerKind kind) { return std::string(hab::to_string(kind)); }

// A coordinate of a sampler whose values are multiples of 2^-24, as a 24-bit integer.
uint32_t fixed24(float x) {
    const double scaled = static_cast<double>(x) * 16777216.0;
    REQUIRE(scaled == std::floor(scaled));
    return static_cast<uint32_t>(scaled);
}

// Whether the points (one row of 24-bit coordinates per dimension, 2^m points) form a
// (t, m, s)-net in base 2: every elementary interval of volume 2^(t-m), of every shape, holds
// exactly 2^t points.
bool is_net(const std::vector<std::vector<uint32_t>>& coords, int m, int t) {
    const int s = static_cast<int>(coords.size());
    const size_t n = coords.front().size();
    REQUIRE(n == (size_t{1} << m));
    const int k = m - t;
    std::vector<int> q(static_cast<size_t>(s), 0);
    std::vector<uint32_t> count(size_t{1} << k);
    bool ok = true;
    // Every composition q_0 + … + q_(s-1) = k, q_j >= 0: the box shape 2^-q_0 x … x 2^-q_(s-1).
    std::function<void(int, int)> visit = [&](int dim, int left) {
        if (!ok) return;
        if (dim == s - 1) {
            q[static_cast<size_t>(dim)] = left;
            std::fill(count.begin(), count.end(), 0u);
            for (size_t i = 0; i < n; ++i) {
                uint32_t cell = 0;
                for (int d = 0; d < s; ++d) {
                    const int bits = q[static_cast<size_t>(d)];
                    if (bits == 0) continue;
                    cell = (cell << bits) |
                           (coords[static_cast<size_t>(d)][i] >> (24 - bits));
                }
                ++count[cell];
            }
            for (uint32_t c : count) {
                if (c != (1u << t)) ok = false;
            }
            return;
        }
        for (int bits = 0; bits <= left; ++bits) {
            q[static_cast<size_t>(dim)] = bits;
            visit(dim + 1, left - bits);
        }
    };
    visit(0, k);
    return ok;
}

std::vector<std::vector<uint32_t>> sobol_points(const hab::Sampler& sampler,
                                                const std::vector<int>& dims, uint64_t first,
                                                uint64_t count, uint64_t stream) {
    std::vector<std::vector<uint32_t>> coords(dims.size());
    for (size_t d = 0; d < dims.size(); ++d) {
        coords[d].reserve(count);
        for (uint64_t i = first; i < first + count; ++i) {
            coords[d].push_back(fixed24(sampler.sample(i, dims[d], stream)));
        }
    }
    return coords;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
    const double n = static_cast<double>(a.size());
    double ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        ma += a[i];
        mb += b[i];
    }
    ma /= n;
    mb /= n;
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / std::sqrt(saa * sbb);
}

// (1/n) Σ t_i[dx] t_i[dy] - 1/4: the error of the first n points integrating x y over [0,1)^2.
double xy_error(const hab::Sampler& sampler, uint64_t n, uint64_t stream, int dx = 0,
                int dy = 1) {
    double sum = 0;
    for (uint64_t i = 0; i < n; ++i) {
        sum += static_cast<double>(sampler.sample(i, dx, stream)) *
               static_cast<double>(sampler.sample(i, dy, stream));
    }
    return sum / static_cast<double>(n) - 0.25;
}

}  // namespace

TEST_CASE("sampler kinds print and parse", "[sampler]") {
    for (SamplerKind kind : kAllKinds) {
        CHECK(hab::parse_sampler_kind(hab::to_string(kind)) == kind);
    }
    CHECK(hab::to_string(SamplerKind::random) == "random");
    CHECK(hab::to_string(SamplerKind::halton) == "halton");
    CHECK(hab::to_string(SamplerKind::sobol) == "sobol");
    CHECK_THROWS_AS(hab::parse_sampler_kind("owen"), std::invalid_argument);
    CHECK_THROWS_WITH(hab::parse_sampler_kind("owen"),
                      "unknown sampler 'owen' (known: random, halton, sobol)");
    CHECK_THROWS_AS(hab::parse_sampler_kind(""), std::invalid_argument);
    CHECK_THROWS_AS(hab::parse_sampler_kind("Sobol"), std::invalid_argument);
}

TEST_CASE("make_sampler checks the dimension count", "[sampler]") {
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        CHECK_THROWS_AS(hab::make_sampler(kind, 1, 0), std::invalid_argument);
        CHECK_THROWS_AS(hab::make_sampler(kind, 1, -3), std::invalid_argument);
        auto sampler = hab::make_sampler(kind, 7, 3);
        CHECK(sampler->kind() == kind);
        CHECK(sampler->seed() == 7);
        CHECK(sampler->dimensions() == 3);
    }
    // Halton has one prime base per dimension, from a table of kMaxDimensions primes.
    constexpr int max = hab::detail::HaltonSampler::kMaxDimensions;
    STATIC_REQUIRE(max >= 64);
    auto widest = hab::make_sampler(SamplerKind::halton, 1, max);
    const float last = widest->sample(12345, max - 1);
    CHECK(last >= 0.0f);
    CHECK(last < 1.0f);
    CHECK_THROWS_AS(hab::make_sampler(SamplerKind::halton, 1, max + 1), std::invalid_argument);
    using Catch::Matchers::Contains;
    CHECK_THROWS_WITH(hab::make_sampler(SamplerKind::halton, 1, max + 1),
                      Contains(std::to_string(max + 1)) && Contains(std::to_string(max)));
    // Random and Sobol' (padded) have no limit.
    CHECK_NOTHROW(hab::make_sampler(SamplerKind::random, 1, max + 1));
    CHECK_NOTHROW(hab::make_sampler(SamplerKind::sobol, 1, max + 1));
}

TEST_CASE("sample checks the dimension", "[sampler]") {
    using Catch::Matchers::Contains;
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        auto sampler = hab::make_sampler(kind, 3, 5);
        CHECK_NOTHROW(sampler->sample(0, 0));
        CHECK_NOTHROW(sampler->sample(0, 4));
        CHECK_THROWS_AS(sampler->sample(0, 5), std::out_of_range);
        CHECK_THROWS_AS(sampler->sample(0, -1), std::out_of_range);
        CHECK_THROWS_WITH(sampler->sample(0, 5), Contains("5") && Contains("dimension"));
        CHECK_THROWS_WITH(sampler->sample(0, 17), Contains("17") && Contains("5"));
        CHECK_THROWS_WITH(sampler->sample(0, -1, 9), Contains("-1") && Contains("5"));
    }
}

TEST_CASE("sobol indices must stay below 2^32", "[sampler][sobol]") {
    auto sampler = hab::make_sampler(SamplerKind::sobol, 3, 2);
    const uint64_t last = (uint64_t{1} << 32) - 1;
    CHECK_NOTHROW(sampler->sample(last, 1));
    CHECK_THROWS_AS(sampler->sample(last + 1, 0), std::out_of_range);
    CHECK_THROWS_AS(sampler->sample(~uint64_t{0}, 1, 4), std::out_of_range);
}

TEST_CASE("samples lie in the unit interval, 1 excluded", "[sampler]") {
    const std::vector<uint64_t> indices{0, 1, 2, 3, 15, 16, 17, 255, 1000, 65535, 1u << 20,
                                        (uint64_t{1} << 32) - 1};
    const std::vector<uint64_t> streams{0, 1, 2, hab::pixel_stream(511, 511),
                                        hab::pixel_stream(-1, -1), ~uint64_t{0}};
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        for (uint64_t seed : {uint64_t{0}, uint64_t{1}, ~uint64_t{0}}) {
            auto sampler = hab::make_sampler(kind, seed, 64);
            size_t bad = 0;
            auto check = [&](uint64_t i, int k, uint64_t s) {
                const float x = sampler->sample(i, k, s);
                if (!(x >= 0.0f && x < 1.0f)) ++bad;
            };
            for (uint64_t s : streams) {
                for (int k = 0; k < 64; ++k) {
                    for (uint64_t i : indices) check(i, k, s);
                    for (uint64_t i = 0; i < 200; ++i) check(i, k, s);
                }
            }
            if (kind != SamplerKind::sobol) {  // Sobol' stops at 2^32
                for (int k = 0; k < 64; ++k) {
                    for (uint64_t i : {uint64_t{1} << 40, uint64_t{1} << 63, ~uint64_t{0}}) {
                        check(i, k, 0);
                    }
                }
            }
            CHECK(bad == 0);
        }
    }
}

TEST_CASE("random and sobol samples are multiples of 2^-24", "[sampler]") {
    for (SamplerKind kind : {SamplerKind::random, SamplerKind::sobol}) {
        INFO(name_of(kind));
        auto sampler = hab::make_sampler(kind, 11, 8);
        for (uint64_t i = 0; i < 1000; ++i) {
            for (int k = 0; k < 8; ++k) fixed24(sampler->sample(i, k, i % 3));
        }
    }
}

TEST_CASE("halton values below 1 where float rounding would reach it", "[sampler][halton]") {
    // Digits far below float resolution push the double value within 2^-25 of 1 for some
    // samples; none may come out as 1.0f. Long indices have 64 digits in base 2.
    auto sampler = hab::make_sampler(SamplerKind::halton, 5, 4);
    float largest = 0.0f;
    for (uint64_t i = 0; i < (1u << 16); ++i) {
        for (uint64_t high : {uint64_t{0}, ~uint64_t{0} << 16}) {
            for (int k = 0; k < 4; ++k) {
                const float x = sampler->sample(high | i, k, 0);
                REQUIRE(x < 1.0f);
                largest = std::max(largest, x);
            }
        }
    }
    CHECK(largest > 0.9999f);
}

TEST_CASE("halton keeps a sample that rounds to 1.0f below 1", "[sampler][halton]") {
    // In base 2 the linear scramble is a digit shift, x(i) = radical_inverse(i) XOR c. The
    // index whose first 25 digits are those of ~c makes the scrambled digits 1..25 all ones,
    // a value within 2^-25 of 1 that rounds to 1.0f. c is read back from the samples: x(2^j)
    // differs from x(0) in digit j+1 only, and exceeds it when c_(j+1) = 0.
    auto sampler = hab::make_sampler(SamplerKind::halton, 0xfeedULL, 1);
    for (uint64_t s : {uint64_t{0}, uint64_t{1}, uint64_t{77}}) {
        const float x0 = sampler->sample(0, 0, s);
        uint64_t index = 0;
        for (int j = 0; j < 22; ++j) {
            if (sampler->sample(uint64_t{1} << j, 0, s) > x0) index |= uint64_t{1} << j;
        }
        // Digits 23.. are not read back: try every combination of digits 23..32.
        float largest = 0.0f;
        for (uint64_t t = 0; t < 1024; ++t) {
            const float x = sampler->sample(index | (t << 22), 0, s);
            REQUIRE(x < 1.0f);
            largest = std::max(largest, x);
        }
        INFO("stream " << s);
        CHECK(largest == std::nextafter(1.0f, 0.0f));
    }
}

TEST_CASE("random samples are uncorrelated and do not repeat", "[sampler][random]") {
    // 2^16 samples: correlations have a standard deviation of 1/256. Of 2^16 independent
    // 24-bit values about 2^32 / 2^25 = 128 pairs collide.
    auto sampler = hab::make_sampler(SamplerKind::random, 13, 3);
    for (uint64_t s : {uint64_t{0}, uint64_t{2}}) {
        INFO("stream " << s);
        std::vector<double> x0, x0_next, x1;
        std::vector<uint32_t> values;
        for (uint64_t i = 0; i < (1u << 16); ++i) {
            x0.push_back(sampler->sample(i, 0, s));
            x0_next.push_back(sampler->sample(i + 1, 0, s));
            x1.push_back(sampler->sample(i, 1, s));
            values.push_back(fixed24(sampler->sample(i, 2, s)));
        }
        CHECK(std::abs(correlation(x0, x0_next)) < 0.02);
        CHECK(std::abs(correlation(x0, x1)) < 0.02);
        std::sort(values.begin(), values.end());
        size_t repeats = 0;
        for (size_t i = 1; i < values.size(); ++i) repeats += values[i] == values[i - 1];
        CHECK(repeats < 300);
    }
}

TEST_CASE("samples are a pure function of (seed, stream, index, dimension)", "[sampler]") {
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        auto a = hab::make_sampler(kind, 0x1234abcdULL, 12);
        auto b = hab::make_sampler(kind, 0x1234abcdULL, 12);
        size_t differing = 0;
        for (uint64_t s : {uint64_t{0}, uint64_t{1}, hab::pixel_stream(40, 7)}) {
            for (uint64_t i = 0; i < 512; ++i) {
                for (int k = 0; k < 12; ++k) {
                    if (std::bit_cast<uint32_t>(a->sample(i, k, s)) !=
                        std::bit_cast<uint32_t>(b->sample(i, k, s))) {
                        ++differing;
                    }
                }
            }
        }
        CHECK(differing == 0);
        // The order of the calls does not matter either: no state is kept between them.
        const float first = a->sample(77, 5, 3);
        for (uint64_t i = 0; i < 100; ++i) (void)a->sample(i * 31, static_cast<int>(i % 12), i);
        CHECK(std::bit_cast<uint32_t>(a->sample(77, 5, 3)) == std::bit_cast<uint32_t>(first));
        // A wider sampler agrees on the dimensions both have: d is not fixed at a maximum.
        auto wide = hab::make_sampler(kind, 0x1234abcdULL, 40);
        for (uint64_t i = 0; i < 64; ++i) {
            for (int k = 0; k < 12; ++k) {
                CHECK(std::bit_cast<uint32_t>(wide->sample(i, k, 2)) ==
                      std::bit_cast<uint32_t>(a->sample(i, k, 2)));
            }
        }
    }
}

TEST_CASE("a different seed changes the sequence", "[sampler]") {
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        for (uint64_t s : {uint64_t{0}, uint64_t{5}}) {
            auto a = hab::make_sampler(kind, 1, 8);
            auto b = hab::make_sampler(kind, 2, 8);
            int equal = 0;
            const int total = 256 * 8;
            for (uint64_t i = 0; i < 256; ++i) {
                for (int k = 0; k < 8; ++k) {
                    if (a->sample(i, k, s) == b->sample(i, k, s)) ++equal;
                }
            }
            // Two independent 24-bit values collide with probability 2^-24.
            CHECK(equal <= 2);
            CHECK(equal < total);
        }
    }
}

TEST_CASE("a different stream decorrelates the coordinates", "[sampler]") {
    // Over 4096 samples the sample correlation of independent sequences has a standard
    // deviation of 1/64; 0.06 is almost 4 of them.
    for (SamplerKind kind : {SamplerKind::random, SamplerKind::sobol}) {
        INFO(name_of(kind));
        auto sampler = hab::make_sampler(kind, 99, 8);
        for (uint64_t s : {uint64_t{1}, hab::pixel_stream(3, 4)}) {
            for (int k = 0; k < 8; ++k) {
                std::vector<double> a, b;
                for (uint64_t i = 0; i < 4096; ++i) {
                    a.push_back(sampler->sample(i, k, 0));
                    b.push_back(sampler->sample(i, k, s));
                }
                INFO("stream " << s << ", dimension " << k);
                CHECK(std::abs(correlation(a, b)) < 0.06);
            }
        }
    }
}

TEST_CASE("a different stream gives independent estimates", "[sampler]") {
    // What the per-pixel baseline needs: the quadrature errors of neighbouring pixels'
    // sequences are uncorrelated. 2048 pairs of horizontally adjacent pixels each estimate
    // the integral of x y over [0,1)^2 from 16 and from 100 samples; the standard deviation of
    // the correlation of their errors is then about 1/45.
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        auto sampler = hab::make_sampler(kind, 2024, 2);
        for (uint64_t n : {uint64_t{16}, uint64_t{100}}) {
            std::vector<double> left, right, shared;
            for (int32_t p = 0; p < 2048; ++p) {
                const int32_t x = 2 * (p % 64), y = p / 64;
                left.push_back(xy_error(*sampler, n, hab::pixel_stream(x, y)));
                right.push_back(xy_error(*sampler, n, hab::pixel_stream(x + 1, y)));
            }
            INFO("n = " << n);
            CHECK(std::abs(correlation(left, right)) < 0.1);
        }
    }
}

TEST_CASE("sobol padding dimensions are decorrelated from the first four", "[sampler][sobol]") {
    // Dimension k + 4 reuses Sobol' dimension k with another index shuffle.
    auto sampler = hab::make_sampler(SamplerKind::sobol, 42, 12);
    for (int k = 0; k < 8; ++k) {
        std::vector<double> a, b;
        for (uint64_t i = 0; i < 4096; ++i) {
            a.push_back(sampler->sample(i, k, 0));
            b.push_back(sampler->sample(i, k + 4, 0));
        }
        INFO("dimensions " << k << " and " << k + 4);
        CHECK(std::abs(correlation(a, b)) < 0.06);
    }
}

TEST_CASE("random samples average to one half", "[sampler][random]") {
    auto sampler = hab::make_sampler(SamplerKind::random, 8, 4);
    for (uint64_t s : {uint64_t{0}, uint64_t{7}}) {
        for (int k = 0; k < 4; ++k) {
            double sum = 0;
            for (uint64_t i = 0; i < (1u << 16); ++i) sum += sampler->sample(i, k, s);
            INFO("stream " << s << ", dimension " << k);
            CHECK(std::abs(sum / 65536.0 - 0.5) < 0.01);
        }
    }
}

TEST_CASE("sobol prefixes are (0, m, 2)-nets", "[sampler][sobol]") {
    auto sampler = hab::make_sampler(SamplerKind::sobol, 31337, 8);
    for (uint64_t s : {uint64_t{0}, uint64_t{1}, hab::pixel_stream(100, 200)}) {
        for (const std::vector<int>& dims : {std::vector<int>{0, 1}, std::vector<int>{4, 5}}) {
            for (int m = 1; m <= 10; ++m) {
                INFO("stream " << s << ", dimensions " << dims[0] << "," << dims[1]
                               << ", m = " << m);
                CHECK(is_net(sobol_points(*sampler, dims, 0, uint64_t{1} << m, s), m, 0));
            }
        }
    }
}

TEST_CASE("aligned sobol blocks are (0, m, 2)-nets after the index shuffle",
          "[sampler][sobol]") {
    auto sampler = hab::make_sampler(SamplerKind::sobol, 5, 8);
    for (uint64_t s : {uint64_t{0}, uint64_t{3}}) {
        for (const std::vector<int>& dims : {std::vector<int>{0, 1}, std::vector<int>{4, 5}}) {
            for (int m = 1; m <= 10; ++m) {
                const uint64_t size = uint64_t{1} << m;
                for (uint64_t j : {uint64_t{1}, uint64_t{2}, uint64_t{7}, uint64_t{1000}}) {
                    INFO("stream " << s << ", dimensions " << dims[0] << "," << dims[1]
                                   << ", block " << j << " of size 2^" << m);
                    CHECK(is_net(sobol_points(*sampler, dims, j * size, size, s), m, 0));
                }
                // The last aligned block below 2^32.
                const uint64_t last = (uint64_t{1} << 32) - size;
                CHECK(is_net(sobol_points(*sampler, dims, last, size, s), m, 0));
            }
        }
        // A block that is not aligned generally is no net: the shuffle did move the points.
        int non_nets = 0;
        for (uint64_t first = 1; first < 8; ++first) {
            if (!is_net(sobol_points(*sampler, {0, 1}, first, 256, s), 8, 0)) ++non_nets;
        }
        CHECK(non_nets > 0);
    }
}

TEST_CASE("sobol dimensions are (0, 1)-sequences and 4D prefixes are (3, m, 4)-nets",
          "[sampler][sobol]") {
    // Each Sobol' dimension alone is stratified at every power of two; the four dimensions of
    // primitive polynomials of degree 1, 1, 2, 3 form a (t, 4)-sequence with t = 0+0+1+2 = 3.
    // This checks the generator matrices of dimensions 2 and 3 too.
    auto sampler = hab::make_sampler(SamplerKind::sobol, 77, 8);
    for (uint64_t s : {uint64_t{0}, uint64_t{9}}) {
        for (int m = 1; m <= 12; ++m) {
            for (int k = 0; k < 8; ++k) {
                INFO("stream " << s << ", dimension " << k << ", m = " << m);
                CHECK(is_net(sobol_points(*sampler, {k}, 0, uint64_t{1} << m, s), m, 0));
            }
        }
        for (int m = 3; m <= 10; ++m) {
            for (const std::vector<int>& dims :
                 {std::vector<int>{0, 1, 2, 3}, std::vector<int>{4, 5, 6, 7}}) {
                INFO("stream " << s << ", dimensions from " << dims[0] << ", m = " << m);
                CHECK(is_net(sobol_points(*sampler, dims, 0, uint64_t{1} << m, s), m, 3));
            }
        }
        // Pairs with dimension 2 or 3: t is at most the sum of (degree - 1).
        for (int m = 3; m <= 10; ++m) {
            INFO("stream " << s << ", m = " << m);
            CHECK(is_net(sobol_points(*sampler, {0, 2}, 0, uint64_t{1} << m, s), m, 1));
            CHECK(is_net(sobol_points(*sampler, {1, 3}, 0, uint64_t{1} << m, s), m, 2));
            CHECK(is_net(sobol_points(*sampler, {2, 3}, 0, uint64_t{1} << m, s), m, 3));
        }
    }
}

TEST_CASE("long sobol prefixes stay stratified", "[sampler][sobol]") {
    // Up to 2^20 points: every index bit below 20 must enter the generator matrix product.
    auto sampler = hab::make_sampler(SamplerKind::sobol, 4, 8);
    for (int k : {0, 1, 2, 3, 5}) {
        const auto coords = sobol_points(*sampler, {k}, 0, uint64_t{1} << 20, 0);
        for (int m = 13; m <= 20; ++m) {
            std::vector<uint8_t> seen(size_t{1} << m, 0);
            int repeats = 0;
            for (size_t i = 0; i < (size_t{1} << m); ++i) {
                repeats += seen[coords[0][i] >> (24 - m)]++ != 0;
            }
            INFO("dimension " << k << ", m = " << m);
            CHECK(repeats == 0);
        }
    }
    for (int m : {14, 17}) {
        INFO("m = " << m);
        CHECK(is_net(sobol_points(*sampler, {0, 1}, 0, uint64_t{1} << m, 2), m, 0));
    }
}

TEST_CASE("halton prefixes are stratified in every base", "[sampler][halton]") {
    // The first b^m points of a dimension of base b lie one in each [j/b^m, (j+1)/b^m): the
    // digit scrambles are permutations, so they keep the radical inverse's stratification.
    constexpr int max = hab::detail::HaltonSampler::kMaxDimensions;
    auto sampler = hab::make_sampler(SamplerKind::halton, 2718, max);
    for (uint64_t s : {uint64_t{0}, uint64_t{1}, hab::pixel_stream(17, 3)}) {
        for (int k : {0, 1, 2, 3, 4, 5, 10, 31, 63, max - 1}) {
            const uint64_t b = static_cast<uint64_t>(hab::detail::HaltonSampler::base(k));
            for (uint64_t cells = b; cells <= 20000; cells *= b) {
                for (uint64_t first : {uint64_t{0}, uint64_t{12345}}) {
                    // Any run of b^m consecutive indices is stratified, not just the prefix.
                    std::vector<int> count(cells, 0);
                    for (uint64_t i = first; i < first + cells; ++i) {
                        const double x = sampler->sample(i, k, s);
                        ++count[static_cast<size_t>(x * static_cast<double>(cells))];
                    }
                    int wrong = 0;
                    for (int c : count) wrong += c != 1;
                    INFO("stream " << s << ", dimension " << k << ", base " << b << ", "
                                   << cells << " points from " << first);
                    CHECK(wrong == 0);
                }
            }
        }
    }
}

TEST_CASE("halton bases are the primes in order", "[sampler][halton]") {
    // Checked against trial division here; the table must hold at least 64.
    int k = 0;
    for (int candidate = 2; k < hab::detail::HaltonSampler::kMaxDimensions; ++candidate) {
        bool prime = true;
        for (int d = 2; d * d <= candidate; ++d) prime = prime && candidate % d != 0;
        if (prime) {
            INFO("dimension " << k);
            REQUIRE(hab::detail::HaltonSampler::base(k) == candidate);
            ++k;
        }
    }
    CHECK(k >= 64);
}

TEST_CASE("halton 2D prefixes are stratified in mixed boxes", "[sampler][halton]") {
    // The first 2^a 3^c points hold one point in each box of size 2^-a x 3^-c (Chinese
    // remainder theorem), scrambled or not.
    auto sampler = hab::make_sampler(SamplerKind::halton, 3, 2);
    for (uint64_t s : {uint64_t{0}, uint64_t{8}}) {
        for (int a = 0; a <= 6; ++a) {
            for (int c = 0; c <= 4; ++c) {
                const uint64_t nx = uint64_t{1} << a;
                uint64_t ny = 1;
                for (int j = 0; j < c; ++j) ny *= 3;
                std::vector<int> count(nx * ny, 0);
                for (uint64_t i = 0; i < nx * ny; ++i) {
                    const auto cx = static_cast<uint64_t>(
                        static_cast<double>(sampler->sample(i, 0, s)) * static_cast<double>(nx));
                    const auto cy = static_cast<uint64_t>(
                        static_cast<double>(sampler->sample(i, 1, s)) * static_cast<double>(ny));
                    ++count[cy * nx + cx];
                }
                int wrong = 0;
                for (int n : count) wrong += n != 1;
                INFO("stream " << s << ", boxes 2^-" << a << " x 3^-" << c);
                CHECK(wrong == 0);
            }
        }
    }
}

TEST_CASE("every prefix integrates x y", "[sampler]") {
    // Exact value 1/4. Random: the standard deviation at 4096 samples is sqrt(7/144)/64, about
    // 0.0034. Low-discrepancy sequences do much better on dimensions that were built together:
    // for Sobol' that is within a group of 4; dimensions of different groups (here 2 and 5)
    // are paired by independent index shuffles, Burley's padding, which integrates like Latin
    // hypercube sampling (standard deviation (1/12)/64 ~ 0.0013 here), so only the loose bound.
    for (SamplerKind kind : kAllKinds) {
        INFO(name_of(kind));
        auto sampler = hab::make_sampler(kind, 12345, 6);
        for (uint64_t s : {uint64_t{0}, uint64_t{1}, hab::pixel_stream(64, 64)}) {
            for (const std::array<int, 2>& dims :
                 {std::array<int, 2>{0, 1}, std::array<int, 2>{4, 5}, std::array<int, 2>{2, 5}}) {
                INFO("stream " << s << ", dimensions " << dims[0] << "," << dims[1]);
                const double e16 = std::abs(xy_error(*sampler, 16, s, dims[0], dims[1]));
                const double e256 = std::abs(xy_error(*sampler, 256, s, dims[0], dims[1]));
                const double e4096 = std::abs(xy_error(*sampler, 4096, s, dims[0], dims[1]));
                INFO("errors " << e16 << ", " << e256 << ", " << e4096);
                CHECK(e16 < 0.2);
                CHECK(e256 < 0.05);
                CHECK(e4096 < 0.01);
                const bool same_group = dims[0] / 4 == dims[1] / 4;
                if (kind == SamplerKind::halton || (kind == SamplerKind::sobol && same_group)) {
                    CHECK(e256 < 0.01);
                    CHECK(e4096 < 1e-3);
                }
            }
        }
    }
}

TEST_CASE("prefixes of any length are quadratures", "[sampler]") {
    // N_l is rarely a power of two (ALGORITHM.md §8): lengths in between must work too. The
    // error of these low-discrepancy prefixes stays within a few times 1/n (the discrepancy
    // bound is O(log^2 n / n)); random sampling's O(n^-1/2) does not, which the last check
    // confirms so that this bound means something.
    auto exceeds = [](const hab::Sampler& sampler) {
        int count = 0;
        for (uint64_t n : {uint64_t{3}, uint64_t{10}, uint64_t{100}, uint64_t{1000},
                           uint64_t{3000}}) {
            for (uint64_t s = 0; s < 10; ++s) {
                const double error = std::abs(xy_error(sampler, n, s));
                if (error >= 3.0 / static_cast<double>(n)) {
                    UNSCOPED_INFO("n = " << n << ", stream " << s << ": error " << error);
                    ++count;
                }
            }
        }
        return count;
    };
    for (SamplerKind kind : {SamplerKind::halton, SamplerKind::sobol}) {
        INFO(name_of(kind));
        CHECK(exceeds(*hab::make_sampler(kind, 6, 2)) == 0);
    }
    CHECK(exceeds(*hab::make_sampler(SamplerKind::random, 6, 2)) > 10);
}

TEST_CASE("sobol split into stream seed words and a 32-bit coordinate is the sampler", "[sampler][sobol]") {
    using namespace hab;
    // The device form (hw_model/sampler_sobol.hpp, shaders/sobol.glsl) must give the same bits.
    for (const int dims : {1, 4, 5, 7, 9}) {
        const auto s = make_sampler(SamplerKind::sobol, 42, dims);
        std::vector<uint32_t> words(static_cast<size_t>(sobol_seed_words(dims)));
        const int groups = sobol_seed_words(dims) - dims;
        REQUIRE(groups == (dims + 3) / 4);
        for (const uint64_t stream : {uint64_t{0}, pixel_stream(0, 0), pixel_stream(513, 77), ~uint64_t{0}}) {
            sobol_stream_seeds(42, stream, dims, words);
            for (const uint32_t i : {0u, 1u, 2u, 3u, 255u, 256u, 65537u, 0x7fffffffu, 0xfffffffeu, 0xffffffffu}) {
                for (int d = 0; d < dims; ++d) {
                    INFO("dims " << dims << " stream " << stream << " index " << i << " dimension " << d);
                    const float split = sobol_coordinate(i, d, words[static_cast<size_t>(d / 4)],
                                                         words[static_cast<size_t>(groups + d)]);
                    CHECK(std::bit_cast<uint32_t>(split) == std::bit_cast<uint32_t>(s->sample(i, d, stream)));
                }
            }
        }
    }
    // Dimension 0's generator matrix is the bit reversal (van der Corput).
    for (int j = 0; j < kSobolBits; ++j) CHECK(sobol_directions()[0][static_cast<size_t>(j)] == 1u << (31 - j));
    CHECK(make_sampler(SamplerKind::sobol, 1, 4)->is_sobol_sequence());
    CHECK_FALSE(make_sampler(SamplerKind::halton, 1, 4)->is_sobol_sequence());
    CHECK_FALSE(make_sampler(SamplerKind::random, 1, 4)->is_sobol_sequence());
    std::vector<uint32_t> short_words(4);
    CHECK_THROWS_AS(sobol_stream_seeds(1, 0, 4, short_words), std::invalid_argument);
}
