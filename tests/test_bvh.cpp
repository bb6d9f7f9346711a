// The ray-cast pass's BVH (raster/bvh.hpp) against testing every triangle in order, on the CPU
// reference of the shader's arithmetic: the same nearest triangle, t and barycentrics, and the
// same shadow answers, on random soups, degenerate triangles, one triangle and 10^6 triangles.
// (tests/test_vulkan_renderer.cpp checks the shader's BVH path against its brute-force path.)
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "raster/bvh.hpp"

using hab::Bvh;
using hab::BvhHit;
using hab::BvhPoint;
using hab::BvhRay;
using hab::BvhTriangle;

namespace {

std::vector<uint32_t> all_of(size_t n) {
    std::vector<uint32_t> which(n);
    std::iota(which.begin(), which.end(), 0u);
    return which;
}

BvhPoint random_point(std::mt19937& rng, float extent) {
    std::uniform_real_distribution<float> u(-extent, extent);
    return {u(rng), u(rng), u(rng)};
}

// Triangles of random size scattered in a cube: small ones (a mesh), a few large (walls).
std::vector<BvhTriangle> random_soup(std::mt19937& rng, size_t n) {
    std::vector<BvhTriangle> soup(n);
    std::uniform_real_distribution<float> size(0.0f, 1.0f);
    for (BvhTriangle& t : soup) {
        const BvhPoint c = random_point(rng, 10.0f);
        const float s = size(rng) < 0.05f ? 8.0f : 0.6f * size(rng);
        for (BvhPoint& p : t.p) {
            const BvhPoint d = random_point(rng, s);
            p = {c[0] + d[0], c[1] + d[1], c[2] + d[2]};
        }
    }
    return soup;
}

BvhRay random_ray(std::mt19937& rng) {
    BvhPoint d = random_point(rng, 1.0f);
    const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (float& c : d) c /= len;
    return {random_point(rng, 12.0f), d};
}

void check_same_hits(const std::vector<BvhTriangle>& tris, const std::vector<BvhRay>& rays, int skip_first = -1,
                     int skip_end = -1) {
    const std::vector<uint32_t> which = all_of(tris.size());
    const Bvh bvh = hab::build_bvh(tris, which);
    REQUIRE(bvh.order.size() == tris.size());
    size_t hits = 0, occluded = 0;
    for (const BvhRay& ray : rays) {
        const BvhHit a = hab::nearest_hit_brute_force(tris, which, ray, 0.0f, 1e30f);
        const BvhHit b = hab::nearest_hit_bvh(bvh, tris, ray, 0.0f, 1e30f);
        REQUIRE(a.triangle == b.triangle);
        REQUIRE(a.t == b.t);
        REQUIRE(a.u == b.u);
        REQUIRE(a.v == b.v);
        hits += a.triangle >= 0;
        const float t_max = a.triangle >= 0 ? a.t * 1.5f : 30.0f;
        const bool oa = hab::occluded_brute_force(tris, which, ray, 1e-4f, t_max, skip_first, skip_end);
        REQUIRE(oa == hab::occluded_bvh(bvh, tris, ray, 1e-4f, t_max, skip_first, skip_end));
        occluded += oa;
    }
    // The rays test something: some hit, some miss.
    CHECK(hits > 0);
    CHECK(hits < rays.size());
    CHECK(occluded > 0);
}

}  // namespace

TEST_CASE("BVH hits equal the in-order loop on random triangle soups", "[bvh]") {
    std::mt19937 rng(12345);
    for (const size_t n : {2u, 7u, 64u, 1000u, 20000u}) {
        const std::vector<BvhTriangle> soup = random_soup(rng, n);
        std::vector<BvhRay> rays(2000);
        for (BvhRay& r : rays) r = random_ray(rng);
        check_same_hits(soup, rays, 0, static_cast<int>(n / 3));
    }
}

TEST_CASE("BVH ties: coincident triangles give the lowest index, as the loop does", "[bvh]") {
    std::mt19937 rng(7);
    std::vector<BvhTriangle> soup = random_soup(rng, 300);
    // Copies of earlier triangles later in the list, and a quad's shared diagonal hit exactly.
    for (size_t k = 0; k < 100; ++k) soup.push_back(soup[k * 2]);
    soup.push_back({{BvhPoint{-1, -1, 5}, BvhPoint{1, -1, 5}, BvhPoint{1, 1, 5}}});
    soup.push_back({{BvhPoint{-1, -1, 5}, BvhPoint{1, 1, 5}, BvhPoint{-1, 1, 5}}});
    std::vector<BvhRay> rays(3000);
    for (BvhRay& r : rays) r = random_ray(rng);
    for (int k = 0; k < 50; ++k) {
        const float s = -0.9f + 1.8f * static_cast<float>(k) / 49.0f;
        rays.push_back({{s, s, 0.0f}, {0.0f, 0.0f, 1.0f}});  // along the diagonal the two triangles share
    }
    check_same_hits(soup, rays);
}

