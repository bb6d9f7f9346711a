// The JSON scene file (raster/scene_file.*, docs/formats.md "Scene files"): every key on good
// files, every class of error (file, place and problem in the message), OBJ and glTF meshes,
// texture decoding, scenes/cornell.json against the built-in Cornell box (triangles and a
// Vulkan render, bit for bit), and the study scenes of scenes/.
#include <catch2/catch.hpp>

#include <stb_image_write.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hw_model/lattice.hpp"
#include "hw_model/sampler.hpp"
#include "raster/cornell_box.hpp"
#include "raster/scene_file.hpp"
#include "raster/scene_hash.hpp"
#include "raster/scene_registry.hpp"
#include "raster/vulkan_renderer.hpp"
#include "shaders/shared_layout.h"

namespace fs = std::filesystem;
using namespace hab;

namespace {

struct TempDir {
    fs::path root;
    TempDir() {
        std::string pattern = (fs::temp_directory_path() / "hab-scene-file-XXXXXX").string();
        REQUIRE(::mkdtemp(pattern.data()) != nullptr);
        root = pattern;
    }
    ~TempDir() {
        std::error_code ignored;
        fs::remove_all(root, ignored);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    fs::path write(const std::string& name, const std::string& text) const {
        std::ofstream out(root / name, std::ios::binary);
        out << text;
        return root / name;
    }
    template <typename T>
    fs::path write_binary(const std::string& name, const std::vector<T>& data) const {
        std::ofstream out(root / name, std::ios::binary);
        out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(T)));
        return root / name;
    }
};

const fs::path kScenes = fs::path(HAB_SOURCE_DIR) / "scenes";

// A minimal valid scene around `objects` and `lights` (JSON fragments).
std::string scene_text(const std::string& objects = "[]",
                       const std::string& lights = R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 2}])",
                       const std::string& extra = "") {
    return R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0]}, "objects": )" + objects + R"(, "lights": )" + lights +
           extra + "}";
}

TriangleScene parse(const std::string& text, const fs::path& base = ".", SceneFileStats* stats = nullptr) {
    return parse_scene_file(text, base, "test.json", stats);
}

// The message of the SceneFileError parsing `text` throws (fails when it throws nothing or
// something else).
std::string error_of(const std::string& text, const fs::path& base = ".") {
    try {
        parse(text, base);
    } catch (const SceneFileError& error) {
        return error.what();
    }
    FAIL("no SceneFileError for: " << text);
    return {};
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

void check_error(const std::string& text, const std::string& place, const std::string& problem, const fs::path& base = ".") {
    const std::string message = error_of(text, base);
    INFO("message: " << message);
    CHECK(message.rfind("test.json: " + place + ": ", 0) == 0);
    CHECK(contains(message, problem));
}

bool near(const Vec3f& a, const Vec3f& b, double tolerance = 1e-12) {
    for (size_t k = 0; k < 3; ++k) {
        if (!(std::abs(a[k] - b[k]) <= tolerance)) return false;
    }
    return true;
}

}  // namespace

TEST_CASE("the scene registry: built-ins by kind, scene files read once, sources found by their info") {
    SceneRegistry registry;
    const std::vector<const SceneSource*> builtins = registry.builtins();
    REQUIRE(builtins.size() == analytic_scenes().size() + 1);
    for (size_t k = 0; k < analytic_scenes().size(); ++k) {
        CHECK(builtins[k]->kind == SceneKind::analytic);
        CHECK(builtins[k]->entry.info.name == analytic_scenes()[k].info.name);
        CHECK(!builtins[k]->vulkan());
        CHECK(builtins[k]->triangles == nullptr);
    }
    const SceneSource& cornell = registry.find("cornell");
    CHECK(&cornell == builtins.back());
    CHECK(cornell.kind == SceneKind::builtin_vulkan);
    REQUIRE(cornell.triangles != nullptr);
    CHECK(cornell.triangles->triangles.size() == make_cornell_box().triangles.size());
    CHECK(&registry.find("cornell") == &cornell);  // built once

    const std::string path = std::string(HAB_SOURCE_DIR) + "/scenes/two-lights.json";
    const SceneSource& file = registry.find(path);
    CHECK(file.kind == SceneKind::scene_file);
    CHECK(file.vulkan());
    CHECK(file.triangles->lights.size() == 2);
    CHECK(&registry.find(path) == &file);  // read once
    CHECK(registry.source_of(file.entry.info) == &file);
    const SceneInfo copy = cornell.entry.info;  // a copy of a built-in's info: found by its name
    CHECK(registry.source_of(copy) == &cornell);
    CHECK(registry.source_of(SceneInfo{"nowhere", "", 2, 1.0f, 8, 8}) == nullptr);
    CHECK(SceneRegistry::is_scene_file("a.json"));
    CHECK(!SceneRegistry::is_scene_file(".json"));
    CHECK_THROWS_WITH(registry.find("teapot"), Catch::Contains("unknown scene 'teapot'") && Catch::Contains("softshadow") &&
                                                   Catch::Contains("cornell") && Catch::Contains("FILE.json"));
    CHECK_THROWS_AS(registry.find("/nonexistent/scene.json"), SceneFileError);
    // Splitting: the scene's own (0), a x b strata per light, and the limits.
    CHECK(file.drawn(0).lights[0].splitting() == file.triangles->lights[0].splitting());
    const TriangleScene split = file.drawn(6);
    for (const QuadLight& light : split.lights) CHECK((light.splitting_u == 3 && light.splitting_v == 2));
    CHECK_THROWS_WITH(file.drawn(17), Catch::Contains("must be 1 to 16"));
    CHECK_THROWS_WITH(file.check_splitting(16 + 1), Catch::Contains("got 17"));
    SceneSource three;  // three lights: 11 samples each is more than HAB_MAX_LIGHT_SAMPLES in all
    three.kind = SceneKind::scene_file;
    TriangleScene lights = make_cornell_box();
    lights.lights = {lights.lights[0], lights.lights[0], lights.lights[0]};
    three.triangles = std::make_unique<const TriangleScene>(lights);
    CHECK_NOTHROW(three.check_splitting(HAB_MAX_LIGHT_SAMPLES / 3));
    CHECK_THROWS_WITH(three.check_splitting(HAB_MAX_LIGHT_SAMPLES / 3 + 1), Catch::Contains("for each of the 3 lights"));
    CHECK_NOTHROW(cornell.check_splitting(HAB_MAX_SPLITTING));
}

