// uicfit study: the samples of a study file on a thread pool, or spread over MPI ranks when the
// command runs under mpirun (one worker per rank, indices handed out one at a time by an atomic
// counter on rank 0, so ranks that draw slow samples simply take fewer).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "cli/common.hpp"
#include "wagon/parameters.hpp"
#include "common/error.hpp"
#include "contact/table.hpp"
#include "report/fit_report.hpp"
#include "report/study_report.hpp"
#include "study/study.hpp"

#ifdef UICFIT_HAVE_MPI
#include <mpi.h>
#endif

namespace uicfit::cli {
namespace fs = std::filesystem;

namespace {

struct StudyOptions {
  std::string file, out, cache;
  int threads = 0;
  bool resume = false;
};

// Under mpirun or srun the launcher sets these; a plain start is one process, no MPI at all.
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

class Progress {
 public:
  Progress(std::string name, int total) : name_(std::move(name)), total_(total), t0_(std::chrono::steady_clock::now()) {}
  void operator()(int done, int failed, int computed) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double left = computed > 0 ? el / computed * (total_ - done) : 0.0;
    char b[200];
    std::snprintf(b, sizeof b, "study %s: %d/%d samples done, %d failed, %.0f s elapsed, about %.0f s left", name_.c_str(), done,
                  total_, failed, el, left);
    std::cerr << b << "\n";
  }

 private:
  std::string name_;
  int total_;
  std::chrono::steady_clock::time_point t0_;
};

fs::path out_dir(const StudyOptions& o, const study::Study& s) {
  return o.out.empty() ? fs::path("reports") / ("study-" + s.name) : fs::path(o.out);
}

int finish(const study::Study& s, const fs::path& out, int computed) {
  const auto page = report::write_study_results(s, out);
  if (out.has_parent_path() && fs::exists(out.parent_path() / "index.html")) report::write_index(out.parent_path());
  const auto& j = page.summary;
  std::cerr << "study " << s.name << ": " << j["finished"].get<size_t>() << " of " << s.samples << " samples finished ("
            << computed << " computed now), " << j["failed"].get<int>() << " failed\n";
  std::cout << (out / "results.csv").string() << "\n" << (out / "summary.json").string() << "\n" << page.page.string() << "\n";
  return j["finished"].get<size_t>() == static_cast<size_t>(s.samples) ? kExitOk : kExitFailed;
}

int run_local(const StudyOptions& o) {
  const study::Study s = study::read_study(o.file);
  warn_if_inconsistent(wagon::Parameters::from(s.base_file), s.base.string());
  const fs::path out = out_dir(o, s);
  fs::create_directories(out / "samples");
  const fs::path cache = o.cache.empty() ? contact::contact_cache_dir() : fs::path(o.cache);
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  study::prepare_cache(s, cache);
  Progress progress(s.name, s.samples);
  int computed_so_far = 0;
  const int computed = study::run_threads(s, out, threads, o.resume, cache, [&](int done, int failed, int) {
    progress(done, failed, ++computed_so_far);
  });
  return finish(s, out, computed);
}

#ifdef UICFIT_HAVE_MPI
int run_mpi(const StudyOptions& o) {
  MPI_Init(nullptr, nullptr);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int rc = kExitOk;
  try {
    const study::Study s = study::read_study(o.file);
    const fs::path out = out_dir(o, s);
    if (rank == 0) fs::create_directories(out / "samples");
    const fs::path cache = o.cache.empty() ? contact::contact_cache_dir() : fs::path(o.cache);
    // Rank 0 builds the contact table into the cache first, so that the ranks do not all build it.
    if (rank == 0) study::prepare_cache(s, cache);
    MPI_Barrier(MPI_COMM_WORLD);
    int* counter = nullptr;
    MPI_Win win;
    MPI_Win_allocate(rank == 0 ? static_cast<MPI_Aint>(sizeof(int)) : 0, sizeof(int), MPI_INFO_NULL, MPI_COMM_WORLD, &counter, &win);
    if (rank == 0) {
      MPI_Win_lock(MPI_LOCK_EXCLUSIVE, 0, 0, win);
      *counter = 0;
      MPI_Win_unlock(0, win);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    auto next = [&]() -> int {
      const int one = 1;
      int got = 0;
      MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, win);
      MPI_Fetch_and_op(&one, &got, MPI_INT, 0, 0, MPI_SUM, win);
      MPI_Win_unlock(0, win);
      return got < s.samples ? got : -1;
    };
    Progress progress(s.name + " (rank " + std::to_string(rank) + " of " + std::to_string(size) + ")", s.samples);
    int mine = 0, failed = 0;
    const int computed = study::run_claimed(s, out, o.resume, cache, next, [&](const study::SampleResult& r) {
      failed += r.ok ? 0 : 1;
      ++mine;
      if (rank == 0) {
        int on_disk = 0;
        for (const auto& e : fs::directory_iterator(out / "samples")) on_disk += e.path().extension() == ".json" ? 1 : 0;
        progress(on_disk, failed, mine);
      }
    });
    int total_computed = 0;
    MPI_Reduce(&computed, &total_computed, 1, MPI_INT, MPI_SUM, 0, MPI_COMM_WORLD);
    MPI_Win_free(&win);
    if (rank == 0) rc = finish(s, out, total_computed);
  } catch (const Error& e) {
    std::cerr << "uicfit: error (rank " << rank << "): " << e.what() << "\n";
    MPI_Abort(MPI_COMM_WORLD, kExitFailed);
  }
  MPI_Finalize();
  return rc;
}
#endif

}  // namespace

void add_study(CLI::App& app, Action& run) {
  auto o = std::make_shared<StudyOptions>();
  auto* st = app.add_subcommand(
      "study",
      "Run a study file: a base parameter set, inputs that vary (a fit's covariance into its slot, or uniform /\n"
      "normal / grid values of declared parameters), outputs per sample (critical speed [km/h] by ramp and/or\n"
      "steps, the nominal-speed sum Y RMS [kN] against its limit and max Y/Q [-], limit-cycle amplitude [mm]\n"
      "and frequency [Hz] at given speeds). Each finished sample is written at once to OUT/samples/; OUT gets\n"
      "results.csv, summary.json (mean, sd, 5/50/95 % quantiles, rank correlations, probability of hunting\n"
      "below the service speed) and index.html. On one machine the samples run on a thread pool; under\n"
      "'mpirun -np N uicfit study ...' (or srun) they are spread over the ranks, one worker each. The results\n"
      "depend on the seed and the sample index only, not on threads or ranks.");
  st->add_option("study", o->file, "study file (TOML)")->required()->check(CLI::ExistingFile);
  st->add_option("--out", o->out, "output folder [default: reports/study-<name>]");
  st->add_option("--threads", o->threads, "worker threads on this machine [default: all cores; 1 per rank under MPI]");
  st->add_flag("--resume", o->resume, "skip samples already finished in OUT (after a crash, a kill or a job's time limit)");
  st->add_option("--cache", o->cache, "contact-table cache folder [default: $UICFIT_CACHE_DIR or ~/.cache/uicfit]");
  st->callback([o, &run] {
    run = [o] {
#ifdef UICFIT_HAVE_MPI
      if (launched_by_mpi()) return run_mpi(*o);
#endif
      return run_local(*o);
    };
  });
}

}  // namespace uicfit::cli
