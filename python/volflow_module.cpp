// `import volflow`: meshes, volumes, rendering and images for Python (the one file that includes
// pybind11). Scenes are assembled as the scene file's JSON, so that every key is checked and every
// error reads as the command line's; the C++ work runs with the GIL released on a worker thread
// that Ctrl-C cancels between tiles and bricks.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "datasets/mesh_io.h"
#include "datasets/scene_loader.h"
#include "datasets/scene_overrides.h"
#include "datasets/volume_io.h"
#include "engine/cancellation.h"
#include "engine/error.h"
#include "engine/image_io.h"
#include "engine/json_text.h"
#include "engine/renderer.h"
#include "engine/scene.h"
#include "engine/stats_json.h"
#include "engine/threads.h"
#include "passes/render_methods.h"

namespace py = pybind11;
using Json = nlohmann::json;

namespace vf::python {
namespace {

constexpr const char* kSource = "volflow";
// The scene key naming data held in memory rather than in a file.
constexpr const char* kInMemory = "<in memory>";

// Errors about reaching a file rather than its content become OSError (the CLI's messages).
bool isFileProblem(const std::string& message) {
  for (const char* phrase :
       {": no such file", ": cannot open", ": cannot read", ": cannot write", ": is a folder"}) {
    if (message.find(phrase) != std::string::npos) return true;
  }
  return false;
}

struct PyMesh {
  std::shared_ptr<const TetMesh> mesh;
};

struct PyVolume {
  std::shared_ptr<const Volume> volume;
};

// A read-only NumPy view of memory that `owner` keeps alive.
template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(T);
  for (std::size_t i = shape.size(); i-- > 0;) {
    strides[i] = stride;
    stride *= shape[i];
  }
  py::array out(py::dtype::of<T>(), shape, strides, data, owner);
  out.attr("setflags")(py::arg("write") = false);
  return out;
}

// The image as a float32 (H, W, 4) array that owns its pixels (no copy).
py::array imageArray(Image image) {
  auto* owned = new Image(std::move(image));
  py::capsule release(owned, [](void* p) { delete static_cast<Image*>(p); });
  const py::ssize_t w = owned->width;
  const py::ssize_t h = owned->height;
  return py::array_t<float>({h, w, py::ssize_t{4}},
                            {w * py::ssize_t{sizeof(glm::vec4)}, py::ssize_t{sizeof(glm::vec4)},
                             py::ssize_t{sizeof(float)}},
                            reinterpret_cast<const float*>(owned->pixels.data()), release);
}

Image arrayImage(const py::array_t<float, py::array::c_style | py::array::forcecast>& a,
                 const char* what) {
  if (a.ndim() != 3 || a.shape(2) != 4) {
    throw py::value_error(std::string(what) + ": expected a float array of shape (H, W, 4)");
  }
  Image image(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)));
  std::memcpy(image.pixels.data(), a.data(), image.pixels.size() * sizeof(glm::vec4));
  return image;
}

Image imageFrom(const py::object& obj, const char* what) {
  if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__")) {
    return readImage(py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>());
  }
  return arrayImage(obj.cast<py::array_t<float, py::array::c_style | py::array::forcecast>>(),
                    what);
}

// Any Python value of the scene's kinds (dicts, lists, numbers, NumPy arrays and scalars) as JSON.
Json toJson(const py::handle& value) {
  const py::module_ json = py::module_::import("json");
  const py::cpp_function tolist([](py::object o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();
    if (py::hasattr(o, "__fspath__")) return py::module_::import("os").attr("fspath")(o);
    throw py::type_error("not a JSON value: " + py::repr(o).cast<std::string>());
  });
  const std::string text =
      json.attr("dumps")(value, py::arg("default") = tolist).cast<std::string>();
  return Json::parse(text);
}

std::string pathText(const py::handle& path) {
  return py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
}

void requireFile(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw DataError(path.string() + ": no such file");
}