TEST_CASE("scenes/cornell.json is the built-in Cornell box, triangle for triangle") {
    const TriangleScene file = load_scene_file(kScenes / "cornell.json");
    const TriangleScene builtin = make_cornell_box();
    CHECK(file.info.name == builtin.info.name);
    CHECK(file.info.description == builtin.info.description);
    CHECK(file.info.sample_dimensions == builtin.info.sample_dimensions);
    CHECK(file.info.radiance_bound == builtin.info.radiance_bound);
    CHECK(file.info.default_width == builtin.info.default_width);
    CHECK(file.info.default_height == builtin.info.default_height);
    REQUIRE(file.triangles.size() == builtin.triangles.size());
    for (size_t i = 0; i < file.triangles.size(); ++i) {
        INFO("triangle " << i);
        const SceneTriangle& a = file.triangles[i];
        const SceneTriangle& b = builtin.triangles[i];
        CHECK(a.p == b.p);  // exactly: the same arithmetic on the same matrices
        CHECK(a.normal == b.normal);
        CHECK(a.albedo == b.albedo);
        CHECK(a.emitter == b.emitter);
        CHECK(a.light == b.light);
        CHECK(a.texture == b.texture);
        CHECK(a.object == b.object);
        // uv: the built-in box leaves them 0 (no texture reads them); the file's rectangles
        // carry the [0, 1]^2 parametrisation.
    }
    const Camera& c = file.camera;
    const Camera& d = builtin.camera;
    CHECK(c.eye == d.eye);
    CHECK(c.forward == d.forward);
    CHECK(c.right == d.right);
    CHECK(c.up == d.up);
    CHECK(c.fov_degrees == d.fov_degrees);
    CHECK(c.near_clip == d.near_clip);
    CHECK(c.far_clip == d.far_clip);
    CHECK(c.aperture_radius == d.aperture_radius);
    CHECK(c.focus_distance == d.focus_distance);
    REQUIRE(file.lights.size() == 1);
    const QuadLight& l = file.lights[0];
    const QuadLight& m = builtin.lights[0];
    CHECK(l.corner == m.corner);
    CHECK(l.edge_u == m.edge_u);
    CHECK(l.edge_v == m.edge_v);
    CHECK(l.normal == m.normal);
    CHECK(l.radiance == m.radiance);
    CHECK(l.splitting_u == m.splitting_u);
    CHECK(l.splitting_v == m.splitting_v);
    CHECK(file.textures.empty());
    CHECK(file.animated.empty());
}

TEST_CASE("a scene file renders bit for bit as the built-in Cornell box (Vulkan, validation on)") {
    VulkanRendererOptions options;
    options.context.validation = true;
    options.shadow_resolution = 256;
    const TriangleScene file = load_scene_file(kScenes / "cornell.json");
    const TriangleScene builtin = make_cornell_box();
    VulkanRenderer from_file(file, make_sampler(SamplerKind::sobol, 3, file.info.sample_dimensions), options);
    VulkanRenderer from_builtin(builtin, make_sampler(SamplerKind::sobol, 3, builtin.info.sample_dimensions), options);
    const Lattice lattice(20, 16, 2);
    ShadeResult a, b;
    from_file.shade(lattice, ShadeRequest{0, 4, PixelSet::lattice_level(2), SampleStream::shared}, a);
    from_builtin.shade(lattice, ShadeRequest{0, 4, PixelSet::lattice_level(2), SampleStream::shared}, b);
    REQUIRE(a.radiance.size() == b.radiance.size());
    REQUIRE(!a.radiance.empty());
    CHECK(std::memcmp(a.radiance.data(), b.radiance.data(), a.radiance.size() * sizeof(Rgb)) == 0);
    CHECK(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0);
    double sum = 0;
    for (const Rgb& v : a.radiance) sum += v[0] + v[1] + v[2];
    CHECK(sum > 0.0);  // lit, not black
    for (const VulkanRenderer* r : {&from_file, &from_builtin}) {
        for (const std::string& message : r->context().validation_messages()) UNSCOPED_INFO(message);
        CHECK(r->context().validation_enabled());
        CHECK(r->context().validation_messages().empty());
    }
}

