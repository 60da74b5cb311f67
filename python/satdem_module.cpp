// The Python module `satdem` (docs/PYTHON.md): a steppable Run over satdem::Run, its history,
// summary, particle and link arrays, checkpoints; the single-link driver; the scenario keys.
// A front end like the CLI: it reads SATDEM_SAMPLE_CACHE, sets the thread count, and turns
// InputError into satdem.Error (a ValueError) with the CLI's message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "model/link_driver.hpp"
#include "model/link_params.hpp"
#include "run/run.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace {

/// Steps between two checks for Ctrl-C (PyErr_CheckSignals) while stepping without the GIL.
constexpr std::int64_t kSignalCheckSteps = 1000;

py::object json_to_python(const nlohmann::json& j) {
  // json.loads of the text summary.json holds: the same dict as reading the file
  return py::module_::import("json").attr("loads")(j.dump());
}

/// "key=value" as `--set` takes it: Python's str() of a number (the shortest text that reads
/// back the same double), true/false for a bool, a string as it is.
std::string override_text(const std::string& key, const py::handle& value) {
  std::string v;
  if (py::isinstance<py::bool_>(value))
    v = value.cast<bool>() ? "true" : "false";
  else if (py::isinstance<py::str>(value))
    v = value.cast<std::string>();
  else if (py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value))
    v = py::str(value).cast<std::string>();
  else if (py::isinstance<py::sequence>(value)) {
    v = "[";
    bool first = true;
    for (const auto& item : value.cast<py::sequence>()) {
      v += (first ? "" : ", ") + py::str(item).cast<std::string>();
      first = false;
    }
    v += "]";
  } else
    throw satdem::InputError(
        fmt::format("--set {}: a value must be a number, a bool, a string or a list", key));
  return key + "=" + v;
}

void set_threads(const std::optional<int>& threads) {
#ifdef _OPENMP
  if (threads && *threads > 0) omp_set_num_threads(*threads);
#else
  (void)threads;
#endif
}

class PyRun {
 public:
  PyRun(const py::object& scenario, const py::object& out, const py::dict& set,
        std::optional<int> threads, bool force)
      : threads_(threads) {
    if (threads && *threads < 0)
      throw satdem::InputError(fmt::format("threads = {}: must be >= 1", *threads));
    std::vector<std::string> overrides;
    for (const auto& [k, v] : set)
      overrides.push_back(override_text(py::str(k).cast<std::string>(), v));
    const std::string text =
        py::str(py::module_::import("os").attr("fspath")(scenario)).cast<std::string>();
    satdem::Scenario s;
    // a TOML string has a newline or an '=' where a file name has none
    if (text.find('\n') != std::string::npos || text.find('=') != std::string::npos)
      s = satdem::parse_scenario(text, "<scenario string>", overrides, fs::current_path());
    else
      s = satdem::load_scenario(text, overrides);
    satdem::RunOptions opt = options(out, force);
    set_threads(threads_);
    py::gil_scoped_release release;
    run_ = std::make_unique<satdem::Run>(s, opt);
  }

  PyRun(std::unique_ptr<satdem::Run> run, std::optional<int> threads)
      : threads_(threads), run_(std::move(run)) {}

  static satdem::RunOptions options(const py::object& out, bool force) {
    satdem::RunOptions opt;
    opt.quiet = true;
    opt.force = force;
    opt.write_files = !out.is_none();
    if (opt.write_files)
      opt.out_dir = py::str(py::module_::import("os").attr("fspath")(out)).cast<std::string>();
    // SATDEM_SAMPLE_CACHE: a folder of generated samples (docs/SAMPLE_FORMAT.md, "Sample cache")
    opt.sample_cache_dir = satdem::sample::sample_cache_dir_from_environment();
    return opt;
  }

  static PyRun resume(const py::object& path, const py::object& out, std::optional<int> threads) {
    const fs::path file =
        py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
    satdem::RunOptions opt = options(out, true);
    set_threads(threads);
    std::unique_ptr<satdem::Run> run;
    {
      py::gil_scoped_release release;
      run = std::make_unique<satdem::Run>(satdem::Run::resume(file, opt));
    }
    return PyRun(std::move(run), threads);
  }

  std::int64_t advance(std::int64_t steps) {
    if (steps < 0)
      throw satdem::InputError(fmt::format("advance({}): the number of steps must be >= 0", steps));
    set_threads(threads_);
    std::int64_t done = 0;
    while (!run_->finished() && done < steps) {
      const std::int64_t chunk = std::min(steps - done, kSignalCheckSteps);
      std::int64_t n = 0;
      {
        py::gil_scoped_release release;
        n = run_->advance(chunk);
      }
      done += n;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (n < chunk) break;
    }
    if (steps == 0 && !run_->finished()) {
      py::gil_scoped_release release;
      run_->advance(0);
    }
    return done;
  }

  py::object run_to_end() {
    advance(std::numeric_limits<std::int64_t>::max());
    return summary();
  }

  py::object summary() const { return json_to_python(run_->summary()); }