// The `--stats` layout (runStatsJson), as Python dicts and lists.
py::dict statsDict(const RunStats& s) {
  return py::module_::import("json").attr("loads")(runStatsJson(s).dump());
}

py::dict cameraDict(const Camera& c) {
  auto v = [](const glm::dvec3& p) { return py::make_tuple(p.x, p.y, p.z); };
  py::dict d;
  d["position"] = v(c.position);
  d["focal_point"] = v(c.focalPoint);
  d["view_up"] = v(c.viewUp);
  d["view_angle"] = c.viewAngleDeg;
  d["parallel_projection"] = c.parallelProjection;
  d["parallel_scale"] = c.parallelScale;
  return d;
}

// Runs work on a worker thread with the GIL released, under a CancellableRun that Ctrl-C (a
// pending signal seen by the interpreter) cancels; then raises the KeyboardInterrupt.
template <class Result>
Result runInterruptibly(int threads, const std::function<Result()>& work) {
  CancellableRun run;
  std::optional<Result> result;
  std::exception_ptr error;
  std::mutex mutex;
  std::condition_variable finished;
  bool done = false;
  bool interrupted = false;
  {
    const py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        const ThreadLimit limit(threads);
        run.run([&] { result.emplace(work()); });
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard lock(mutex);
      done = true;
      finished.notify_all();
    });
    std::unique_lock lock(mutex);
    while (!finished.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) {
      lock.unlock();
      {
        const py::gil_scoped_acquire acquire;
        interrupted = PyErr_CheckSignals() != 0;
      }
      lock.lock();
      if (interrupted) {
        run.cancel();
        finished.wait(lock, [&] { return done; });
        break;
      }
    }
    lock.unlock();
    worker.join();
  }
  if (interrupted) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

// What a render needs once the Python arguments are read: the scene (as JSON), where it came
// from, and the data already in memory if any.
struct SceneRequest {
  Json scene = Json::object();
  std::string sourceName = kSource;
  std::filesystem::path baseDir = std::filesystem::current_path();
  std::shared_ptr<const TetMesh> mesh;
  std::shared_ptr<const Volume> volume;
};

SceneRequest sceneRequest(const py::object& data, const py::object& size, const py::object& camera,
                          const py::object& transferFunction, const py::object& method,
                          const py::object& index, const py::object& threads,
                          const py::object& field, const py::kwargs& options) {
  SceneRequest r;
  if (py::isinstance<PyMesh>(data)) {
    r.mesh = data.cast<const PyMesh&>().mesh;
    r.scene["mesh"] = kInMemory;
  } else if (py::isinstance<PyVolume>(data)) {
    r.volume = data.cast<const PyVolume&>().volume;
    r.scene["volume"] = kInMemory;
  } else if (py::isinstance<py::dict>(data)) {
    r.scene = toJson(data);
    r.sourceName = "scene dict";
  } else if (py::isinstance<py::str>(data) || py::hasattr(data, "__fspath__")) {
    const std::filesystem::path path = pathText(data);
    requireFile(path);
    r.sourceName = path.string();
    if (isSceneFile(path)) {
      std::ifstream in(path, std::ios::binary);
      if (!in) throw DataError(path.string() + ": cannot open the scene file");
      std::ostringstream text;
      text << in.rdbuf();
      r.scene = parseJsonText(text.str(), path.string(), /*allowComments=*/true);
      if (!r.scene.is_object())
        throw DataError(path.string() + ": the scene must be a JSON object");
      r.baseDir = path.parent_path();
    } else {
      r.scene[isVolumeFile(path) ? "volume" : "mesh"] = std::filesystem::absolute(path).string();
    }
  } else {
    throw py::type_error(
        "volflow: expected a Mesh, a Volume, a scene dict or the path of a scene or data file");
  }
  if (!camera.is_none()) r.scene["camera"] = toJson(camera);
  if (!transferFunction.is_none()) r.scene["transfer_function"] = toJson(transferFunction);
  if (!field.is_none()) r.scene["field"] = field.cast<std::string>();
  if (!size.is_none()) {
    const auto [w, h] = size.cast<std::pair<int, int>>();
    r.scene["image"] = {{"width", w}, {"height", h}};
  }
  Json& render = r.scene["render"];
  if (render.is_null()) render = Json::object();
  if (!method.is_none()) render["method"] = method.cast<std::string>();
  if (!index.is_none()) render["index"] = index.cast<std::string>();
  if (!threads.is_none()) render["threads"] = threads.cast<int>();
  for (const auto& [key, value] : options) render[key.cast<std::string>()] = toJson(value);
  return r;
}