TEST_CASE("the study scenes of scenes/ load, with the features they are for") {
    const TriangleScene dof = load_scene_file(kScenes / "cornell-dof.json");
    CHECK(dof.camera.thin_lens());
    CHECK(dof.camera.aperture_radius == 0.1);
    CHECK(dof.camera.focus_distance == 3.52);
    CHECK(dof.info.sample_dimensions == 6);

    const TriangleScene motion = load_scene_file(kScenes / "cornell-motion.json");
    REQUIRE(motion.animated.size() == 1);
    CHECK(motion.animated[0].name == "small-box");
    CHECK(motion.animated[0].open.degrees == -17.0);
    CHECK(motion.animated[0].close.degrees == 25.0);
    CHECK(motion.animated[0].close.scale == Vec3f{0.3, 0.3, 0.3});  // kept from the open pose
    CHECK(motion.info.sample_dimensions == 5);
    size_t moving = 0;
    for (const SceneTriangle& t : motion.triangles) moving += t.object == 0 ? 1 : 0;
    CHECK(moving == 12);
    // The small box's open pose puts its object-space cube where Mitsuba's matrix does.
    const TriangleScene cornell = make_cornell_box();
    {
        const RigidPose& pose = motion.animated[0].open;
        const double theta = pose.degrees * std::numbers::pi / 180.0;
        const Vec3f corner{1, 1, 1};  // object-space corner of the cube
        const double x = corner[0] * pose.scale[0], z = corner[2] * pose.scale[2];
        const Vec3f world{std::cos(theta) * x + std::sin(theta) * z + pose.translate[0], corner[1] * pose.scale[1] + pose.translate[1],
                          -std::sin(theta) * x + std::cos(theta) * z + pose.translate[2]};
        // Mitsuba's small box maps (1, 1, 1) to (0.286891 - 0.0877115 + 0.335, 0.3 - 0.7, 0.0877115 + 0.286891 + 0.38).
        CHECK(near(world, {0.286891 - 0.0877115 + 0.335, 0.3 - 0.7, 0.0877115 + 0.286891 + 0.38}, 1e-5));
    }

    const TriangleScene checker = load_scene_file(kScenes / "texture-checker.json");
    REQUIRE(checker.textures.size() == 1);
    CHECK(checker.textures[0].width == 128);
    CHECK(checker.textures[0].height == 128);
    size_t textured = 0;
    for (const SceneTriangle& t : checker.triangles) textured += t.texture == 0 ? 1 : 0;
    CHECK(textured == 4);  // floor and back wall

    const TriangleScene thin = load_scene_file(kScenes / "thin-geometry.json");
    CHECK(thin.triangles.size() == 10 + 14 * 12 + 2);
    CHECK(thin.triangles.size() < 500);

    const TriangleScene two = load_scene_file(kScenes / "two-lights.json");
    REQUIRE(two.lights.size() == 2);
    CHECK(two.lights[1].splitting_u == 2);
    CHECK(two.lights[1].splitting_v == 1);
    CHECK(near(two.lights[0].normal, {0, -1, 0}));
    int emitters[2] = {0, 0};
    for (const SceneTriangle& t : two.triangles) {
        if (t.emitter) ++emitters[t.light];
    }
    CHECK(emitters[0] == 2);
    CHECK(emitters[1] == 2);
    CHECK(two.info.radiance_bound == 30.0f);  // the brightest channel of any light

    const TriangleScene stairs = load_scene_file(kScenes / "gltf-stairs.json");
    CHECK(stairs.triangles.size() == 10 + 3 * 12 + 2);
    bool sand = false;
    for (const SceneTriangle& t : stairs.triangles) sand = sand || near(t.albedo, {0.8, 0.7, 0.45}, 1e-7);
    CHECK(sand);
    for (const SceneTriangle& t : stairs.triangles) {
        for (const Vec3f& p : t.p) {
            for (double v : p) CHECK(std::abs(v) <= 1.0 + 1e-6);  // inside the box (whose walls are at 1 + 4.4e-8)
        }
    }
}

TEST_CASE("the scene files that render today render with the Vulkan renderer, validation-clean") {
    VulkanRendererOptions options;
    options.context.validation = true;
    options.shadow_resolution = 128;
    for (const char* name : {"thin-geometry.json", "gltf-stairs.json"}) {
        INFO(name);
        const TriangleScene scene = load_scene_file(kScenes / name);
        VulkanRenderer renderer(scene, make_sampler(SamplerKind::sobol, 1, scene.info.sample_dimensions), options);
        const Lattice lattice(16, 16, 0);
        ShadeResult out;
        renderer.shade(lattice, ShadeRequest{0, 2, PixelSet::lattice_level(0), SampleStream::shared}, out);
        double sum = 0;
        for (const Rgb& v : out.radiance) sum += v[0] + v[1] + v[2];
        CHECK(sum > 0.0);
        for (const std::string& message : renderer.context().validation_messages()) UNSCOPED_INFO(message);
        CHECK(renderer.context().validation_messages().empty());
    }
}

