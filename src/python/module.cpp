// The Python module `oscillon` (its compiled part, oscillon._oscillon; python/oscillon/ adds the
// run-directory readers): run files and RunConfig, the Simulation, snapshots as numpy arrays and
// the measurements of src/analysis. Python conventions throughout: snake_case, numpy arrays,
// exceptions (ConfigError, SimulationError), docstrings that give the units.
//
// Units (oscillon's): grain diameter sigma = 1, grain mass m = 1, gravity g = 1, so times are in
// sqrt(sigma/g), velocities in sqrt(g sigma), energies in m g sigma.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <optional>
#include <string>
#include <vector>

#include "analysis/analysis.hpp"
#include "core/config.hpp"
#include "core/snapshot.hpp"
#include "io/run_file.hpp"
#include "output/strobe_measure.hpp"
#include "python/simulation.hpp"
#include "sim/engine.hpp"

PYBIND11_MAKE_OPAQUE(std::vector<osc::Stage>)

namespace py = pybind11;
using namespace pybind11::literals;

namespace osc::python {
namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles for numpy views");

// ---- numpy <-> C++ ------------------------------------------------------------------------------

// An (n, 3) view of a Vec3 array owned by `base` (no copy; writable).
py::array_t<double> vec3_view(std::vector<Vec3>& v, py::handle base) {
  return py::array_t<double>({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}},
                             {static_cast<py::ssize_t>(sizeof(Vec3)), static_cast<py::ssize_t>(sizeof(double))},
                             reinterpret_cast<double*>(v.data()), base);
}

std::vector<Vec3> vec3_from(const py::array_t<double, py::array::c_style | py::array::forcecast>& a,
                            const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + " must have shape (n, 3)");
  std::vector<Vec3> v(static_cast<std::size_t>(a.shape(0)));
  const double* p = a.data();
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
  return v;
}

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A field as numpy: (ny, nx), row = y.
py::array_t<double> field_array(const analysis::Field2D& f) {
  py::array_t<double> a({f.grid.ny, f.grid.nx});
  std::copy(f.data.begin(), f.data.end(), a.mutable_data());
  return a;
}

// A 2-D field (ny, nx) or a 1-D profile (nx) over a box Lx x Ly, with its grid.
analysis::Field2D field_from(const Array& a, double Lx, double Ly) {
  if (a.ndim() != 1 && a.ndim() != 2) throw py::value_error("a field must be 1-D (nx) or 2-D (ny, nx)");
  if (!(Lx > 0 && Ly > 0)) throw py::value_error("Lx and Ly must be > 0");
  analysis::Field2D f;
  f.grid.nx = static_cast<int>(a.shape(a.ndim() - 1));
  f.grid.ny = a.ndim() == 2 ? static_cast<int>(a.shape(0)) : 1;
  f.grid.dx = Lx / f.grid.nx;
  f.grid.dy = Ly / f.grid.ny;
  f.data.assign(a.data(), a.data() + a.size());
  return f;
}

analysis::Grid2D grid_of(const Snapshot& s, double spacing, std::optional<double> spacing_y) {
  if (!(spacing > 0) || (spacing_y && !(*spacing_y > 0))) throw py::value_error("spacing must be > 0");
  return analysis::make_grid(s.Lx, s.Ly, spacing, spacing_y.value_or(spacing));
}

template <class T>
py::array_t<T> array_of(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

template <class T>
py::array_t<double> table_of(const std::vector<std::vector<T>>& rows) {
  const py::ssize_t n0 = static_cast<py::ssize_t>(rows.size());
  const py::ssize_t n1 = rows.empty() ? 0 : static_cast<py::ssize_t>(rows.front().size());
  py::array_t<double> a({n0, n1});
  auto m = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n0; ++i)
    for (py::ssize_t j = 0; j < n1; ++j) m(i, j) = static_cast<double>(rows[i][j]);
  return a;
}

std::string law_name(RestitutionLaw l) { return l == RestitutionLaw::Constant ? "constant" : "velocity"; }
RestitutionLaw law_of(const std::string& s) {
  if (s == "velocity") return RestitutionLaw::VelocityDependent;
  if (s == "constant") return RestitutionLaw::Constant;
  throw py::value_error("law must be 'velocity' (Eq. 7) or 'constant', got '" + s + "'");
}

// A Python value as the text of a change: "drive.Gamma=2.5".
std::string change_text(const std::string& key, const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return key + "=" + (value.cast<bool>() ? "true" : "false");
  if (py::isinstance<py::int_>(value)) return key + "=" + py::str(value).cast<std::string>();
  if (py::isinstance<py::float_>(value)) return key + "=" + io::toml_float(value.cast<double>());
  if (py::isinstance<py::str>(value)) return key + "=" + io::toml_quote(value.cast<std::string>());
  throw py::type_error(key + ": a change takes a number or a string");
}

// ---- the Simulation as Python sees it -----------------------------------------------------------

// The Python object: the run, and a Python error waiting to be raised (a KeyboardInterrupt, or an
// exception of a callback) once the run has stopped at a cycle boundary.
struct PySimulation {
  PySimulation(const RunConfig& c, const std::string& dir, bool force, bool quiet)
      : owned(std::make_unique<Simulation>(c, dir, force, quiet)), run(*owned) {}
  explicit PySimulation(std::unique_ptr<Simulation> s) : owned(std::move(s)), run(*owned) {}
  std::unique_ptr<Simulation> owned;
  Simulation& run;
  std::optional<py::error_already_set> pending;
  int in_callback = 0;  // > 0 while a callback runs (the engine paused: its state may be read)