struct Prepared {
  Scene scene;
  SceneData data;
};

// The C++ half: parse the scene, read or adopt the data (no Python objects are touched).
Prepared prepare(const SceneRequest& r) {
  Prepared p;
  p.scene = parseSceneText(r.scene.dump(), r.sourceName, r.baseDir);
  const std::size_t maxMemoryBytes = p.scene.render.maxMemoryBytes;
  if (r.mesh) {
    p.data = meshSceneData(r.mesh, p.scene, maxMemoryBytes);
  } else if (r.volume) {
    p.data = volumeSceneData(r.volume, p.scene, maxMemoryBytes);
  } else {
    p.data = loadSceneData(p.scene, maxMemoryBytes);
  }
  return p;
}

// A camera dict checked as the scene file's "camera".
Camera parseCamera(const py::object& camera, const std::string& sourceName) {
  Json scene = {{"mesh", kInMemory}};
  scene["camera"] = toJson(camera);
  return *parseSceneText(scene.dump(), sourceName, ".").camera;
}

class PyRenderer {
 public:
  PyRenderer(const py::object& data, const py::object& size, const py::object& camera,
             const py::object& transferFunction, const py::object& method, const py::object& index,
             const py::object& threads, const py::object& field, const py::kwargs& options) {
    const SceneRequest request =
        sceneRequest(data, size, camera, transferFunction, method, index, threads, field, options);
    auto built = runInterruptibly<std::pair<Prepared, std::shared_ptr<Renderer>>>(0, [&] {
      Prepared p = prepare(request);
      const ThreadLimit limit(p.scene.render.threads);
      std::shared_ptr<Renderer> renderer = makeRenderer(p.data, p.scene.render, setupStats_);
      return std::make_pair(std::move(p), std::move(renderer));
    });
    scene_ = std::move(built.first.scene);
    data_ = std::move(built.first.data);
    renderer_ = std::move(built.second);
    camera_ = sceneCamera(scene_, data_);
    validateCamera(camera_, scene_.sourceName.c_str());
  }

  py::object render(const py::object& camera, const py::object& size, bool withStats) const {
    const Camera c = camera.is_none() ? camera_ : parseCamera(camera, scene_.sourceName);
    int w = scene_.widthPx;
    int h = scene_.heightPx;
    if (!size.is_none()) std::tie(w, h) = size.cast<std::pair<int, int>>();
    validateImageSize(w, h, scene_.sourceName);
    const View view(c, w, h);
    auto [image, stats] = runInterruptibly<std::pair<Image, RunStats>>(scene_.render.threads, [&] {
      RunStats s;
      Image i = renderer_->renderFrame(view, s);
      return std::make_pair(std::move(i), std::move(s));
    });
    py::array array = imageArray(std::move(image));
    if (!withStats) return array;
    py::dict d = statsDict(stats);
    d["setup"] = statsDict(setupStats_);
    d["method"] = toString(scene_.render.method);
    return py::make_tuple(array, d);
  }

  py::dict camera() const { return cameraDict(camera_); }
  py::tuple bounds() const {
    const Bounds3& b = data_.bounds;
    return py::make_tuple(py::make_tuple(b.lo.x, b.lo.y, b.lo.z),
                          py::make_tuple(b.hi.x, b.hi.y, b.hi.z));
  }
  std::string method() const { return toString(scene_.render.method); }
  py::tuple size() const { return py::make_tuple(scene_.widthPx, scene_.heightPx); }