TEST_CASE("every key of the scene file") {
    const TempDir dir;
    const std::string text = R"({
      "comment": "all keys",
      "name": "every-key", "description": "a test of every key",
      "film": {"width": 64, "height": 48},
      "camera": {"eye": [1, 2, 10], "look_at": [1, 2, 0], "up": [0, 2, 0], "fov_degrees": 30, "near": 0.01, "far": 50,
                 "aperture_radius": 0.25},
      "materials": {"grey": {"reflectance": 0.25}, "red": {"reflectance": [0.9, 0.1, 0.1], "comment": "c"}},
      "objects": [
        {"name": "floor", "shape": "rectangle", "material": "grey",
         "transform": {"translate": [0, -1, 0], "rotate": {"axis": [1, 0, 0], "degrees": -90}, "scale": [2, 3, 1]}},
        {"name": "crate", "shape": "cube", "material": {"reflectance": [0.1, 0.2, 0.3]}},
        {"name": "spinner", "shape": "cube", "material": "red",
         "transform": {"translate": [1, 0, 0], "rotate": {"axis": [0, 0, 2], "degrees": 10}, "scale": 0.5},
         "animation": {"to": {"translate": [2, 0, 0], "rotate": {"axis": [0, 0, 1], "degrees": 40}}}},
        {"name": "slider", "shape": "rectangle", "transform": {"translate": [0, 0, -3]},
         "animation": {"to": {"rotate": {"axis": [0, 1, 0], "degrees": 90}}}}
      ],
      "lights": [
        {"name": "panel", "corner": [-1, 3, -1], "edge_u": [2, 0, 0], "edge_v": [0, 0, 1], "radiance": [4, 5, 6],
         "splitting": 6},
        {"transform": {"translate": [0, 4, 0], "rotate": {"axis": [1, 0, 0], "degrees": 90}, "scale": 0.5},
         "radiance": 3, "splitting": [2, 3], "material": "grey"}
      ]
    })";
    const TriangleScene s = parse(text, dir.root);
    CHECK(s.info.name == "every-key");
    CHECK(s.info.description == "a test of every key");
    CHECK(s.info.default_width == 64);
    CHECK(s.info.default_height == 48);
    CHECK(s.info.radiance_bound == 6.0f);  // computed: the largest channel of any light
    CHECK(s.info.sample_dimensions == 2 + 2 + 2 + 1);

    // camera: look_at form, orthonormal basis, focus on look_at for a thin lens
    CHECK(s.camera.eye == Vec3f{1, 2, 10});
    CHECK(s.camera.forward == Vec3f{0, 0, -1});
    CHECK(s.camera.right == Vec3f{1, 0, 0});
    CHECK(s.camera.up == Vec3f{0, 1, 0});
    CHECK(s.camera.fov_degrees == 30.0);
    CHECK(s.camera.near_clip == 0.01);
    CHECK(s.camera.far_clip == 50.0);
    CHECK(s.camera.aperture_radius == 0.25);
    CHECK(s.camera.focus_distance == 10.0);

    // 2 (floor) + 12 (crate) + 12 (spinner) + 2 (slider) + 2 + 2 (emitters)
    REQUIRE(s.triangles.size() == 32);
    // floor: (x, y) ∈ [-1,1]^2 scaled by (2, 3), turned -90° about x (y → -z), moved down 1
    const SceneTriangle& floor = s.triangles[0];
    CHECK(near(floor.p[0], {-2, -1, 3}));
    CHECK(near(floor.p[1], {2, -1, 3}));
    CHECK(near(floor.p[2], {2, -1, -3}));
    CHECK(near(floor.normal, {0, 1, 0}));
    CHECK(floor.albedo == Vec3f{0.25, 0.25, 0.25});
    CHECK(floor.uv == std::array<Vec2d, 3>{Vec2d{0, 0}, Vec2d{1, 0}, Vec2d{1, 1}});
    CHECK(floor.object == -1);
    CHECK_FALSE(floor.emitter);
    // crate: Mitsuba's cube [-1,1]^3, outward unit normals, the inline material
    for (size_t i = 2; i < 14; ++i) {
        const SceneTriangle& t = s.triangles[i];
        const Vec3f centre{(t.p[0][0] + t.p[1][0] + t.p[2][0]) / 3, (t.p[0][1] + t.p[1][1] + t.p[2][1]) / 3,
                           (t.p[0][2] + t.p[1][2] + t.p[2][2]) / 3};
        CHECK(centre[0] * t.normal[0] + centre[1] * t.normal[1] + centre[2] * t.normal[2] > 0.3);
        CHECK(std::abs(std::hypot(t.normal[0], t.normal[1], t.normal[2]) - 1.0) < 1e-12);
        CHECK(t.albedo == Vec3f{0.1, 0.2, 0.3});
    }
    // spinner: object space, object 0, poses (axis normalized, missing keys kept from the open)
    REQUIRE(s.animated.size() == 2);
    CHECK(s.triangles[14].object == 0);
    CHECK(near(s.triangles[14].p[0], {-1, -1, 1}));  // untransformed
    CHECK(s.triangles[14].albedo == Vec3f{0.9, 0.1, 0.1});
    const AnimatedTransform& spinner = s.animated[0];
    CHECK(spinner.name == "spinner");
    CHECK(spinner.open.translate == Vec3f{1, 0, 0});
    CHECK(spinner.open.axis == Vec3f{0, 0, 1});
    CHECK(spinner.open.degrees == 10.0);
    CHECK(spinner.open.scale == Vec3f{0.5, 0.5, 0.5});
    CHECK(spinner.close.translate == Vec3f{2, 0, 0});
    CHECK(spinner.close.axis == Vec3f{0, 0, 1});
    CHECK(spinner.close.degrees == 40.0);
    CHECK(spinner.close.scale == Vec3f{0.5, 0.5, 0.5});
    // slider: no rotation at the open, 90° about y at the close; default material grey 0.5
    const AnimatedTransform& slider = s.animated[1];
    CHECK(s.triangles[26].object == 1);
    CHECK(s.triangles[26].albedo == Vec3f{0.5, 0.5, 0.5});
    CHECK(slider.open.degrees == 0.0);
    CHECK(slider.open.axis == Vec3f{0, 1, 0});
    CHECK(slider.close.degrees == 90.0);
    CHECK(slider.close.translate == Vec3f{0, 0, -3});

    // lights
    REQUIRE(s.lights.size() == 2);
    const QuadLight& panel = s.lights[0];
    CHECK(panel.corner == Vec3f{-1, 3, -1});
    CHECK(panel.edge_u == Vec3f{2, 0, 0});
    CHECK(panel.edge_v == Vec3f{0, 0, 1});
    CHECK(near(panel.normal, {0, -1, 0}));
    CHECK(panel.radiance == Vec3f{4, 5, 6});
    CHECK(panel.splitting_u == 3);  // 6 = 3 x 2, as --splitting 6
    CHECK(panel.splitting_v == 2);
    const SceneTriangle& e0 = s.triangles[28];
    CHECK(e0.emitter);
    CHECK(e0.light == 0);
    CHECK(e0.albedo == Vec3f{0, 0, 0});  // a pure emitter by default
    CHECK(e0.p == std::array<Vec3f, 3>{Vec3f{-1, 3, -1}, Vec3f{1, 3, -1}, Vec3f{1, 3, 0}});
    CHECK(e0.normal == panel.normal);
    const QuadLight& second = s.lights[1];
    CHECK(near(second.corner, {-0.5, 4, -0.5}));  // (-1,-1,0) scaled, turned 90° about x (y → z)
    CHECK(near(second.edge_u, {1, 0, 0}));
    CHECK(near(second.edge_v, {0, 0, 1}));
    CHECK(near(second.normal, {0, -1, 0}));
    CHECK(second.radiance == Vec3f{3, 3, 3});
    CHECK(second.splitting_u == 2);
    CHECK(second.splitting_v == 3);
    CHECK(s.triangles[30].emitter);
    CHECK(s.triangles[30].light == 1);
    CHECK(s.triangles[30].albedo == Vec3f{0.25, 0.25, 0.25});
    CHECK(std::abs(second.area() - 1.0) < 1e-12);
}

