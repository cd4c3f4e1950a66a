// oscillon: event-driven simulation of vibrated granular layers (Moon, Swift & Swinney 2004).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <malloc.h>

#include "app/commands.hpp"
#include "io/dir_lock.hpp"
#include "io/run_file.hpp"
#include "sim/engine.hpp"

int main(int argc, char** argv) {
  using namespace osc::app;
#if defined(__GLIBC__)
  // Blocks of 1 MiB or more are always mapped on their own and returned to the system when
  // freed. (glibc's default raises this threshold after the first such free, up to 32 MiB, so
  // the snapshot read from a large checkpoint would stay in the heap, unused, for the whole run:
  // 60 bytes per grain of a 181,390-grain layer's peak RSS.)
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
  CLI::App cli{"oscillon: event-driven molecular dynamics of vertically vibrated granular layers\n"
               "(frictional inelastic hard spheres, Walton's collision model; Moon, Swift & Swinney,\n"
               "Phys. Rev. E 69, 031301, 2004)"};
#ifdef OSC_HAVE_MPI
  const std::string mpi = ", MPI";
#else
  const std::string mpi = ", no MPI";
#endif
  cli.set_version_flag("--version", std::string("oscillon ") + OSC_VERSION + " (" + OSC_GIT_COMMIT + mpi + ")");
  cli.require_subcommand(0, 1);

  RunOptions run;
  auto* run_cmd = cli.add_subcommand("run", "run a simulation described by a run file (none: the built-in demo)");
  run_cmd->add_option("run_file", run.run_file, "TOML run file; omitted: the paper's quasi-2D frictional layer");
  run_cmd->add_option("--set", run.overrides, "override a key, e.g. --set system.N=4000 (repeatable)");
  run_cmd->add_option("-o,--output", run.out_dir, "run directory (default runs/<run file name> or runs/demo)");
  run_cmd->add_flag("-q,--quiet", run.quiet, "no progress or log on the terminal");
  run_cmd->add_flag("--force", run.force, "start over in a directory that already holds a run");
  run_cmd->footer(kExitStatusHelp);

  std::string resume_dir;
  bool resume_quiet = false;
  auto* resume_cmd = cli.add_subcommand("resume", "continue a stopped run from its last checkpoint");
  resume_cmd->add_option("dir", resume_dir, "run directory")->required();
  resume_cmd->add_flag("-q,--quiet", resume_quiet, "no progress or log on the terminal");
  resume_cmd->footer(kExitStatusHelp);

  std::string check_file;
  std::vector<std::string> check_overrides;
  bool check_full = false;
  auto* check_cmd = cli.add_subcommand("check", "validate a run file and summarise the run: system, drive, materials, "
                                                "stages and the estimated cost");
  check_cmd->add_option("run_file", check_file, "TOML run file; omitted: the built-in demo");
  check_cmd->add_option("--set", check_overrides, "override a key (repeatable), as for run");
  check_cmd->add_flag("--full", check_full, "print the complete resolved run file (TOML) instead of the summary");

  BenchOptions bench;
  auto* bench_cmd = cli.add_subcommand("bench", "measure collisions per second on the standard cases");
  bench_cmd->add_option("cases", bench.cases,
                        "cases to run (default all but layer-paper): elastic-10k elastic-100k layer-quasi2d "
                        "layer-3d layer-paper");
  bench_cmd->add_flag("--json", bench.json, "print JSON, one object per case");
  bench_cmd->add_option("--seconds", bench.seconds, "measuring time per case")->check(CLI::PositiveNumber);
  bench_cmd->add_flag("--quick", bench.quick, "small cases (for tests)");
  bench_cmd->add_option("--cache-dir", bench.cache_dir,
                        "where layer-paper's prepared state is kept (default: the binary's folder, build/)");

  AnalyzeOptions analyze;
  auto* analyze_cmd = cli.add_subcommand("analyze", "recompute the measurements from a run's trajectory.gsd "
                                                    "(analysis.h5, analysis.csv, per-stage table)");
  analyze_cmd->add_option("dir", analyze.dir, "run directory")->required();
  analyze_cmd->add_option("--every", analyze.every, "analyse every N-th trajectory frame (default 1)")
      ->check(CLI::PositiveNumber);

  MovieOptions movie;
  auto* movie_cmd = cli.add_subcommand(
      "movie", "make movies of a run: DIR/movie.mp4, the strobed column density from above with time stamps and a "
               "colour bar, and for a quasi-2D box (Ly <= 20) DIR/movie_side.mp4, the grains from the side (x-z) "
               "from trajectory.gsd (matplotlib and ffmpeg)");
  movie_cmd->add_option("dir", movie.dir, "run directory")->required();
  movie_cmd->add_option("--fps", movie.fps, "frames per second (default 10; a frame is 2 drive cycles)")
      ->check(CLI::PositiveNumber);
  movie_cmd->add_option("-o,--output", movie.out_dir, "where the MP4 files go (default DIR)");
  movie_cmd->add_flag("--no-side", movie.no_side, "no side view, even for a quasi-2D box");

  ClassifyOptions classify;
  auto* classify_cmd = cli.add_subcommand("classify", "the pattern label of every column-density frame of an HDF5 "
                                                      "dataset (CSV: label, confidence and the numbers behind it)");
  classify_cmd->add_option("file", classify.file, "HDF5 file")->required();
  classify_cmd->add_option("--dataset", classify.dataset, "dataset of frames (frames, ny, nx), grains per cell");
  classify_cmd->add_option("--Lx", classify.Lx, "box side along x [sigma]")->required();
  classify_cmd->add_option("--Ly", classify.Ly, "box side along y [sigma]")->required();
  classify_cmd->add_option("--walls", classify.walls, "sidewalls: none, x, y, xy (as system.walls)");
  classify_cmd->add_option("--csv", classify.csv, "write the table here instead of stdout");

  SweepOptions sweep;
  auto* sweep_cmd = cli.add_subcommand(
      "sweep", "run a parameter sweep: a base run and axes, one run directory per point, a summary table and "
               "phase diagram (under mpirun: the points shared out across the ranks)");
  sweep_cmd->add_option("sweep_file", sweep.sweep_file, "TOML sweep file ([base.*] run and [axes])")->required();
  sweep_cmd->add_option("-o,--output", sweep.out_dir, "sweep directory (default runs/<sweep file name>)");
  sweep_cmd->add_option("-j,--jobs", sweep.jobs, "points run at once (default: the number of cores; under MPI one per rank)")
      ->check(CLI::PositiveNumber);
  sweep_cmd->add_option("--point", sweep.point, "run only point I (0-based; one task of a Slurm job array)")
      ->check(CLI::NonNegativeNumber);
  sweep_cmd->add_flag("--summary-only", sweep.summary_only, "write summary.csv, summary.h5 and the pictures from the points as they are");
  sweep_cmd->add_flag("--slurm", sweep.slurm, "write DIR/sweep.slurm, a Slurm job array with one task per point, and stop");
  sweep_cmd->add_flag("--list", sweep.list, "print the points and their states; run nothing");
  sweep_cmd->add_flag("--no-plots", sweep.no_plots, "do not make phase-diagram.png and wavelength.png");
  sweep_cmd->add_flag("-q,--quiet", sweep.quiet, "no progress lines on the terminal (they still go to DIR/sweep.log)");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {  // every usage error is bad input
    fmt::print(stderr, "oscillon: error: {} (see oscillon {}--help)\n", e.what(),
               cli.get_subcommands().empty() ? "" : cli.get_subcommands().front()->get_name() + " ");
    return kExitBadInput;
  }
  try {
    if (*resume_cmd) return resume_command(resume_dir, resume_quiet);
    if (*check_cmd) return check_command(check_file, check_overrides, check_full);
    if (*bench_cmd) return bench_command(bench);
    if (*analyze_cmd) return analyze_command(analyze);
    if (*sweep_cmd) return sweep_command(sweep);
    if (*movie_cmd) return movie_command(movie);
    if (*classify_cmd) return classify_command(classify);
    if (*run_cmd) return run_command(run);  // without a file: the built-in demo
    fmt::print("{}", cli.help());
    return kExitOk;
  } catch (const osc::io::DirBusy& e) {  // another process runs in the directory
    fmt::print(stderr, "oscillon: error: {}\n", e.what());
    return kExitBadInput;
  } catch (const osc::io::ConfigError& e) {
    fmt::print(stderr, "oscillon: error: {}\n", e.what());
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "oscillon: error: {}\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    fmt::print(stderr, "oscillon: error: {}\n", e.what());
    return kExitError;
  }
}