 private:
  Scene scene_;
  SceneData data_;
  std::shared_ptr<Renderer> renderer_;
  Camera camera_;
  RunStats setupStats_;
};

PyMesh makeMesh(const py::array_t<float, py::array::c_style | py::array::forcecast>& points,
                const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& tets,
                const py::object& fields) {
  if (points.ndim() != 2 || points.shape(1) != 3) {
    throw py::value_error("Mesh: points must have shape (N, 3)");
  }
  if (tets.ndim() != 2 || tets.shape(1) != 4) {
    throw py::value_error("Mesh: tets must have shape (M, 4)");
  }
  auto mesh = std::make_shared<TetMesh>();
  const auto n = static_cast<std::size_t>(points.shape(0));
  mesh->positions.resize(n);
  std::memcpy(mesh->positions.data(), points.data(), n * sizeof(glm::vec3));
  const auto* t = tets.data();
  mesh->tets.resize(static_cast<std::size_t>(tets.shape(0)));
  for (std::size_t i = 0; i < mesh->tets.size(); ++i) {
    for (int k = 0; k < 4; ++k) {
      const std::int64_t v = t[4 * i + k];
      if (v < 0 || static_cast<std::size_t>(v) >= n) {
        throw py::value_error("Mesh: tets[" + std::to_string(i) + "] names vertex " +
                              std::to_string(v) + ", outside [0, " + std::to_string(n) + ")");
      }
      mesh->tets[i][k] = static_cast<std::int32_t>(v);
    }
  }
  if (!fields.is_none()) {
    for (const auto& [key, value] : fields.cast<py::dict>()) {
      const std::string name = key.cast<std::string>();
      const auto a = value.cast<py::array_t<float, py::array::c_style | py::array::forcecast>>();
      if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n) {
        throw py::value_error("Mesh: field '" + name + "' must have one value per point (" +
                              std::to_string(n) + ")");
      }
      mesh->fields.push_back({name, std::vector<float>(a.data(), a.data() + n)});
    }
  }
  return PyMesh{std::move(mesh)};
}

PyVolume makeVolume(const py::array_t<float, py::array::c_style | py::array::forcecast>& array,
                    const std::array<double, 3>& spacing, const std::array<double, 3>& origin,
                    const std::string& field) {
  if (array.ndim() != 3) throw py::value_error("Volume: the array must have shape (nz, ny, nx)");
  auto volume = std::make_shared<Volume>();
  volume->dims = {static_cast<int>(array.shape(2)), static_cast<int>(array.shape(1)),
                  static_cast<int>(array.shape(0))};
  if (volume->voxelCount() == 0) throw py::value_error("Volume: the array is empty");
  for (int i = 0; i < 3; ++i) {
    if (!(spacing[i] > 0.0) || !std::isfinite(spacing[i])) {
      throw py::value_error("Volume: spacing must be positive and finite");
    }
    if (!std::isfinite(origin[i])) throw py::value_error("Volume: origin must be finite");
  }
  volume->spacing = {spacing[0], spacing[1], spacing[2]};
  volume->origin = {origin[0], origin[1], origin[2]};
  volume->fieldName = field;
  volume->voxels.assign(array.data(), array.data() + volume->voxelCount());
  return PyVolume{std::move(volume)};
}

py::dict compareDict(const py::object& a, const py::object& b, double tolerance) {
  const ImageComparison c =
      compareImages(imageFrom(a, "compare: a"), imageFrom(b, "compare: b"), tolerance, "a", "b");
  auto channel = [](const ChannelError& e) {
    py::dict d;
    d["rmse"] = e.rmse;
    d["psnr"] = e.psnr;
    d["max_abs"] = e.maxAbs;
    return d;
  };
  py::dict d;
  d["width"] = c.widthPx;
  d["height"] = c.heightPx;
  d["rmse"] = c.overall.rmse;
  d["psnr"] = c.overall.psnr;
  d["max_abs"] = c.overall.maxAbs;
  d["max_abs_pixel"] = py::make_tuple(c.maxErrorX, c.maxErrorY);
  d["tolerance"] = c.tolerance;
  d["pixels_over_tolerance"] = c.pixelsOverTolerance;
  d["identical"] = c.overall.maxAbs == 0.0;
  py::dict channels;
  const char* names[] = {"r", "g", "b", "a"};
  for (int i = 0; i < 4; ++i) channels[names[i]] = channel(c.channel[i]);
  d["channels"] = channels;
  return d;
}

}  // namespace
}  // namespace vf::python