TEST_CASE("scene file defaults and the forward camera form") {
    const std::string text = R"({"camera": {"eye": [0, 0, 0], "forward": [0, 0, 2]},
        "lights": [{"corner": [0, 1, 0], "edge_u": [0, 0, 1], "edge_v": [1, 0, 0], "radiance": [0, 0.5, 0.25]}]})";
    const TriangleScene s = parse_scene_file(text, ".", "dir/my-scene.json");
    CHECK(s.info.name == "my-scene");  // the file's stem
    CHECK(s.info.default_width == 256);
    CHECK(s.info.default_height == 256);
    CHECK(s.info.radiance_bound == 0.5f);
    CHECK(s.info.sample_dimensions == 4);
    CHECK(s.camera.forward == Vec3f{0, 0, 1});
    CHECK(s.camera.right == Vec3f{-1, 0, 0});  // forward × up
    CHECK(s.camera.up == Vec3f{0, 1, 0});
    CHECK(s.camera.fov_degrees == 45.0);
    CHECK(s.camera.near_clip == 1e-3);
    CHECK(s.camera.far_clip == 100.0);
    CHECK_FALSE(s.camera.thin_lens());
    CHECK(s.camera.focus_distance == 1.0);
    REQUIRE(s.lights.size() == 1);
    CHECK(s.lights[0].splitting() == 1);
    CHECK(s.triangles.size() == 2);
}

TEST_CASE("OBJ meshes: positions, uvs, fan triangulation, flat normals, degenerate faces dropped") {
    const TempDir dir;
    dir.write("quad.obj",
              "# a unit quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
              "vn 0 0 -1\nmtllib missing.mtl\nusemtl whatever\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf 1 2 1\n");
    SceneFileStats stats;
    const TriangleScene s =
        parse(scene_text(R"([{"mesh": "quad.obj", "material": {"reflectance": 0.7}, "transform": {"translate": [0, 0, 1]}}])"),
              dir.root, &stats);
    CHECK(stats.degenerate_triangles_dropped == 1);
    REQUIRE(s.triangles.size() == 2 + 2);
    const SceneTriangle& a = s.triangles[0];
    const SceneTriangle& b = s.triangles[1];
    CHECK(a.p == std::array<Vec3f, 3>{Vec3f{0, 0, 1}, Vec3f{1, 0, 1}, Vec3f{1, 1, 1}});
    CHECK(b.p == std::array<Vec3f, 3>{Vec3f{0, 0, 1}, Vec3f{1, 1, 1}, Vec3f{0, 1, 1}});
    CHECK(a.uv == std::array<Vec2d, 3>{Vec2d{0, 0}, Vec2d{1, 0}, Vec2d{1, 1}});
    CHECK(b.uv == std::array<Vec2d, 3>{Vec2d{0, 0}, Vec2d{1, 1}, Vec2d{0, 1}});
    CHECK(a.normal == Vec3f{0, 0, 1});  // from the winding, not from vn
    CHECK(b.normal == Vec3f{0, 0, 1});
    CHECK(a.albedo == Vec3f{0.7, 0.7, 0.7});
    CHECK(a.texture == -1);
}

namespace {

// A glTF quad: positions (0,0,0) (2,0,0) (2,2,0) (0,2,0), uvs (0,0) (1,0) (1,1) (0,1) in glTF's
// convention (v down), indices 0 1 2 0 2 3, node translation (0, 0, -1), a textured material.
void write_gltf_quad(const TempDir& dir, const std::string& extra_material = "") {
    std::vector<float> data = {0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 1};
    std::vector<unsigned char> bytes(data.size() * 4 + 12);
    std::memcpy(bytes.data(), data.data(), data.size() * 4);
    const uint16_t indices[6] = {0, 1, 2, 0, 2, 3};
    std::memcpy(bytes.data() + data.size() * 4, indices, sizeof indices);
    dir.write_binary("quad.bin", bytes);
    const unsigned char texels[6] = {255, 0, 0, 0, 0, 255};  // 2 x 1: red, blue
    REQUIRE(stbi_write_png((dir.root / "quad.png").c_str(), 2, 1, 3, texels, 6) != 0);
    dir.write("quad.gltf", R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0, "translation": [0, 0, -1]}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
      "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0],
                                              "baseColorTexture": {"index": 0}}})" + extra_material + R"(],
      "textures": [{"source": 0}], "images": [{"uri": "quad.png"}],
      "buffers": [{"uri": "quad.bin", "byteLength": 92}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                      {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                    {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]
    })");
}

}  // namespace