  // The engine's state is read only when it is not running, or from a callback: run() releases
  // the GIL, so another thread could otherwise read it mid-event.
  const Simulation& readable() const {
    if (run.running() && in_callback == 0)
      throw std::logic_error("the simulation is running (in another thread): read it from a callback or after run()");
    return run;
  }

  // At a cycle boundary (GIL not held): should the run stop? Ctrl-C (Python's SIGINT handler
  // raising KeyboardInterrupt) and callback errors say yes.
  bool interrupted() {
    py::gil_scoped_acquire gil;
    if (pending) return true;
    if (PyErr_CheckSignals() != 0) {
      pending.emplace();  // fetches the KeyboardInterrupt
      return true;
    }
    return false;
  }
  void raise_pending() {
    if (!pending) return;
    py::error_already_set e = std::move(*pending);
    pending.reset();
    throw e;
  }
  void run_cycles(std::optional<std::int64_t> cycles) {
    {
      py::gil_scoped_release nogil;
      run.run(cycles, [this] { return interrupted(); });
    }
    raise_pending();
  }
};

// A Python callable fired at drive phases with the Snapshot of that instant.
class Callback : public sim::Observer {
 public:
  Callback(PySimulation& owner, py::function fn, sim::Trigger trigger)
      : owner_(owner), fn_(std::move(fn)), trigger_(trigger) {}
  ~Callback() override {
    py::gil_scoped_acquire gil;
    fn_ = py::function();
  }
  sim::Trigger trigger() const override { return trigger_; }
  void on_sample(const sim::Engine& e, const sim::Context& ctx, const sim::Sample&) override {
    py::gil_scoped_acquire gil;
    if (owner_.pending) return;  // after an error the cycle ends without callbacks, then the run stops
    Snapshot s = e.snapshot();
    s.cycle = ctx.position.cycle;
    ++owner_.in_callback;
    try {
      fn_(py::cast(std::move(s)));
    } catch (py::error_already_set& err) {
      owner_.pending.emplace(std::move(err));
    }
    --owner_.in_callback;
  }

 private:
  PySimulation& owner_;
  py::function fn_;
  sim::Trigger trigger_;
};

// ---- docstrings ---------------------------------------------------------------------------------

constexpr const char* kModuleDoc = R"doc(oscillon: event-driven MD of vibrated granular layers (Moon, Swift & Swinney, PRE 69, 031301, 2004).

Units: grain diameter sigma = 1, grain mass m = 1, gravity g = 1; times in sqrt(sigma/g),
velocities in sqrt(g sigma), angular velocities in sqrt(g/sigma), energies in m g sigma.
Drive phase: the plate is at z_p = A sin(2 pi phase); phase 0 = plate at its mid-point moving up.

    import oscillon
    config = oscillon.load_run_file("examples/fig2-friction-removed.toml", overrides=["system.N=2000"])
    sim = oscillon.Simulation(config, directory="runs/py")     # the files of `oscillon run`
    sim.run(cycles=10)
    s = sim.snapshot()                                          # numpy arrays + time, phase, plate_z
    oscillon.column_density(s)
)doc";

constexpr const char* kSimulationDoc = R"doc(A run of a RunConfig, cycle by cycle under Python's control.

Simulation(config, directory=None, force=False, quiet=True)

config is checked as a run file is (ConfigError names the key). With a directory it writes the
same run directory as `oscillon run` (config.toml, checkpoint.bin, results.h5, trajectory.gsd,
status.json, log.txt, images/) and `oscillon resume DIRECTORY` continues it; an existing run
there is refused unless force=True. quiet=False prints the log and the progress line on stderr.
One process writes a run directory at a time: the simulation holds the directory's lock (as
`oscillon run` does) from its start, or resume, to the end of each run() and between runs leaves
it free, so that `oscillon resume` may continue the directory; a simulation whose directory was
continued so refuses to run on (open it again with Simulation.resume).

Every call leaves the engine at a cycle boundary (phase 0) except advance_to_phase. The engine
runs without the GIL. Ctrl-C (KeyboardInterrupt, also in Jupyter) stops the run at the next
cycle boundary: a checkpoint is written, status.json says "stopped", and the KeyboardInterrupt
is raised; the simulation (and `oscillon resume`) can go on from there. An engine failure
raises SimulationError with the engine's message; the simulation cannot go on after it.)doc";

}  // namespace
}  // namespace osc::python

using namespace osc;               // NOLINT: the module's code names the library's types plainly
using namespace osc::python;       // NOLINT