PYBIND11_MODULE(volflow, m) {
  using namespace vf;
  using namespace vf::python;
  m.doc() =
      "volflow: volume rendering of tetrahedral meshes and rectilinear volumes on CPUs. Images "
      "are float32 arrays (H, W, 4), premultiplied RGBA, row 0 at the top.";

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const UsageError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const DataError& e) {
      PyErr_SetString(isFileProblem(e.what()) ? PyExc_OSError : PyExc_ValueError, e.what());
    }
  });

  py::class_<PyMesh>(m, "Mesh",
                     "A tetrahedral mesh: points (N, 3) float32, tets (M, 4) int32, and per-point "
                     "fields (N,) float32, as read-only NumPy views of the mesh's own memory.")
      .def(py::init(&makeMesh), py::arg("points"), py::arg("tets"), py::arg("fields") = py::none())
      .def_property_readonly("points",
                             [](py::object self) {
                               const TetMesh& mesh = *self.cast<const PyMesh&>().mesh;
                               return view(&mesh.positions.data()->x,
                                           {static_cast<py::ssize_t>(mesh.positions.size()), 3},
                                           self);
                             })
      .def_property_readonly("tets",
                             [](py::object self) {
                               const TetMesh& mesh = *self.cast<const PyMesh&>().mesh;
                               return view(mesh.tets.data()->data(),
                                           {static_cast<py::ssize_t>(mesh.tets.size()), 4}, self);
                             })
      .def_property_readonly("fields",
                             [](py::object self) {
                               const TetMesh& mesh = *self.cast<const PyMesh&>().mesh;
                               py::dict fields;
                               for (const ScalarField& f : mesh.fields) {
                                 fields[py::str(f.name)] =
                                     view(f.values.data(),
                                          {static_cast<py::ssize_t>(f.values.size())}, self);
                               }
                               return fields;
                             })
      .def("__repr__", [](const PyMesh& self) {
        std::string names;
        for (const ScalarField& f : self.mesh->fields) {
          names += (names.empty() ? "" : ", ") + f.name;
        }
        return "<volflow.Mesh " + std::to_string(self.mesh->vertexCount()) + " points, " +
               std::to_string(self.mesh->tetCount()) + " tets, fields: " + names + ">";
      });

  py::class_<PyVolume>(m, "Volume",
                       "A rectilinear volume: array[z, y, x] float32 (a read-only view), spacing "
                       "and origin as (x, y, z).")
      .def(py::init(&makeVolume), py::arg("array"),
           py::arg("spacing") = std::array<double, 3>{1.0, 1.0, 1.0},
           py::arg("origin") = std::array<double, 3>{0.0, 0.0, 0.0}, py::arg("field") = "scalars")
      .def_property_readonly("array",
                             [](py::object self) {
                               const Volume& v = *self.cast<const PyVolume&>().volume;
                               return view(v.voxels.data(), {v.dims.z, v.dims.y, v.dims.x}, self);
                             })
      .def_property_readonly("spacing",
                             [](const PyVolume& v) {
                               const auto& s = v.volume->spacing;
                               return py::make_tuple(s.x, s.y, s.z);
                             })
      .def_property_readonly("origin",
                             [](const PyVolume& v) {
                               const auto& o = v.volume->origin;
                               return py::make_tuple(o.x, o.y, o.z);
                             })
      .def_property_readonly("field", [](const PyVolume& v) { return v.volume->fieldName; })
      .def("__repr__", [](const PyVolume& v) {
        const auto& d = v.volume->dims;
        return "<volflow.Volume " + std::to_string(d.x) + "x" + std::to_string(d.y) + "x" +
               std::to_string(d.z) + " '" + v.volume->fieldName + "'>";
      });

  m.def(
      "read",
      [](const py::object& path, const py::object& field) -> py::object {
        const std::filesystem::path p = pathText(path);
        requireFile(p);
        if (isVolumeFile(p)) {
          return py::cast(PyVolume{std::make_shared<const Volume>(readVolume(p))});
        }
        MeshReadOptions options;
        if (!field.is_none()) options.plot3dField = field.cast<std::string>();
        return py::cast(PyMesh{std::make_shared<const TetMesh>(readMesh(p, options))});
      },
      py::arg("path"), py::arg("field") = py::none(),
      "Reads a mesh or volume file (any format volflow reads); `field` picks a PLOT3D field.");

  py::class_<PyRenderer>(m, "Renderer",
                         "A render method set up once for its data (topology, index, bricks), "
                         "then rendered with any camera.")
      .def(py::init<const py::object&, const py::object&, const py::object&, const py::object&,
                    const py::object&, const py::object&, const py::object&, const py::object&,
                    const py::kwargs&>(),
           py::arg("data"), py::arg("size") = py::none(), py::arg("camera") = py::none(),
           py::arg("transfer_function") = py::none(), py::arg("method") = py::none(),
           py::arg("index") = py::none(), py::arg("threads") = py::none(),
           py::arg("field") = py::none())
      .def("render", &PyRenderer::render, py::arg("camera") = py::none(),
           py::arg("size") = py::none(), py::arg("stats") = false,
           "The image (H, W, 4) for this camera dict (default: the scene's, or one framing the "
           "data); with stats=True also the run statistics.")
      .def_property_readonly("camera", &PyRenderer::camera,
                             "The default camera as a dict of the scene file's keys.")
      .def_property_readonly("bounds", &PyRenderer::bounds)
      .def_property_readonly("method", &PyRenderer::method)
      .def_property_readonly("size", &PyRenderer::size);

  m.def(
      "render",
      [](const py::object& data, const py::object& size, const py::object& camera,
         const py::object& transferFunction, const py::object& method, const py::object& index,
         const py::object& threads, const py::object& field, bool stats,
         const py::kwargs& options) {
        const PyRenderer renderer(data, size, camera, transferFunction, method, index, threads,
                                  field, options);
        return renderer.render(py::none(), py::none(), stats);
      },
      py::arg("data"), py::arg("size") = py::none(), py::arg("camera") = py::none(),
      py::arg("transfer_function") = py::none(), py::arg("method") = py::none(),
      py::arg("index") = py::none(), py::arg("threads") = py::none(), py::arg("field") = py::none(),
      py::arg("stats") = false,
      "Renders a Mesh, a Volume, a scene dict or a scene/data file path. camera and "
      "transfer_function are dicts of the scene file's keys; other keyword arguments are render "
      "options (tiles='8x8', integrator='partial', ...).");

  m.def("compare", &compareDict, py::arg("a"), py::arg("b"), py::arg("tolerance") = 0.0,
        "The metrics `volflow compare` prints, for two images (arrays or file paths).");
  m.def(
      "write_image",
      [](const py::object& path, const py::object& image) {
        const std::filesystem::path p = pathText(path);
        checkWritableImagePath(p);
        writeImage(imageFrom(image, "write_image"), p);
      },
      py::arg("path"), py::arg("image"),
      "Writes an (H, W, 4) premultiplied image: .exr exactly, .png as 8-bit straight alpha.");
  m.def(
      "read_image",
      [](const py::object& path) {
        const std::filesystem::path p = pathText(path);
        requireFile(p);
        return imageArray(readImage(p));
      },
      py::arg("path"), "Reads an image file into a premultiplied float32 (H, W, 4) array.");
  m.def("colormaps", &builtInColorMapNames, "The built-in ParaView presets' names.");
}
