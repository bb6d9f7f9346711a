#include <catch2/catch.hpp>

#include <set>
#include <utility>

#include "hw_model/lattice.hpp"

using hab::Lattice;
using hab::Pixel;

TEST_CASE("padded size follows W' = ceil((W-1)/2^m) 2^m + 1", "[lattice]") {
    CHECK(hab::padded_extent(1, 4) == 1);
    CHECK(hab::padded_extent(17, 4) == 17);
    CHECK(hab::padded_extent(18, 4) == 33);
    CHECK(hab::padded_extent(16, 4) == 17);
    CHECK(hab::padded_extent(512, 8) == 513);
    CHECK(hab::padded_extent(300, 0) == 300);
    const Lattice scanline(100, 1, 5);
    CHECK(scanline.padded_width() == 129);
    CHECK(scanline.padded_height() == 1);
}

TEST_CASE("bad lattice sizes are rejected", "[lattice]") {
    CHECK_THROWS_AS(Lattice(0, 5, 2), std::invalid_argument);
    CHECK_THROWS_AS(Lattice(5, -1, 2), std::invalid_argument);
    CHECK_THROWS_AS(Lattice(5, 5, -1), std::invalid_argument);
    CHECK_THROWS_AS(Lattice(5, 5, Lattice::kMaxLevels + 1), std::invalid_argument);
}

TEST_CASE("the new points of all levels partition the padded image", "[lattice]") {
    for (auto [w, h, m] : {std::tuple{1, 1, 3}, std::tuple{2, 2, 1}, std::tuple{33, 1, 5}, std::tuple{1, 20, 2},
                           std::tuple{37, 21, 3}, std::tuple{16, 16, 4}}) {
        const Lattice lat(w, h, m);
        std::set<std::pair<int, int>> seen;
        int64_t total = 0;
        for (int l = 0; l <= m; ++l) {
            const auto delta = lat.new_points(l);
            total += static_cast<int64_t>(delta.size());
            for (const Pixel& p : delta) {
                CHECK(lat.level_of(p) == l);
                CHECK(seen.insert({p.x, p.y}).second);
            }
            CHECK(static_cast<int64_t>(lat.lattice_points(l).size()) == lat.points(l));
            if (l > 0) CHECK(lat.points(l) - lat.points(l - 1) == static_cast<int64_t>(delta.size()));
        }
        CHECK(total == lat.padded_pixels());
    }
}

TEST_CASE("neighbours lie on the coarser lattice in the canonical order", "[lattice]") {
    const Lattice lat(9, 9, 2);  // strides 4, 2, 1
    const auto horizontal = lat.neighbours({2, 4});
    REQUIRE(horizontal.count == 2);
    CHECK(horizontal.q[0] == Pixel{0, 4});
    CHECK(horizontal.q[1] == Pixel{4, 4});
    const auto vertical = lat.neighbours({4, 2});
    REQUIRE(vertical.count == 2);
    CHECK(vertical.q[0] == Pixel{4, 0});
    CHECK(vertical.q[1] == Pixel{4, 4});
    const auto centre = lat.neighbours({3, 5});
    REQUIRE(centre.count == 4);
    CHECK(centre.q[0] == Pixel{2, 4});
    CHECK(centre.q[1] == Pixel{4, 4});
    CHECK(centre.q[2] == Pixel{2, 6});
    CHECK(centre.q[3] == Pixel{4, 6});
    for (int l = 1; l <= 2; ++l) {
        for (const Pixel& p : lat.new_points(l)) {
            const auto nb = lat.neighbours(p);
            for (int j = 0; j < nb.count; ++j) CHECK(lat.in_lattice(nb.q[j], l - 1));
        }
    }
    CHECK_THROWS(lat.neighbours({0, 0}));
}

TEST_CASE("a scanline has only horizontal edge points", "[lattice]") {
    const Lattice lat(17, 1, 4);
    for (int l = 1; l <= 4; ++l) {
        for (const Pixel& p : lat.new_points(l)) CHECK(lat.neighbours(p).count == 2);
        CHECK(lat.points(l) == (1 << l) + 1);
    }
}