  py::dict history() const {
    const satdem::History& h = run_->history();
    const auto& columns = satdem::history_columns();
    py::dict d;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string name(columns[c].name);
      switch (columns[c].format) {
        case satdem::ColumnFormat::Text: {
          py::list l;
          for (const auto& t : h.texts(c)) l.append(t);
          d[name.c_str()] = py::module_::import("numpy").attr("array")(l, py::arg("dtype") = "str");
          break;
        }
        case satdem::ColumnFormat::Integer: {
          const auto& v = h.numbers(c);
          py::array_t<std::int64_t> a(static_cast<py::ssize_t>(v.size()));
          auto m = a.mutable_unchecked<1>();
          for (std::size_t i = 0; i < v.size(); ++i)
            m(static_cast<py::ssize_t>(i)) = static_cast<std::int64_t>(v[i]);
          d[name.c_str()] = a;
          break;
        }
        default: {
          const auto& v = h.numbers(c);
          d[name.c_str()] = py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
        }
      }
    }
    return d;
  }

  /// numpy arrays over the particle vectors, without copy, read-only, kept alive by `self`.
  static py::dict particles(py::object self) {
    const satdem::Particles& P = self.cast<PyRun&>().run_->particles();
    const auto n = static_cast<py::ssize_t>(P.size());
    static_assert(sizeof(satdem::Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
    auto view3 = [&](const std::vector<satdem::Vec3>& v) {
      py::array_t<double> a({n, py::ssize_t{3}},
                            {py::ssize_t{sizeof(satdem::Vec3)}, py::ssize_t{sizeof(double)}},
                            v.data()->data(), self);
      py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
      return a;
    };
    auto view1 = [&](const std::vector<double>& v) {
      py::array_t<double> a({n}, {py::ssize_t{sizeof(double)}}, v.data(), self);
      py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
      return a;
    };
    py::dict d;
    d["positions"] = view3(P.position);
    d["velocities"] = view3(P.velocity);
    d["radii"] = view1(P.radius);
    d["saturation"] = view1(P.saturation);
    return d;
  }

  /// The links as they are now (copies: the link arrays may be compacted between steps).
  py::dict links() const {
    const satdem::Interactions& L = run_->links();
    const std::size_t m = L.size();
    py::array_t<std::int64_t> idx({static_cast<py::ssize_t>(m), py::ssize_t{2}});
    py::array_t<double> damage(static_cast<py::ssize_t>(m)), sn(static_cast<py::ssize_t>(m)),
        ss(static_cast<py::ssize_t>(m));
    py::array_t<bool> broken(static_cast<py::ssize_t>(m));
    auto I = idx.mutable_unchecked<2>();
    auto D = damage.mutable_unchecked<1>();
    auto N = sn.mutable_unchecked<1>();
    auto S = ss.mutable_unchecked<1>();
    auto B = broken.mutable_unchecked<1>();
    for (std::size_t k = 0; k < m; ++k) {
      const auto i = static_cast<py::ssize_t>(k);
      I(i, 0) = L.pair[k][0];
      I(i, 1) = L.pair[k][1];
      D(i) = L.damage[k];
      B(i) = (L.state[k] & satdem::kBroken) != 0;
      N(i) = L.sigma_n[k];
      const satdem::Vec3 f = L.force_b[k];
      const satdem::Vec3 n = L.normal[k];
      const double area = L.geometry[k].area;
      S(i) = area > 0 ? (f - f.dot(n) * n).norm() / area : 0.0;
    }
    py::dict d;
    d["indices"] = idx;
    d["damage"] = damage;
    d["broken"] = broken;
    d["normal_stress"] = sn;
    d["shear_stress"] = ss;
    return d;
  }

  void set_confining_pressure(double mpa) { run_->set_confining_pressure(mpa); }
  void checkpoint(const py::object& path) const {
    run_->checkpoint(py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>());
  }
  bool finished() const { return run_->finished(); }
  std::int64_t step() const { return run_->step(); }
  double time() const { return run_->time(); }

 private:
  std::optional<int> threads_;
  std::unique_ptr<satdem::Run> run_;
};

satdem::model::LinkParams link_params(const py::object& params) {
  if (params.is_none()) return satdem::model::r30a7();
  if (py::isinstance<py::dict>(params)) {
    satdem::model::LinkParams p = satdem::model::r30a7();
    for (const auto& [k, v] : params.cast<py::dict>())
      satdem::model::set_param(p, py::str(k).cast<std::string>(), v.cast<double>(), "params");
    satdem::model::validate(p, "params");
    return p;
  }
  return satdem::model::read_params(
      py::str(py::module_::import("os").attr("fspath")(params)).cast<std::string>());
}

py::dict link_response(double sr,
                       py::array_t<double, py::array::c_style | py::array::forcecast> eps_n,
                       py::array_t<double, py::array::c_style | py::array::forcecast> eps_s,
                       const py::object& params) {
  if (!(sr >= 0 && sr <= 1))
    throw satdem::InputError(
        fmt::format("--sr {:g}: the saturation ratio S_r must be in [0, 1]", sr));
  if (eps_n.ndim() != 1 || eps_s.ndim() != 1 || eps_n.size() != eps_s.size())
    throw satdem::InputError(
        fmt::format("link_response: eps_n and eps_s must be 1-d arrays of the same length "
                    "(got {} and {} values)",
                    eps_n.size(), eps_s.size()));
  const satdem::model::LinkParams p = link_params(params);
  std::vector<satdem::model::PathPoint> path(static_cast<std::size_t>(eps_n.size()));
  auto en = eps_n.unchecked<1>();
  auto es = eps_s.unchecked<1>();
  for (std::size_t i = 0; i < path.size(); ++i) {
    path[i] = {en(static_cast<py::ssize_t>(i)), es(static_cast<py::ssize_t>(i))};
    if (!std::isfinite(path[i].eps_n) || !std::isfinite(path[i].eps_s))
      throw satdem::InputError(
          fmt::format("link_response: row {}: the strains must be finite numbers", i + 1));
  }
  std::vector<satdem::model::CurveRow> rows;
  satdem::model::drive_link(p, sr, path, rows);
  const auto& columns = satdem::model::link_curve_columns();
  std::vector<py::array_t<double>> out;
  for (std::size_t c = 0; c < columns.size(); ++c)
    out.emplace_back(static_cast<py::ssize_t>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::vector<double> v = satdem::model::link_curve_values(rows[i]);
    for (std::size_t c = 0; c < columns.size(); ++c)
      out[c].mutable_at(static_cast<py::ssize_t>(i)) = v[c];
  }
  py::dict d;
  for (std::size_t c = 0; c < columns.size(); ++c) d[std::string(columns[c]).c_str()] = out[c];
  return d;
}

py::list keys() {
  py::list l;
  for (const auto& k : satdem::scenario_key_table()) {
    py::dict d;
    d["key"] = k.key;
    d["type"] = k.type;
    d["unit"] = k.unit;
    d["default"] = k.default_text;
    d["doc"] = k.doc;
    if (!k.choices.empty()) {
      d["range"] = k.choices;
    } else if (k.type == "number" || k.type == "integer" || k.type == "array of 3 numbers") {
      d["range"] = py::make_tuple(k.min, k.max);
      d["min_inclusive"] = k.min_inclusive;
    } else {
      d["range"] = py::none();
    }
    l.append(d);
  }
  return l;
}

}  // namespace