PYBIND11_MODULE(_oscillon, m) {
  m.doc() = kModuleDoc;

  // ---- exceptions --------------------------------------------------------------------------------
  static py::exception<io::ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  config_error.doc() =
      "Bad input: a run file, override or change that cannot be accepted. The message says where the value came "
      "from, names the key by its dotted path and gives the allowed range, exactly as the command line does; "
      "the attribute `key` holds that path ('grains.e0', 'stage.2.drive.Gamma'; '' when there is none).";
  static py::exception<sim::SimulationError> simulation_error(m, "SimulationError", PyExc_RuntimeError);
  simulation_error.doc() =
      "The dynamics could not go on (events piling up: inelastic collapse, rigid rings, ...). The message is the "
      "engine's: what happened, where and why.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::ConfigError& e) {
      const py::handle type = config_error;
      py::object err = type(e.what());
      err.attr("key") = e.key();
      PyErr_SetObject(config_error.ptr(), err.ptr());
    } catch (const sim::SimulationError& e) {
      simulation_error(e.what());
    }
  });

  // ---- configuration -----------------------------------------------------------------------------
  py::class_<Material>(m, "Material",
                       "Walton's collision parameters for one kind of contact (paper Sec. III, Eqs. 7-8).")
      .def(py::init<>())
      .def_readwrite("e0", &Material::e0, "normal restitution of Eq. (7), in [0, 1]")
      .def_readwrite("beta0", &Material::beta0, "maximum tangential restitution of Eq. (8), in [-1, 1]")
      .def_readwrite("mu", &Material::mu, "Coulomb friction of Eq. (8), >= 0")
      .def_property(
          "law", [](const Material& x) { return law_name(x.law); },
          [](Material& x, const std::string& s) { x.law = law_of(s); },
          "'velocity' (Eq. 7) or 'constant' (e = e0)")
      .def_readwrite("tc", &Material::tc, "TC model time [sqrt(sigma/g)], >= 0; 0 = off")
      .def("__repr__", [](const Material& x) {
        return py::str("Material(e0={}, beta0={}, mu={}, law='{}', tc={})")
            .format(x.e0, x.beta0, x.mu, law_name(x.law), x.tc);
      });

  py::class_<DriveSpec>(m, "Drive",
                        "The sinusoidal drive z_p = A sin(2 pi f t): given as (Gamma, fstar) or as (A, f).")
      .def(py::init<>())
      .def_readwrite("by_amplitude", &DriveSpec::by_amplitude, "True: A and f are given; False: Gamma and fstar")
      .def_readwrite("Gamma", &DriveSpec::Gamma, "A (2 pi f)^2 / g, > 0")
      .def_readwrite("fstar", &DriveSpec::fstar, "f sqrt(H / g), > 0 (H: layer depth at rest)")
      .def_readwrite("A", &DriveSpec::A, "amplitude [sigma]")
      .def_readwrite("f", &DriveSpec::f, "frequency [sqrt(g/sigma)]")
      .def("__repr__", [](const DriveSpec& d) {
        return d.by_amplitude ? py::str("Drive(A={}, f={})").format(d.A, d.f)
                              : py::str("Drive(Gamma={}, fstar={})").format(d.Gamma, d.fstar);
      });

  py::class_<Parameters>(m, "Parameters", "What a stage may change at its start: three materials and the drive.")
      .def(py::init<>())
      .def_readwrite("grains", &Parameters::grains, "grain-grain collisions")
      .def_readwrite("plate", &Parameters::plate, "grain-plate (and lid) collisions")
      .def_readwrite("sidewalls", &Parameters::sidewalls, "grain-sidewall collisions")
      .def_readwrite("drive", &Parameters::drive);

  py::class_<Stage>(m, "Stage", "One stage of a run: a name, a duration in drive cycles and its parameters.")
      .def(py::init<>())
      .def_readwrite("name", &Stage::name)
      .def_readwrite("cycles", &Stage::cycles, "duration [drive cycles], >= 1")
      .def_readwrite("params", &Stage::params, "fully resolved parameters (Parameters)")
      .def("__repr__", [](const Stage& s) { return py::str("Stage('{}', cycles={})").format(s.name, s.cycles); });
  py::bind_vector<std::vector<Stage>>(m, "StageList");

  py::class_<SystemSpec>(m, "System", "The container and the grains ([system] of a run file).")
      .def(py::init<>())
      .def_readwrite("N", &SystemSpec::N, "number of grains")
      .def_readwrite("depth", &SystemSpec::depth, "layer depth at rest H [sigma]; 0 = N (pi/6) / (0.58 Lx Ly)")
      .def_readwrite("Lx", &SystemSpec::Lx, "box length in x [sigma]")
      .def_readwrite("Ly", &SystemSpec::Ly, "box length in y [sigma]")
      .def_readwrite("seed", &SystemSpec::seed, "seed of the random initial state")
      .def_readwrite("walls_x", &SystemSpec::walls_x, "rigid sidewalls at x = 0, Lx instead of periodic")
      .def_readwrite("walls_y", &SystemSpec::walls_y, "rigid sidewalls at y = 0, Ly instead of periodic")
      .def_readwrite("lid", &SystemSpec::lid, "lid height above the plate's mid-position [sigma]; 0 = none")
      .def_readwrite("diameter", &SystemSpec::diameter, "grain diameter [sigma]")
      .def_readwrite("K", &SystemSpec::K, "4 I / (m sigma^2)")
      .def_readwrite("gravity", &SystemSpec::gravity, "[g]")
      .def_readwrite("initial_speed", &SystemSpec::initial_speed, "rms speed of the initial velocities [sqrt(g sigma)]")
      .def_readwrite("initial_state", &SystemSpec::initial_state, "checkpoint (or run directory) to start from");

  py::class_<OutputSpec>(m, "Output", "What is written where ([output] of a run file).")
      .def(py::init<>())
      .def_readwrite("strobe_phase", &OutputSpec::strobe_phase, "drive phase of strobed frames [cycles]")
      .def_readwrite("strobe_every", &OutputSpec::strobe_every, "cycles between strobed frames")
      .def_readwrite("gsd_every", &OutputSpec::gsd_every, "cycles between GSD snapshots; 0 = none")
      .def_readwrite("checkpoint_every", &OutputSpec::checkpoint_every, "cycles between checkpoints")
      .def_readwrite("progress_seconds", &OutputSpec::progress_seconds, "[s]")
      .def_readwrite("grid", &OutputSpec::grid, "column-density grid [sigma]")
      .def_readwrite("envelope_grid", &OutputSpec::envelope_grid, "envelope columns [sigma]; 0 = auto")
      .def_readwrite("envelope_dz", &OutputSpec::envelope_dz, "envelope vertical coarse-graining [sigma]")
      .def_readwrite("dz", &OutputSpec::dz, "hydrodynamic-field slabs [sigma]")
      .def_readwrite("field_phases", &OutputSpec::field_phases, "drive-phase bins of the hydrodynamic fields");

  py::class_<RunConfig>(m, "RunConfig",
                        "A run's description: system, stages, output (the plain struct a run file fills). "
                        "Readable and settable; str() is the resolved TOML; checked when a Simulation is made.")
      .def(py::init<>())
      .def_readwrite("system", &RunConfig::system)
      .def_readwrite("stages", &RunConfig::stages)
      .def_readwrite("output", &RunConfig::output)
      .def("to_toml", &io::to_toml, "The resolved configuration as a run file (what config.toml holds).")
      .def("to_json", &io::to_json, "The same as JSON (what config.json holds).")
      .def("check", [](const RunConfig& c) { return io::parse_run_file(io::to_toml(c), {}, "RunConfig"); },
           "The configuration as a run file would be read: raises ConfigError naming a bad key.")
      .def("__str__", &io::to_toml)
      .def("__repr__", [](const RunConfig& c) {
        std::int64_t total = 0;
        for (const auto& s : c.stages) total += s.cycles;
        return py::str("<RunConfig: N={}, {} x {}, {} stages, {} cycles>")
            .format(c.system.N, c.system.Lx, c.system.Ly, c.stages.size(), total);
      });

  const auto warn = [](const std::vector<std::string>& warnings) {
    for (const auto& w : warnings) PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 2);
  };
  m.def(
      "load_run_file",
      [warn](const std::string& path, const std::vector<std::string>& overrides) {
        std::vector<std::string> warnings;
        RunConfig c = io::load_run_file(path, overrides, &warnings);
        warn(warnings);
        return c;
      },
      "path"_a, "overrides"_a = std::vector<std::string>{},
      "Reads a run file (TOML; the format is src/io/run_file.hpp's). overrides are 'key=value' strings, as "
      "`--set` takes them ('system.N=4000', 'stage.2.plate.mu=0'). Raises ConfigError naming the key path, "
      "exactly as the command line does; legal but suspicious settings give a UserWarning.");
  m.def(
      "parse_run_file",
      [warn](const std::string& text, const std::vector<std::string>& overrides, const std::string& source) {
        std::vector<std::string> warnings;
        RunConfig c = io::parse_run_file(text, overrides, source, &warnings);
        warn(warnings);
        return c;
      },
      "text"_a, "overrides"_a = std::vector<std::string>{}, "source"_a = "run file",
      "load_run_file for the text of a run file (source names it in messages).");
  m.def(
      "demo_config",
      [warn](const std::vector<std::string>& overrides) {
        std::vector<std::string> warnings;
        RunConfig c = io::parse_run_file(io::to_toml(io::demo_config()), overrides, "built-in demo", &warnings);
        warn(warnings);
        return c;
      },
      "overrides"_a = std::vector<std::string>{},
      "The built-in demo of `oscillon run` (the paper's quasi-2D frictional layer: 8900 grains in 200 x 10, "
      "Gamma = 3, f* = 0.3, 60 cycles), with overrides as `--set` takes them.");

  // ---- state -------------------------------------------------------------------------------------
  py::class_<Snapshot>(m, "Snapshot",
                       "The state at one instant. Arrays are numpy views in grain-id order: position (N, 3) "
                       "[sigma; lab frame, x in [0, Lx), y in [0, Ly), z = 0 at the plate's mid-position], "
                       "velocity (N, 3) [sqrt(g sigma)], angular_velocity (N, 3) [sqrt(g/sigma)], id (N,).")
      .def(py::init([](const Array& position, std::optional<Array> velocity, std::optional<Array> angular_velocity,
                       double Lx, double Ly, double time, double phase, double plate_z, double diameter) {
             Snapshot s;
             s.r = vec3_from(position, "position");
             s.v = velocity ? vec3_from(*velocity, "velocity") : std::vector<Vec3>(s.r.size());
             s.w = angular_velocity ? vec3_from(*angular_velocity, "angular_velocity") : std::vector<Vec3>(s.r.size());
             if (s.v.size() != s.r.size() || s.w.size() != s.r.size())
               throw py::value_error("position, velocity and angular_velocity must have the same length");
             s.Lx = Lx;
             s.Ly = Ly;
             s.time = time;
             s.phase = phase;
             s.plate_z = plate_z;
             s.diameter = diameter;
             return s;
           }),
           "position"_a, "velocity"_a = py::none(), "angular_velocity"_a = py::none(), py::kw_only(), "Lx"_a, "Ly"_a,
           "time"_a = 0.0, "phase"_a = 0.0, "plate_z"_a = 0.0, "diameter"_a = 1.0,
           "A snapshot from numpy arrays (e.g. to measure positions read elsewhere); phase in radians.")
      .def_property_readonly("position", [](py::object self) { return vec3_view(self.cast<Snapshot&>().r, self); })
      .def_property_readonly("velocity", [](py::object self) { return vec3_view(self.cast<Snapshot&>().v, self); })
      .def_property_readonly("angular_velocity",
                             [](py::object self) { return vec3_view(self.cast<Snapshot&>().w, self); })
      .def_property_readonly("id",
                             [](const Snapshot& s) {
                               py::array_t<std::int64_t> a(static_cast<py::ssize_t>(s.r.size()));
                               for (py::ssize_t i = 0; i < a.size(); ++i) a.mutable_data()[i] = i;
                               return a;
                             })
      .def_property_readonly("N", [](const Snapshot& s) { return s.r.size(); })
      .def_readonly("time", &Snapshot::time, "[sqrt(sigma/g)]")
      .def_readonly("cycle", &Snapshot::cycle, "completed drive cycles since the start of the run")
      .def_readonly("phase", &Snapshot::phase, "drive phase [rad] in [0, 2 pi); 0 = plate at mid-point moving up")
      .def_property_readonly(
          "phase_cycles", [](const Snapshot& s) { return s.phase / (2.0 * 3.14159265358979323846); },
          "drive phase as a fraction of a cycle, in [0, 1)")
      .def_readonly("plate_z", &Snapshot::plate_z, "plate height A sin(phase) [sigma]")
      .def_readonly("plate_v", &Snapshot::plate_v, "plate velocity [sqrt(g sigma)]")
      .def_readonly("amplitude", &Snapshot::amplitude, "drive amplitude A [sigma]")
      .def_readonly("frequency", &Snapshot::frequency, "drive frequency f [sqrt(g/sigma)]")
      .def_readonly("Lx", &Snapshot::Lx, "[sigma]")
      .def_readonly("Ly", &Snapshot::Ly, "[sigma]")
      .def_readonly("diameter", &Snapshot::diameter, "[sigma]")
      .def("__repr__", [](const Snapshot& s) {
        return py::str("<Snapshot: {} grains, t = {}, cycle {}, phase {:.4f} rad, plate_z = {:.4g}>")
            .format(s.r.size(), s.time, s.cycle, s.phase, s.plate_z);
      });

  py::class_<sim::Counters>(m, "Counters", "Event and energy bookkeeping since the start of the run.")
      .def_readonly("pair", &sim::Counters::pair, "grain-grain collisions (a pair counted once)")
      .def_readonly("plate", &sim::Counters::plate, "grain-plate collisions")
      .def_readonly("lid", &sim::Counters::lid, "grain-lid collisions")
      .def_readonly("sidewall", &sim::Counters::sidewall, "grain-sidewall collisions")
      .def_readonly("crossings", &sim::Counters::crossings, "cell crossings (virtual events)")
      .def_readonly("stale", &sim::Counters::stale, "discarded events")
      .def_readonly("injected", &sim::Counters::injected, "work done on the grains by plate, lid, walls [m g sigma]")
      .def_readonly("dissipated", &sim::Counters::dissipated, "kinetic energy lost in collisions [m g sigma]")
      .def_property_readonly("collisions", &sim::Counters::collisions, "all collisions")
      .def("__repr__", [](const sim::Counters& c) {
        return py::str("Counters(pair={}, plate={}, lid={}, sidewall={}, injected={:.6g}, dissipated={:.6g})")
            .format(c.pair, c.plate, c.lid, c.sidewall, c.injected, c.dissipated);
      });

  py::class_<sim::Energies>(m, "Energies", "Energies of the grains at one instant [m g sigma].")
      .def_readonly("translational", &sim::Energies::translational, "sum m |v|^2 / 2")
      .def_readonly("rotational", &sim::Energies::rotational, "sum I |w|^2 / 2")
      .def_readonly("potential", &sim::Energies::potential, "sum m g z")
      .def_property_readonly("total", &sim::Energies::total)
      .def("__repr__", [](const sim::Energies& e) {
        return py::str("Energies(translational={:.6g}, rotational={:.6g}, potential={:.6g})")
            .format(e.translational, e.rotational, e.potential);
      });

  // ---- the simulation ----------------------------------------------------------------------------
  py::class_<PySimulation>(m, "Simulation", kSimulationDoc)
      .def(py::init([](const RunConfig& config, std::optional<std::string> directory, bool force, bool quiet) {
             return std::make_unique<PySimulation>(config, directory.value_or(""), force, quiet);
           }),
           "config"_a, "directory"_a = py::none(), "force"_a = false, "quiet"_a = true)
      .def_static(
          "resume",
          [](const std::string& directory, bool quiet) {
            return std::make_unique<PySimulation>(Simulation::resume(directory, quiet));
          },
          "directory"_a, "quiet"_a = true,
          "Continues a run directory (written by `oscillon run` or from Python) from its last checkpoint, bit for "
          "bit as `oscillon resume` does, with its checks: the checkpoint belongs to the directory's "
          "configuration and is a valid state of it (no overlap, inside the box), and no other process holds "
          "the directory. Callbacks are not saved: add them again.")
      .def(
          "run", [](PySimulation& s, std::optional<std::int64_t> cycles) { s.run_cycles(cycles); },
          "cycles"_a = py::none(),
          "Runs `cycles` more drive cycles (None: to the end of the run; never past it), completing a cycle in "
          "progress first. Stage parameters take effect at each stage's first cycle boundary. With a directory, "
          "ends with a checkpoint and status.json ('stopped', or 'finished' at the end).")
      .def(
          "run_stage", [](PySimulation& s) { s.run_cycles(s.run.cycles_left_in_stage()); },
          "Runs to the end of the current stage.")
      .def(
          "advance_to_phase",
          [](PySimulation& s, double phase) {
            {
              py::gil_scoped_release nogil;
              s.run.advance_to_phase(phase);
            }
            s.raise_pending();
          },
          "phase"_a,
          "Advances within the current cycle (beginning the next one at a boundary) to drive phase `phase`, a "
          "fraction of a cycle in [0, 1) (0 = plate at mid-point moving up; 0.25 = plate at its top), firing the "
          "callbacks due on the way. The next run() completes the cycle. Raises ValueError for a phase behind "
          "the cycle's.")
      .def(
          "change",
          [](PySimulation& s, const std::vector<std::string>& changes) { s.run.change(changes); }, "changes"_a,
          "Changes parameters from the next cycle boundary to the end of the stage then running, by the rules of "
          "stages: changes are 'key=value' strings of the keys of [grains], [plate], [sidewalls] and [drive] "
          "('drive.Gamma=2.5', 'plate.mu=0'), checked like a run file's (ConfigError names the key), the drive "
          "phase continuous. The stage is split there: its rest becomes a stage '<name>@<cycle>' of config.toml, "
          "so the run directory stays resumable. Called from a callback, the change is applied at the next "
          "boundary. Later stages of the plan keep their own parameters.")
      .def(
          "set_drive",
          [](PySimulation& s, const py::kwargs& kw) {
            std::vector<std::string> changes;
            for (const auto& [k, v] : kw) changes.push_back(change_text("drive." + py::str(k).cast<std::string>(), v));
            s.run.change(changes);
          },
          "change() of drive keys: set_drive(Gamma=2.5), set_drive(A=0.2, f=0.4).")
      .def(
          "set_material",
          [](PySimulation& s, const std::string& contact, const py::kwargs& kw) {
            std::vector<std::string> changes;
            for (const auto& [k, v] : kw) changes.push_back(change_text(contact + "." + py::str(k).cast<std::string>(), v));
            s.run.change(changes);
          },
          "contact"_a,
          "change() of a material: set_material('grains', mu=0.0); contact is 'grains', 'plate' or 'sidewalls'.")
      .def(
          "add_callback",
          [](PySimulation& s, py::function fn, double phase, std::int64_t every, std::int32_t count) {
            if (!(phase >= 0 && phase < 1)) throw py::value_error("phase must be in [0, 1) (a fraction of a cycle)");
            if (every < 1 || count < 1) throw py::value_error("every and count must be >= 1");
            s.run.add_observer(std::make_unique<Callback>(s, std::move(fn), sim::Trigger{every, phase, count}));
          },
          "fn"_a, "phase"_a = 0.0, "every"_a = 1, "count"_a = 1,
          "Calls fn(snapshot) at drive phase `phase` + k / count (k = 0 .. count-1; fractions of a cycle, 0 = "
          "plate at mid-point moving up) of every cycle whose number of completed cycles is a multiple of "
          "`every` (from the next cycle begun). fn runs with the GIL, the engine paused; it may read the "
          "simulation and call change(). An exception in fn (KeyboardInterrupt included) ends the callbacks of "
          "that cycle, stops the run at its boundary (a checkpoint is written) and is raised by run().")
      .def("snapshot", [](const PySimulation& s) { return s.readable().snapshot(); },
           "The state now (a copy): numpy arrays with time, cycle, phase and plate height.")
      .def("energies", [](const PySimulation& s) { return s.readable().engine().energies(); },
           "Translational, rotational and potential energy now [m g sigma].")
      .def_property_readonly("counters", [](const PySimulation& s) { return s.readable().engine().counters(); },
                             "Collisions and energy books since the start of the run (Counters).")
      .def_property_readonly("time", [](const PySimulation& s) { return s.run.engine().time(); },
                             "[sqrt(sigma/g)]")
      .def_property_readonly("phase", [](const PySimulation& s) { return s.run.cycle_phase(); },
                             "how far the cycle in progress got, as a fraction of a cycle (0 at a boundary)")
      .def_property_readonly("in_cycle", [](const PySimulation& s) { return s.run.in_cycle(); },
                             "True after advance_to_phase until the cycle is completed")
      .def_property_readonly("cycle", [](const PySimulation& s) { return s.run.position().cycle; },
                             "completed cycles since the start of the run")
      .def_property_readonly("stage", [](const PySimulation& s) { return s.run.current_stage(); },
                             "the stage the run stands in (Stage)")
      .def_property_readonly("stage_index", [](const PySimulation& s) { return s.run.position().stage; })
      .def_property_readonly("stage_cycle", [](const PySimulation& s) { return s.run.position().stage_cycle; },
                             "cycles completed in the current stage")
      .def_property_readonly("total_cycles", [](const PySimulation& s) { return s.run.total_cycles(); })
      .def_property_readonly("finished", [](const PySimulation& s) { return s.run.finished(); })
      .def_property_readonly("config", [](const PySimulation& s) { return s.run.config(); },
                             "the run's configuration as it stands (with the changes made; a copy)")
      .def_property_readonly(
          "directory",
          [](const PySimulation& s) -> std::optional<std::string> {
            if (s.run.directory().empty()) return std::nullopt;
            return s.run.directory();
          },
          "the run directory, or None");

  // ---- measurements ------------------------------------------------------------------------------
  m.def(
      "column_density",
      [](const Snapshot& s, double spacing, std::optional<double> spacing_y) {
        return field_array(analysis::column_density(s, grid_of(s, spacing, spacing_y)));
      },
      "snapshot"_a, "spacing"_a = 1.0, "spacing_y"_a = py::none(),
      "Grains per column (the grey scale of the paper's Figs. 2-4): grain centres counted in cells of about "
      "spacing x spacing_y [sigma] tiling the box, all heights. Returns (ny, nx), row = y; cell size Lx/nx x "
      "Ly/ny.");
  m.def(
      "envelope_height",
      [](const Snapshot& s, double spacing, std::optional<double> spacing_y, double dz, double threshold) {
        return field_array(analysis::envelope_height(s, grid_of(s, spacing, spacing_y), dz, threshold));
      },
      "snapshot"_a, "spacing"_a = 1.0, "spacing_y"_a = py::none(), "dz"_a = analysis::kEnvelopeDz,
      "threshold"_a = analysis::kEnvelopeThreshold,
      "The layer's envelope: the height above the plate [sigma] where the coarse-grained volume fraction drops "
      "to `threshold` (paper Sec. IV A), per column of about spacing x spacing_y [sigma], bins dz [sigma]. "
      "Returns (ny, nx). Quasi-2D layers: spacing=1, spacing_y=Ly.");
  py::class_<analysis::FourierMode>(m, "FourierMode",
                                    "One Fourier mode of a field: h = h0 + amplitude cos(k.x + phase).")
      .def_readonly("mx", &analysis::FourierMode::mx)
      .def_readonly("my", &analysis::FourierMode::my)
      .def_readonly("kx", &analysis::FourierMode::kx, "[1/sigma]")
      .def_readonly("ky", &analysis::FourierMode::ky, "[1/sigma]")
      .def_readonly("k", &analysis::FourierMode::k, "|k| [1/sigma]")
      .def_readonly("wavelength", &analysis::FourierMode::wavelength, "2 pi / |k| [sigma]")
      .def_readonly("amplitude", &analysis::FourierMode::amplitude, "[field units]")
      .def_readonly("phase", &analysis::FourierMode::phase, "[rad]")
      .def("__repr__", [](const analysis::FourierMode& f) {
        return py::str("FourierMode(mx={}, my={}, wavelength={:.4g}, amplitude={:.4g})")
            .format(f.mx, f.my, f.wavelength, f.amplitude);
      });
  m.def(
      "dominant_mode",
      [](const Array& field, double Lx, double Ly) { return analysis::dominant_mode(field_from(field, Lx, Ly)); },
      "field"_a, "Lx"_a, "Ly"_a,
      "The most intense Fourier mode (k != 0) of a field (ny, nx) or profile (nx) over a box Lx x Ly [sigma]: "
      "the pattern amplitude of the paper's Fig. 1 when the field is the envelope height.");
  m.def(
      "power_spectrum",
      [](const Array& field, double Lx, double Ly) {
        const auto p = analysis::power_spectrum(field_from(field, Lx, Ly));
        py::array_t<double> a({p.grid.ny, p.grid.nx});
        std::copy(p.power.begin(), p.power.end(), a.mutable_data());
        std::vector<double> kx(p.grid.nx), ky(p.grid.ny);
        for (int i = 0; i < p.grid.nx; ++i) kx[i] = p.kx(i);
        for (int i = 0; i < p.grid.ny; ++i) ky[i] = p.ky(i);
        return py::make_tuple(a, array_of(kx), array_of(ky));
      },
      "field"_a, "Lx"_a, "Ly"_a,
      "Power spectrum P(k) = |F(k)|^2 / N^2 (sums to the variance over k != 0), in FFT order: returns "
      "(power (ny, nx), kx (nx,), ky (ny,)) with k in [1/sigma].");
  m.def(
      "radial_spectrum",
      [](const Array& field, double Lx, double Ly) {
        const auto r = analysis::azimuthal_average(analysis::power_spectrum(field_from(field, Lx, Ly)));
        std::vector<double> k(r.S.size());
        for (std::size_t b = 0; b < k.size(); ++b) k[b] = r.k(static_cast<int>(b));
        return py::make_tuple(array_of(k), array_of(r.S), array_of(r.count));
      },
      "field"_a, "Lx"_a, "Ly"_a,
      "Azimuthal average S(k) of the power spectrum: returns (k [1/sigma], S, modes per bin).");
  py::class_<analysis::PatternInfo>(m, "PatternInfo", "Pattern type and wavelength of a field (analysis/pattern.hpp).")
      .def_readonly("label", &analysis::PatternInfo::label,
                    "'flat', 'stripes', 'squares', 'hexagons', 'disordered' or 'cellular'")
      .def_readonly("k_star", &analysis::PatternInfo::k_star, "dominant wavenumber [1/sigma]")
      .def_readonly("wavelength", &analysis::PatternInfo::wavelength, "2 pi / k* [sigma]")
      .def_readonly("psi2", &analysis::PatternInfo::psi2)
      .def_readonly("psi4", &analysis::PatternInfo::psi4)
      .def_readonly("psi6", &analysis::PatternInfo::psi6)
      .def_readonly("n_peaks", &analysis::PatternInfo::n_peaks)
      .def_readonly("contrast", &analysis::PatternInfo::contrast)
      .def_readonly("mean", &analysis::PatternInfo::mean)
      .def_readonly("rms", &analysis::PatternInfo::rms)
      .def_readonly("confidence", &analysis::PatternInfo::confidence, "0.5 (at the threshold) to 1")
      .def_readonly("reason", &analysis::PatternInfo::reason, "the rule that decided, with its numbers")
      .def_readonly("snr", &analysis::PatternInfo::snr, "pattern rms over the cell-averaged shot noise")
      .def_readonly("coherence", &analysis::PatternInfo::coherence, "orientation field (1: stripes)")
      .def("__repr__", [](const analysis::PatternInfo& p) {
        return py::str("PatternInfo('{}', wavelength={:.4g}, psi2={:.3f}, psi4={:.3f}, psi6={:.3f})")
            .format(p.label, p.wavelength, p.psi2, p.psi4, p.psi6);
      });
  m.def(
      "classify_pattern",
      [](const Array& field, double Lx, double Ly) { return analysis::classify_pattern(field_from(field, Lx, Ly)); },
      "field"_a, "Lx"_a, "Ly"_a,
      "Pattern type and wavelength from the power spectrum of a height or column-density field (paper Secs. "
      "IV B-C; the rule is analysis/pattern.hpp's).");
  m.def(
      "pattern_label",
      [](const Array& column_density, double Lx, double Ly, const std::string& walls) {
        return analysis::classify_column_density(field_from(column_density, Lx, Ly), analysis::walls_from_string(walls));
      },
      "column_density"_a, "Lx"_a, "Ly"_a, "walls"_a = "none",
      "The pattern of a column density as results.h5's /strobe/pattern labels it (analysis/pattern.hpp: flat "
      "against the shot noise, local order of peaks and holes, orientation field, cells; walls as system.walls). "
      "Returns a PatternInfo; .label is the name, .confidence and .reason the evidence.");
  py::class_<analysis::HydroProfiles>(m, "HydroProfiles",
                                      "Volume fraction nu(z) and granular temperature T_g(z) binned in height above "
                                      "the plate's lowest point and drive phase (paper Fig. 5), accumulated over "
                                      "snapshots. ft = (phase / 2 pi + 1/4) mod 1 (the paper's: 0 = plate lowest).")
      .def(py::init<double, int, double>(), "dz"_a = 0.5, "n_phase"_a = 20, "z_max"_a = 200.0,
           "dz: slab thickness [sigma]; n_phase: phase bins per cycle; z_max: highest height binned [sigma].")
      .def("add", &analysis::HydroProfiles::add, "snapshot"_a)
      .def_property_readonly("nu", [](const analysis::HydroProfiles& h) { return table_of(h.nu()); },
                             "volume fraction, (n_phase, n_z)")
      .def_property_readonly("T", [](const analysis::HydroProfiles& h) { return table_of(h.T()); },
                             "granular temperature <|v - u|^2> / 3 [g sigma], (n_phase, n_z)")
      .def_property_readonly("counts", [](const analysis::HydroProfiles& h) { return table_of(h.counts()); },
                             "samples per bin, (n_phase, n_z)")
      .def_property_readonly("ft",
                             [](const analysis::HydroProfiles& h) {
                               std::vector<double> v(h.n_phase());
                               for (int p = 0; p < h.n_phase(); ++p) v[p] = h.ft_centre(p);
                               return array_of(v);
                             },
                             "phase-bin centres (the paper's ft)")
      .def_property_readonly("z",
                             [](const analysis::HydroProfiles& h) {
                               std::vector<double> v(h.n_z());
                               for (int k = 0; k < h.n_z(); ++k) v[k] = h.z_centre(k);
                               return array_of(v);
                             },
                             "height-bin centres above the plate's lowest point [sigma]");
  m.def(
      "hydro_profiles",
      [](const std::vector<Snapshot>& snapshots, double dz, int n_phase) {
        analysis::HydroProfiles h(dz, n_phase);
        for (const auto& s : snapshots) h.add(s);
        return h;
      },
      "snapshots"_a, "dz"_a = 0.5, "n_phase"_a = 20, "HydroProfiles of a list of snapshots.");
  py::class_<analysis::KineticEnergies>(m, "KineticEnergies", "Energies of a snapshot [m g sigma].")
      .def_readonly("n", &analysis::KineticEnergies::n)
      .def_readonly("translational", &analysis::KineticEnergies::translational)
      .def_readonly("rotational", &analysis::KineticEnergies::rotational)
      .def_readonly("potential", &analysis::KineticEnergies::potential)
      .def_readonly("ratio", &analysis::KineticEnergies::ratio, "rotational / translational");
  m.def("kinetic_energies", &analysis::kinetic_energies, "snapshot"_a,
        "Translational, rotational (I = K m d^2 / 4) and potential energy of a snapshot (paper Secs. IV C, V).");
  m.def("drive_ft", &analysis::drive_ft, "phase"_a,
        "The paper's Fig. 5 time ft = (phase / 2 pi + 1/4) mod 1 of a drive phase [rad] (ft = 0: plate lowest).");
}