TEST_CASE("glTF meshes: node transform, uvs flipped to v up, baseColorFactor and baseColorTexture") {
    const TempDir dir;
    write_gltf_quad(dir);
    const TriangleScene s = parse(scene_text(R"([{"mesh": "quad.gltf", "transform": {"scale": 0.5}}])"), dir.root);
    REQUIRE(s.triangles.size() == 2 + 2);
    const SceneTriangle& a = s.triangles[0];
    const SceneTriangle& b = s.triangles[1];
    CHECK(a.p == std::array<Vec3f, 3>{Vec3f{0, 0, -0.5}, Vec3f{1, 0, -0.5}, Vec3f{1, 1, -0.5}});
    CHECK(b.p == std::array<Vec3f, 3>{Vec3f{0, 0, -0.5}, Vec3f{1, 1, -0.5}, Vec3f{0, 1, -0.5}});
    CHECK(a.uv == std::array<Vec2d, 3>{Vec2d{0, 1}, Vec2d{1, 1}, Vec2d{1, 0}});
    CHECK(b.uv == std::array<Vec2d, 3>{Vec2d{0, 1}, Vec2d{1, 0}, Vec2d{0, 0}});
    CHECK(a.normal == Vec3f{0, 0, 1});
    CHECK(a.albedo == Vec3f{0.5, 0.25, 1.0});
    REQUIRE(s.textures.size() == 1);
    CHECK(a.texture == 0);
    CHECK(b.texture == 0);
    const Texture& t = s.textures[0];
    CHECK(t.width == 2);
    CHECK(t.height == 1);
    CHECK(t.rgb == std::vector<float>{1, 0, 0, 0, 0, 1});
    CHECK(contains(t.source, "quad.gltf#/images/0"));

    // The scene file's material replaces the glTF's.
    const TriangleScene own =
        parse(scene_text(R"([{"mesh": "quad.gltf", "material": {"reflectance": [0.1, 0.2, 0.3]}}])"), dir.root);
    CHECK(own.triangles[0].albedo == Vec3f{0.1, 0.2, 0.3});
    CHECK(own.triangles[0].texture == -1);
    CHECK(own.textures.empty());
}

TEST_CASE("textures: sRGB decoded to linear reflectance, or read as linear") {
    const TempDir dir;
    const unsigned char texels[12] = {0, 128, 255, 188, 10, 64, 255, 255, 255, 1, 2, 3};  // 2 x 2
    REQUIRE(stbi_write_png((dir.root / "t.png").c_str(), 2, 2, 3, texels, 6) != 0);
    const auto srgb = [](double byte) {
        const double e = byte / 255.0;
        return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
    };
    const TriangleScene s = parse(
        scene_text(R"([{"shape": "rectangle", "material": "t"}, {"shape": "rectangle", "material": "lin"},
                       {"shape": "cube", "material": "t2"}])",
                   R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 2}])",
                   R"(, "materials": {"t": {"texture": "t.png"}, "lin": {"texture": "t.png", "srgb": false},
                                      "t2": {"texture": "./t.png", "reflectance": [0.5, 1, 1]}})"),
        dir.root);
    REQUIRE(s.textures.size() == 2);  // "./t.png" is "t.png": one texture
    const int srgb_index = s.triangles[0].texture, linear_index = s.triangles[2].texture;
    REQUIRE(srgb_index >= 0);
    REQUIRE(linear_index >= 0);
    CHECK(srgb_index != linear_index);
    const Texture& t = s.textures[static_cast<size_t>(srgb_index)];
    const Texture& linear = s.textures[static_cast<size_t>(linear_index)];
    REQUIRE(t.rgb.size() == 12);
    REQUIRE(linear.rgb.size() == 12);
    for (size_t i = 0; i < 12; ++i) {
        INFO("texel channel " << i);
        CHECK(t.rgb[i] == Approx(srgb(texels[i])).margin(1e-7));
        CHECK(linear.rgb[i] == Approx(texels[i] / 255.0).margin(1e-7));
    }
    CHECK(t.rgb[1] == Approx(0.2158605).epsilon(1e-5));  // sRGB 128
    CHECK(t.rgb[2] == 1.0f);
    CHECK(t.rgb[0] == 0.0f);
    CHECK(s.triangles[0].albedo == Vec3f{1, 1, 1});  // a texture alone: reflectance 1 times the texture
    CHECK(s.triangles[4].texture == srgb_index);
    CHECK(s.triangles[4].albedo == Vec3f{0.5, 1, 1});
}