PYBIND11_MODULE(satdem, m) {
  m.doc() =
      "satdem: discrete elements for concrete under high stress, with free water (docs/PYTHON.md)";
  m.attr("__version__") = SATDEM_VERSION;
  // bad input: a ValueError with the message the CLI prints after "satdem: error: "
  py::register_exception<satdem::InputError>(m, "Error", PyExc_ValueError);
  py::register_exception<satdem::NumericalError>(m, "NumericalError", PyExc_RuntimeError);

  py::class_<PyRun>(m, "Run", "One run of a scenario, stepped from Python (docs/PYTHON.md)")
      .def(py::init<const py::object&, const py::object&, const py::dict&, std::optional<int>,
                    bool>(),
           py::arg("scenario"), py::arg("out") = py::none(), py::arg("set") = py::dict(),
           py::arg("threads") = py::none(), py::kw_only(), py::arg("force") = false,
           "scenario: a scenario file or TOML text; out: the output folder (None: no files); set: "
           "key -> value "
           "as --set; threads: OpenMP threads (None: as OpenMP decides)")
      .def("advance", &PyRun::advance, py::arg("steps"),
           "advance by up to `steps` steps (fewer at the end of the run); returns the steps done")
      .def("run", &PyRun::run_to_end,
           "advance to the end; returns the summary (summary.json as a dict)")
      .def_property_readonly("finished", &PyRun::finished)
      .def_property_readonly("step", &PyRun::step)
      .def_property_readonly("time", &PyRun::time)
      .def("history", &PyRun::history,
           "the history rows so far: column name -> numpy array, as history.csv")
      .def("summary", &PyRun::summary, "summary.json as a dict (status 'running' before the end)")
      .def_property_readonly(
          "particles", &PyRun::particles,
          "numpy views (no copy, read-only) of positions, velocities, radii, saturation")
      .def_property_readonly(
          "links", &PyRun::links,
          "indices, damage, broken, normal_stress (tension positive) and shear_stress [Pa]")
      .def("set_confining_pressure", &PyRun::set_confining_pressure, py::arg("mpa"),
           "a new confining pressure of a triaxial test [MPa], from the next step on")
      .def("checkpoint", &PyRun::checkpoint, py::arg("path"),
           "save the state; Run.resume(path) continues it")
      .def_static("resume", &PyRun::resume, py::arg("path"), py::arg("out") = py::none(),
                  py::arg("threads") = py::none(),
                  "continue a run from a checkpoint file (or a run's folder)");

  m.def("link_response", &link_response, py::arg("sr"), py::arg("eps_n"), py::arg("eps_s"),
        py::arg("params") = py::none(),
        "one unit link of the saturated law along a strain path (tension positive): the columns of "
        "`satdem link`");
  m.def("keys", &keys, "every scenario key with its type, unit, default and range");
}