TEST_CASE("BVH with degenerate triangles, axis-aligned rays and one triangle", "[bvh]") {
    std::mt19937 rng(99);
    std::vector<BvhTriangle> soup = random_soup(rng, 500);
    for (size_t k = 0; k < 100; ++k) {
        BvhTriangle t = soup[k];
        t.p[2] = t.p[1];  // two corners equal: a segment
        soup.push_back(t);
        BvhTriangle c = soup[k];
        for (size_t i = 0; i < 3; ++i) c.p[2][i] = 0.5f * (c.p[0][i] + c.p[1][i]);  // collinear
        soup.push_back(c);
        soup.push_back({{c.p[0], c.p[0], c.p[0]}});  // a point
    }
    std::vector<BvhRay> rays(2000);
    for (BvhRay& r : rays) {
        r = random_ray(rng);
        r.direction = {0.0f, 0.0f, 0.0f};
        r.direction[rng() % 3] = (rng() & 1) ? 1.0f : -1.0f;  // axis-aligned: zero components
    }
    for (int k = 0; k < 2000; ++k) rays.push_back(random_ray(rng));
    check_same_hits(soup, rays);

    const std::vector<BvhTriangle> one = {{{BvhPoint{-1, -1, 0}, BvhPoint{1, -1, 0}, BvhPoint{0, 1, 0}}}};
    const Bvh bvh = hab::build_bvh(one, all_of(1));
    REQUIRE(bvh.nodes.size() == 1);
    CHECK(bvh.nodes[0].count == 1);
    const BvhRay down{{0.0f, 0.0f, 2.0f}, {0.0f, 0.0f, -1.0f}};
    const BvhHit hit = hab::nearest_hit_bvh(bvh, one, down, 0.0f, 1e30f);
    CHECK(hit.triangle == 0);
    CHECK(hit.t == 2.0f);
    const BvhRay away{{0.0f, 0.0f, 2.0f}, {0.0f, 0.0f, 1.0f}};
    CHECK(hab::nearest_hit_bvh(bvh, one, away, 0.0f, 1e30f).triangle == -1);
    CHECK(hab::build_bvh(one, {}).nodes.empty());
    CHECK(hab::nearest_hit_bvh(hab::build_bvh(one, {}), one, down, 0.0f, 1e30f).triangle == -1);
}

TEST_CASE("BVH over a subset keeps the input's triangle indices", "[bvh]") {
    std::mt19937 rng(3);
    const std::vector<BvhTriangle> soup = random_soup(rng, 400);
    std::vector<uint32_t> odd;
    for (uint32_t k = 1; k < soup.size(); k += 2) odd.push_back(k);
    const Bvh bvh = hab::build_bvh(soup, odd);
    for (int k = 0; k < 2000; ++k) {
        const BvhRay ray = random_ray(rng);
        const BvhHit a = hab::nearest_hit_brute_force(soup, odd, ray, 0.0f, 1e30f);
        const BvhHit b = hab::nearest_hit_bvh(bvh, soup, ray, 0.0f, 1e30f);
        REQUIRE(a.triangle == b.triangle);
        REQUIRE(a.t == b.t);
        if (a.triangle >= 0) REQUIRE(a.triangle % 2 == 1);
    }
}

TEST_CASE("BVH of 10^6 triangles: bounded depth and leaves, every triangle once, the same hits", "[bvh]") {
    std::mt19937 rng(2024);
    const std::vector<BvhTriangle> soup = random_soup(rng, 1000000);
    const std::vector<uint32_t> which = all_of(soup.size());
    const Bvh bvh = hab::build_bvh(soup, which);
    CHECK(bvh.depth <= HAB_BVH_MAX_DEPTH);
    CHECK(bvh.order.size() == soup.size());
    std::vector<uint32_t> seen(soup.size(), 0);
    for (const uint32_t k : bvh.order) ++seen[k];
    CHECK(std::all_of(seen.begin(), seen.end(), [](uint32_t c) { return c == 1; }));
    for (const hab::BvhNode& n : bvh.nodes) {
        if (n.count > 0) REQUIRE(n.count <= hab::BvhBuildOptions{}.max_leaf_triangles);
    }
    for (int k = 0; k < 10; ++k) {  // (each brute-force ray tests all 10^6: seconds under the sanitizers)
        const BvhRay ray = random_ray(rng);
        const BvhHit a = hab::nearest_hit_brute_force(soup, which, ray, 0.0f, 1e30f);
        const BvhHit b = hab::nearest_hit_bvh(bvh, soup, ray, 0.0f, 1e30f);
        REQUIRE(a.triangle == b.triangle);
        REQUIRE(a.t == b.t);
    }
}

TEST_CASE("BVH refuses bad input", "[bvh]") {
    std::vector<BvhTriangle> soup = {{{BvhPoint{0, 0, 0}, BvhPoint{1, 0, 0}, BvhPoint{0, 1, 0}}}};
    CHECK_THROWS_AS(hab::build_bvh(soup, {1}), std::invalid_argument);
    soup[0].p[1][0] = std::nanf("");
    CHECK_THROWS_AS(hab::build_bvh(soup, {0}), std::invalid_argument);
    hab::BvhBuildOptions bad;
    bad.max_depth = HAB_BVH_MAX_DEPTH + 1;
    CHECK_THROWS_AS(hab::build_bvh({}, {}, bad), std::invalid_argument);
    for (const double cost : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
        hab::BvhBuildOptions bad_cost;
        bad_cost.traversal_cost = cost;
        CHECK_THROWS_AS(hab::build_bvh({}, {}, bad_cost), std::invalid_argument);
    }
}