TEST_CASE("scene file errors name the file, the place and the problem") {
    const TempDir dir;
    const std::string light = R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 2}])";
    SECTION("JSON syntax: line and column") {
        const std::string message = error_of("{\"name\": \"x\",\n  \"camera\": {]}");
        INFO(message);
        CHECK(message.rfind("test.json: line 2, column 14", 0) == 0);
        CHECK(contains(message, "syntax error"));
        const std::string utf8 = error_of("{\"name\": \"\xff\"}");
        CHECK(utf8.rfind("test.json: line 1, column ", 0) == 0);
        CHECK(error_of("").rfind("test.json: line 1, column 1", 0) == 0);
    }
    SECTION("not an object, wrong types, unknown and repeated keys") {
        check_error("[1, 2]", "top level", "must be an object");
        check_error(scene_text("[]", light, R"(, "film": {"width": "256"})"), "/film/width", "must be a whole number");
        check_error(scene_text("[]", light, R"(, "film": {"width": 25.5})"), "/film/width", "must be a whole number");
        check_error(scene_text("[]", light, R"(, "film": {"width": 0})"), "/film/width", "must be in 1 .. 16384");
        check_error(scene_text("[]", light, R"(, "film": {"width": 18446744073709551615})"), "/film/width", "must be in");
        check_error(scene_text("[]", light, R"(, "film": {"width": -3})"), "/film/width", "got -3");
        check_error(R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40}, "lights": [] })", "/camera/fov",
                    "unknown key");
        check_error(scene_text("[]", light, R"(, "name": "a", "name": "b")"), "/name", "given twice");
        check_error(scene_text("[{\"shape\": \"rectangle\", \"shape\": \"cube\"}]", light), "/objects/0/shape", "given twice");
        check_error(scene_text("{}", light), "/objects", "must be an array");
        check_error(scene_text(R"([{"shape": "sphere"}])", light), "/objects/0/shape", "unknown shape");
        check_error(scene_text(R"([{"shape": "cube", "mesh": "a.obj"}])", light), "/objects/0", "exactly one of shape and mesh");
        check_error(scene_text(R"([{"shape": "cube", "material": "gold"}])", light), "/objects/0/material", "no material named 'gold'");
        check_error(scene_text("[]", light, R"(, "materials": {"m": {"reflectance": [1, 2]}})"), "/materials/m/reflectance",
                    "array of 3 numbers");
        check_error(scene_text("[]", light, R"(, "materials": {"a/b": {"colour": 1}})"), "/materials/a~1b/colour", "unknown key");
        check_error(R"({"lights": [], "objects": []})", "top level", "no camera");
        check_error(R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0]}})", "top level", "no lights");
        check_error(R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 5]}, "lights": []})", "/camera/look_at", "must differ");
        check_error(R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 0, 1]}, "lights": []})", "/camera/up",
                    "parallel");
        check_error(R"({"camera": {"eye": [0, 0, 5], "forward": [0, 0, -1], "look_at": [0, 0, 0]}, "lights": []})", "/camera",
                    "exactly one of look_at and forward");
    }
    SECTION("numbers out of range: negative radiance, NaN-like and huge values, bad splitting") {
        check_error(scene_text("[]", R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": [1, -2, 1]}])"),
                    "/lights/0/radiance/1", "must be in [0, 1000000], got -2");
        check_error(scene_text("[]", R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 0}])"),
                    "/lights/0/radiance", "must emit");
        check_error(scene_text("[]", R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [2, 0, 0], "radiance": 1}])"),
                    "/lights/0", "zero area");
        check_error(scene_text("[]", R"([{"transform": {"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]]}, "radiance": 1}])"),
                    "/lights/0/transform", "singular");
        check_error(R"({"camera": {"eye": [1e300, 0, 5], "look_at": [0, 0, 0]}, "lights": []})", "/camera/eye/0", "must be in");
        const std::string overflow = error_of(R"({"camera": {"eye": [1e400, 0, 5], "look_at": [0, 0, 0]}, "lights": []})");
        INFO(overflow);
        CHECK(overflow.rfind("test.json: ", 0) == 0);
        CHECK(contains(overflow, "/camera/eye/0"));
        check_error(scene_text("[]", light, R"(, "radiance_bound": -1)"), "/radiance_bound", "must be in");
        check_error(R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov_degrees": 180}, "lights": []})",
                    "/camera/fov_degrees", "must be in");
        check_error(R"({"camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "near": 5, "far": 1}, "lights": []})", "/camera/far",
                    "beyond near");
        check_error(scene_text("[]", R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 1, "splitting": 17}])"),
                    "/lights/0/splitting", "must be in 1 .. 16");
        check_error(scene_text("[]", R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 1, "splitting": [4, 5]}])"),
                    "/lights/0/splitting", "k_u · k_v = 20");
        check_error(scene_text("[]", R"([{"corner": [0, 1, 0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1], "radiance": 1, "splitting": [0, 1]}])"),
                    "/lights/0/splitting/0", "must be in 1 .. 16");
        std::string nine = "[";
        for (int i = 0; i < 9; ++i) nine += std::string(i ? "," : "") + light.substr(1, light.size() - 2);
        check_error(scene_text("[]", nine + "]"), "/lights", "1 to 8 lights, got 9");
        check_error(scene_text(R"([{"shape": "cube", "transform": {"scale": 0}}])", light), "/objects/0/transform/scale",
                    "must be in");
        check_error(scene_text(R"([{"shape": "cube", "transform": {"matrix": [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}}])", light),
                    "/objects/0/transform", "mirroring");
        check_error(scene_text(R"([{"shape": "cube", "transform": {"rotate": {"axis": [0, 0, 0], "degrees": 3}}}])", light),
                    "/objects/0/transform/rotate/axis", "must not be zero");
        check_error(scene_text(R"([{"shape": "cube", "transform": {"translate": [0, 0, 1]},
                                    "animation": {"to": {"rotate": {"axis": [0, 1, 0], "degrees": 3}}}},
                                   {"shape": "cube", "transform": {"rotate": {"axis": [1, 0, 0], "degrees": 3}},
                                    "animation": {"to": {"rotate": {"axis": [0, 1, 0], "degrees": 3}}}}])", light),
                    "/objects/1/animation/to/rotate/axis", "the open pose's axis");
        check_error(scene_text(R"([{"shape": "cube", "transform": {"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]},
                                    "animation": {"to": {"translate": [1, 0, 0]}}}])", light),
                    "/objects/0/transform/matrix", "translate/rotate/scale");
    }
    SECTION("missing, broken and empty mesh and texture files") {
        check_error(scene_text(R"([{"mesh": "nowhere.obj"}])", light), "/objects/0/mesh", "no such file", dir.root);
        check_error(scene_text(R"([{"mesh": "nowhere.gltf"}])", light), "/objects/0/mesh", "no such file", dir.root);
        check_error(scene_text(R"([{"mesh": "mesh.ply"}])", light), "/objects/0/mesh", "unknown mesh format", dir.root);
        check_error(scene_text("[]", light, R"(, "materials": {"m": {"texture": "nowhere.png"}})"), "/materials/m/texture",
                    "no such file", dir.root);
        dir.write("bad.png", "not an image");
        check_error(scene_text("[]", light, R"(, "materials": {"m": {"texture": "bad.png"}})"), "/materials/m/texture",
                    "not a PNG or JPEG image", dir.root);
        dir.write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
        check_error(scene_text(R"([{"mesh": "nan.obj"}])", light), "nan.obj:2", "not a finite number", dir.root);
        dir.write("huge.obj", "v 0 0 0\nv 1 0 0\n\nv 0 1e300 0\nf 1 2 3\n");
        check_error(scene_text(R"([{"mesh": "huge.obj"}])", light), "huge.obj:4", "magnitude at most 1e6", dir.root);
        dir.write("empty.obj", "# nothing\nv 0 0 0\n");
        check_error(scene_text(R"([{"mesh": "empty.obj"}])", light), "empty.obj", "no faces", dir.root);
        dir.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
        check_error(scene_text(R"([{"mesh": "flat.obj"}])", light), "flat.obj", "no faces of non-zero area", dir.root);
        dir.write("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n# comment\nf 1 2 3\nf 1 2 9\n");
        check_error(scene_text(R"([{"mesh": "index.obj"}])", light), "index.obj:6", "vertex index out of range", dir.root);
        dir.write("broken.gltf", "{\"asset\": ");
        check_error(scene_text(R"([{"mesh": "broken.gltf"}])", light), "broken.gltf", "not a valid glTF file", dir.root);
        write_gltf_quad(dir);
        dir.write_binary("quad.bin", std::vector<unsigned char>(40, 0));  // shorter than its views
        const std::string message = error_of(scene_text(R"([{"mesh": "quad.gltf"}])", light), dir.root);
        INFO(message);
        CHECK(message.rfind("test.json: quad.gltf", 0) == 0);
    }
    SECTION("size and nesting limits") {
        const std::string big(size_t{64} << 20 | 1, ' ');
        check_error(big, "top level", "more than the 67108864 allowed");
        std::string deep(100000, '[');
        const std::string message = error_of(deep);
        INFO(message);
        CHECK(contains(message, "nested deeper than 64 levels"));
        const fs::path missing = dir.root / "missing.json";
        try {
            load_scene_file(missing);
            FAIL("no error");
        } catch (const SceneFileError& error) {
            CHECK(contains(error.what(), missing.string() + ": top level: cannot read"));
        }
    }
}

TEST_CASE("parse_scene_file throws SceneFileError and nothing else on mutated scene files") {
    std::ifstream in(kScenes / "cornell.json", std::ios::binary);
    const std::string original{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    REQUIRE(original.size() > 1000);
    std::mt19937_64 random(12345);
    static const char kAlphabet[] = "{}[]\",:0123456789.-+eE \n\\u\xff\x00truefalsnul";
    const std::string alphabet(kAlphabet, sizeof kAlphabet - 1);  // the NUL byte included
    size_t accepted = 0, refused = 0;
    for (int round = 0; round < 3000; ++round) {
        std::string text = original;
        const int edits = 1 + static_cast<int>(random() % 4);
        for (int e = 0; e < edits; ++e) {
            const size_t at = random() % text.size();
            switch (random() % 3) {
                case 0: text[at] = alphabet[random() % alphabet.size()]; break;
                case 1: text.erase(at, 1 + random() % 8); break;
                default: text.insert(at, 1, alphabet[random() % alphabet.size()]); break;
            }
            if (text.empty()) text = "{";
        }
        try {
            parse_scene_file(text, kScenes, "mutated.json");
            ++accepted;
        } catch (const SceneFileError& error) {
            ++refused;
            REQUIRE(std::string(error.what()).rfind("mutated.json: ", 0) == 0);
        }
    }
    CHECK(refused > 1000);
    CHECK(accepted > 0);  // some mutations stay valid (inside a comment or a number)
}

TEST_CASE("scene content keys: the same scene the same key, any texel, pose, vertex or light a new one") {
    const TriangleScene texture = load_scene_file(kScenes / "texture-checker.json");
    const TriangleScene motion = load_scene_file(kScenes / "cornell-motion.json");
    CHECK(scene_content_key(texture) == scene_content_key(load_scene_file(kScenes / "texture-checker.json")));
    CHECK(scene_content_key(texture) != scene_content_key(motion));

    REQUIRE_FALSE(texture.textures.empty());
    TriangleScene texel = texture;
    texel.textures[0].rgb[7] += 1e-6f;
    CHECK(scene_content_key(texel) != scene_content_key(texture));
    REQUIRE_FALSE(motion.animated.empty());
    TriangleScene pose = motion;
    pose.animated[0].close.degrees += 0.5;
    CHECK(scene_content_key(pose) != scene_content_key(motion));
    TriangleScene vertex = motion;
    vertex.triangles[3].p[1][2] += 1e-9;
    CHECK(scene_content_key(vertex) != scene_content_key(motion));
    TriangleScene light = motion;
    light.lights[0].splitting_u = 2;
    CHECK(scene_content_key(light) != scene_content_key(motion));
    TriangleScene camera = motion;
    camera.camera.fov_degrees += 1e-3;
    CHECK(scene_content_key(camera) != scene_content_key(motion));
}
