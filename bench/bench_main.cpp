// Speed targets of the issues, measured (never asserted in tests). scripts/bench prints the
// table with targets and ratios.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "design/design.hpp"
#include "common/allocator.hpp"
#include "fit/batch.hpp"
#include "fit/fit.hpp"
#include "fit/model_eval.hpp"
#include "fit/result_json.hpp"
#include "report/compare.hpp"
#include "friction/rig.hpp"
#include "io/measurement.hpp"
#include "registry/registry.hpp"
#include "wagon/freight_wagon.hpp"
#include "wagon/curving.hpp"
#include "wagon/running.hpp"

namespace {
using namespace uicfit;
const std::filesystem::path kData = std::filesystem::path(UICFIT_SOURCE_DIR) / "measurements";

RigDecaySetup<double> rig_case() { return pulled_out_setup(3391.0, LinkParams<double>{2.08e5, 1.55e6, 2050.0, 850.0}, 0.05); }

void BM_RigExact2000(benchmark::State& st) {
  const auto times = uniform_times(10.0 - 0.005, 200.0);  // 2000 samples
  for (auto _ : st) benchmark::DoNotOptimize(simulate_decay_exact(rig_case(), times));
}
BENCHMARK(BM_RigExact2000)->Unit(benchmark::kMicrosecond);

void BM_RigCvode2000(benchmark::State& st) {
  const auto times = uniform_times(10.0 - 0.005, 200.0);
  solve::CvodeOptions o;
  o.rtol = 1e-8, o.atol = 1e-11;
  for (auto _ : st) benchmark::DoNotOptimize(simulate_decay_cvode(rig_case(), times, o));
}
BENCHMARK(BM_RigCvode2000)->Unit(benchmark::kMicrosecond);

// A 2000-sample decay recording: the bundled longitudinal test has exactly 2000 samples.
void BM_FitDecay2000(benchmark::State& st) {
  const Measurement m = read_measurement(kData / "long-empty-decay-01.csv");
  for (auto _ : st) benchmark::DoNotOptimize(fit::fit_tests({m}, {}));
}
BENCHMARK(BM_FitDecay2000)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same fit with the element choice (issue #30, fit --compare-elements: coulomb, sliders:2 and
// two-level refitted; target: at most 10 times BM_FitDecay2000).
void BM_FitDecay2000CompareElements(benchmark::State& st) {
  const Measurement m = read_measurement(kData / "long-empty-decay-01.csv");
  fit::FitOptions o;
  o.compare_elements = true;
  for (auto _ : st) benchmark::DoNotOptimize(fit::fit_tests({m}, o));
}
BENCHMARK(BM_FitDecay2000CompareElements)->Unit(benchmark::kMillisecond)->UseRealTime();

// fit --element auto: the chosen element's fit as the result (its Jacobian and diagnostics too;
// issue #30's target: at most 10 times BM_FitDecay2000).
void BM_FitDecay2000ElementAuto(benchmark::State& st) {
  const Measurement m = read_measurement(kData / "long-empty-decay-01.csv");
  fit::FitOptions o;
  o.element = "auto";
  for (auto _ : st) benchmark::DoNotOptimize(fit::fit_tests({m}, o));
}
BENCHMARK(BM_FitDecay2000ElementAuto)->Unit(benchmark::kMillisecond)->UseRealTime();

// A 60 s record at 1 kHz (a long tail after the decay, as rigs write them), written once to a
// scratch folder: the fit of issue 20's first row (decimated to block means of 3).
Measurement long_record() {
  const auto dir = std::filesystem::temp_directory_path() / "uicfit-bench-long";
  std::filesystem::create_directories(dir);
  const auto csv = dir / "long-60s-1khz.csv";
  if (!std::filesystem::exists(csv)) {
    const auto times = uniform_times(60.0, 1000.0);
    std::vector<double> tau(times.size());
    for (size_t i = 0; i < times.size(); ++i) tau[i] = times[i] - 0.5;
    RigDecaySolution<double> sol(pulled_out_setup(3391.0, LinkParams<double>{2.3e5, 1.9e6, 2100.0, 850.0}, 0.05), 60.0);
    std::mt19937_64 rng(1);
    std::normal_distribution<double> n(0.0, 40e-6);
    std::string text = "t,x\n";
    char b[64];
    for (size_t i = 0; i < times.size(); ++i) {
      double x, v, f;
      sol.eval(tau[i], x, v, f);
      std::snprintf(b, sizeof b, "%.6f,%.6f\n", times[i], (x + 1e-3 + n(rng)) * 1e3);
      text += b;
    }
    std::ofstream(csv) << text;
    std::ofstream(dir / "long-60s-1khz.toml") << "[test]\nname = \"long-60s-1khz\"\nkind = \"decay\"\ndirection = \"lateral\"\n"
                                                 "[rig]\nmass = 3391.0\n[channels]\ntime = \"t\"\ndisplacement = \"x\"\n"
                                                 "[units]\ntime = \"s\"\ndisplacement = \"mm\"\n";
  }
  return read_measurement(csv);
}

void BM_FitDecay60s1kHz(benchmark::State& st) {
  const Measurement m = long_record();
  for (auto _ : st) benchmark::DoNotOptimize(fit::fit_tests({m}, {}));
}
BENCHMARK(BM_FitDecay60s1kHz)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same fit with profile-likelihood intervals of the four parameters (fit --intervals profile).
void BM_FitDecayProfile2000(benchmark::State& st) {
  const Measurement m = read_measurement(kData / "long-empty-decay-01.csv");
  fit::FitOptions o;
  o.profile = true;
  for (auto _ : st) benchmark::DoNotOptimize(fit::fit_tests({m}, o));
}
BENCHMARK(BM_FitDecayProfile2000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FitJointEmptyLateral(benchmark::State& st) {
  std::vector<Measurement> ms;
  for (const char* n : {"lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-03"})
    ms.push_back(read_measurement(kData / (std::string(n) + ".csv")));
  fit::FitOptions o;
  o.name = "joint";
  for (auto _ : st) benchmark::DoNotOptimize(fit::fit_tests(ms, o));
}
BENCHMARK(BM_FitJointEmptyLateral)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FitBatchBundled(benchmark::State& st) {
  std::vector<Measurement> ms;
  for (const auto& e : std::filesystem::directory_iterator(kData))
    if (e.path().extension() == ".csv") ms.push_back(read_measurement(e.path()));
  fit::FitOptions o;
  o.threads = static_cast<int>(st.range(0));
  // As `uicfit fit measurements/*.csv` runs them: one fit per thread.
  for (auto _ : st) fit::fit_batch(ms, o, [](const fit::BatchItem& b) { benchmark::DoNotOptimize(b.result); });
}
BENCHMARK(BM_FitBatchBundled)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// uicfit compare's work for one recording: fitted series and 200 noise realisations through
// the measured pipeline (figures not included). Arg: 0 lat-empty-decay-01 (1800 samples),
// 1 lat-empty-decay-03 (5000 samples), 2 lat-empty-forced-01.
void BM_Compare200(benchmark::State& st) {
  const char* names[] = {"lat-empty-decay-01", "lat-empty-decay-03", "lat-empty-forced-01"};
  const Measurement m = read_measurement(kData / (std::string(names[st.range(0)]) + ".csv"));
  const fit::FitResult r = fit::fit_tests({m}, {});
  for (auto _ : st) benchmark::DoNotOptimize(report::compare_test(fit::evaluate_fit(r, 0, m)));
}
BENCHMARK(BM_Compare200)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A study of 64 short samples (enough that the MPI start-up, about 0.5 s, does not dominate) (empty set, the joint fit's covariance, a 120 -> 60 km/h ramp)
// through 'mpirun -np N uicfit study': wall time of the whole command, so MPI start-up counts.
void BM_StudyRanks(benchmark::State& st) {
  const auto dir = std::filesystem::temp_directory_path() / "uicfit-bench-study";
  std::filesystem::create_directories(dir);
  const std::string src = UICFIT_SOURCE_DIR;
  {
    // The joint fit of the three empty lateral decays (fits/ is the main job's output, maybe absent).
    std::vector<Measurement> ms;
    for (const char* n : {"lat-empty-decay-01", "lat-empty-decay-02", "lat-empty-decay-03"})
      ms.push_back(read_measurement(kData / (std::string(n) + ".csv")));
    fit::FitOptions o;
    o.name = "lat-empty-decay-joint";
    std::ofstream(dir / "joint.json") << fit::to_json(fit::fit_tests(ms, o)).dump(2) << "\n";
  }
  std::ofstream(dir / "study.toml") << "[study]\nname = \"bench\"\nbase = \"" << src << "/params/hbbills311-empty.toml\"\n"
                                    << "samples = 64\nseed = 2\n[[input]]\nfit = \"" << (dir / "joint.json").string() << "\"\n"
                                    << "[outputs]\ncritical_speed = \"ramp\"\nfrom = 120\nto = 60\ndecel = 2\nsettle = 2\n";
  const std::string cmd = "mpirun --allow-run-as-root --oversubscribe -np " + std::to_string(st.range(0)) + " " + UICFIT_BINARY +
                          " study " + (dir / "study.toml").string() + " --out " + (dir / "out").string() + " --cache " +
                          UICFIT_BUILD_DIR + "/cache >/dev/null 2>&1";
  for (auto _ : st)
    if (std::system(cmd.c_str()) != 0) st.SkipWithError("mpirun uicfit study failed");
}
BENCHMARK(BM_StudyRanks)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WagonRigStandstill10s(benchmark::State& st) {
  const auto P = wagon::Parameters::read(std::filesystem::path(UICFIT_SOURCE_DIR) / "params/hbbills311-empty.toml");
  const wagon::FreightWagon w(P);
  solve::CvodeOptions o;
  o.rtol = 1e-8, o.atol = 1e-11, o.stiff = true;
  for (auto _ : st) benchmark::DoNotOptimize(w.rig(wagon::RigDirection::lateral, 0.05, 10.0, 200.0, 0.0, o));
}
BENCHMARK(BM_WagonRigStandstill10s)->Unit(benchmark::kMillisecond);

const wagon::Parameters& empty_wagon() {
  static const auto P = wagon::Parameters::read(std::filesystem::path(UICFIT_SOURCE_DIR) / "params/hbbills311-empty.toml");
  return P;
}

wagon::WagonParams with_contact(wagon::WagonParams v, bool elastic) {
  v.normal_contact = elastic ? "elastic" : "rigid";
  return v;
}

// The S1002 / UIC60 table of the parameter sets (+/- 14 mm, 0.1 mm), built without the cache.
// Args: threads, normal contact (0 rigid one-point, the model before issue #13; 1 elastic two-zone).
void BM_ContactTableBuild(benchmark::State& st) {
  const auto v = with_contact(empty_wagon().values(), st.range(1) == 1);
  for (auto _ : st)
    benchmark::DoNotOptimize(wagon::contact_table_for(v, {}, {}, static_cast<int>(st.range(0))));
}
BENCHMARK(BM_ContactTableBuild)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// 60 s at 100 km/h on tangent track, empty wagon, from a 6 mm disturbance of the leading
// wheelset onto its limit cycle (a centred start would stay centred and cost nothing); the
// solver settings of `uicfit wagon run`. Arg 0: with a random alignment irregularity of 1.5 mm
// RMS; arg 1: the normal contact (0 rigid, 1 elastic two-zone: the default since issue #13).
wagon::RunSettings run60s_settings(bool random, bool elastic) {
  const auto v = with_contact(empty_wagon().values(), elastic);
  wagon::RunSettings rs = wagon::running_settings(v, wagon::contact_table_for(v, {}, {}, 2));
  rs.speed = wagon::SpeedProfile::constant(100 / 3.6);
  rs.duration = 60, rs.rate = 100, rs.y0 = {0.006, 0.0};
  if (random) {
    rs.track.irregularity.kind = wagon::IrregularityKind::random;
    rs.track.irregularity.amplitude = 0.0015;
    rs.track.irregularity.prepare(1800);
  }
  return rs;
}

void run60s(benchmark::State& st, const wagon::RunSettings& rs) {
  const wagon::FreightWagon w(empty_wagon());
  wagon::WagonTrace tr;
  for (auto _ : st) benchmark::DoNotOptimize(tr = w.run(rs));
  // What the run costs and why (issue 17): the integrator's counters of one run.
  st.counters["steps"] = static_cast<double>(tr.cvode.steps);
  st.counters["rhs"] = static_cast<double>(tr.cvode.rhs_evals + tr.cvode.jac_rhs_evals);
  st.counters["jacobians"] = static_cast<double>(tr.cvode.jac_evals);
  st.counters["lu_setups"] = static_cast<double>(tr.cvode.lin_setups);
  st.counters["restarts"] = static_cast<double>(tr.cvode.restarts);
  st.counters["stick_slip"] = static_cast<double>(tr.stick_slip_events);
  st.counters["stops"] = static_cast<double>(tr.stop_events);
}

void BM_WagonRun60s(benchmark::State& st) { run60s(st, run60s_settings(st.range(0) == 1, st.range(1) == 1)); }
BENCHMARK(BM_WagonRun60s)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// 60 s at 100 km/h through a curve with transitions (issue #32): R = 600 m, 100 mm cant, 60 m
// clothoids and cant ramps, the full curve filling the rest of the 60 s (the lead tangent and 20 m
// after it as `wagon curve` runs them), from the same 6 mm disturbance as BM_WagonRun60s/0/1, the
// tangent run of the same length it is compared with (target: at most twice its time).
void BM_WagonCurve60s(benchmark::State& st) {
  wagon::RunSettings base = run60s_settings(false, true);
  const double V = 100 / 3.6, lead = V * wagon::kSettleTime + 10.0;
  wagon::CurveLayout L;
  L.radius = 600, L.cant = 0.1, L.transition = 60, L.tail = 20;
  L.length = 60 * V - lead - 2 * L.transition - L.tail;
  wagon::RunSettings rs = wagon::curve_run(base, L, V);
  rs.y0 = base.y0;
  run60s(st, rs);
}
BENCHMARK(BM_WagonCurve60s)->Unit(benchmark::kMillisecond)->UseRealTime();

// The elastic tangent run of BM_WagonRun60s/0/1 with the wagon P (another lateral link).
void run60s_with(benchmark::State& st, const wagon::Parameters& P) {
  const wagon::FreightWagon w(P);
  const wagon::RunSettings rs = run60s_settings(false, true);
  wagon::WagonTrace tr;
  for (auto _ : st) benchmark::DoNotOptimize(tr = w.run(rs));
  st.counters["steps"] = static_cast<double>(tr.cvode.steps);
  st.counters["stick_slip"] = static_cast<double>(tr.stick_slip_events);
}

// The same 60 s tangent run with a two-branch lateral link (issue #30's sliders:2): the one
// branch split in two with the same stick stiffness and full-slip force (k1 0.6 + 0.4, T0 0.4 +
// 0.6: radii 0.67 and 1.5 times the one branch's), so that the wagon runs on a like limit cycle;
// against BM_WagonRun60s/0/1 (target: at most 1.5 times its time).
void BM_WagonRun60sSliders2(benchmark::State& st) {
  auto P = empty_wagon();
  auto& lat = P.values().lateral;
  const double k1 = lat.main.k1, T0 = lat.main.T0;
  lat.main.k1 = 0.6 * k1, lat.main.T0 = 0.4 * T0;
  lat.extra_branches = {{0.4 * k1, 0.6 * T0}};
  run60s_with(st, P);
}
BENCHMARK(BM_WagonRun60sSliders2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same 60 s tangent run with a distributed-slider lateral link (issue #45's iwan): the one
// branch's stick stiffness and full-slip force as a continuum with spread 0.8 (slip displacements
// 0.2 to 1.8 times the one branch's), which the wagon carries as kContinuumBranches branches;
// against BM_WagonRun60s/0/1 (target: at most 1.5 times its time).
void BM_WagonRun60sIwan(benchmark::State& st) {
  auto P = empty_wagon();
  P.values().lateral.spread = 0.8;
  run60s_with(st, P);
}
BENCHMARK(BM_WagonRun60sIwan)->Unit(benchmark::kMillisecond)->UseRealTime();

// The elastic runs with one absolute tolerance for positions and velocities alike (the setting
// before issue #17's per-state tolerances): what the C2 table and the cheaper steps gave alone.
// Arg: random alignment.
void BM_WagonRun60sOneAtol(benchmark::State& st) {
  wagon::RunSettings rs = run60s_settings(st.range(0) == 1, true);
  rs.velocity_atol_rate = 0;
  run60s(st, rs);
}
BENCHMARK(BM_WagonRun60sOneAtol)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// As the command-line tool runs (src/cli/main.cpp): the allocator keeps freed working memory.
int main(int argc, char** argv) {
  uicfit::tune_allocator();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// #48: a design over 50 candidate tests (40 decays of 2 to 48 mm, 10 forced sines), the search for
// the smallest plan meeting T0 = 1 %, k1 = 5 %, k = 5 % included (target: under a second).
void BM_Design50Candidates(benchmark::State& st) {
  design::Setup s;
  s.element = Element::parse("coulomb");
  s.link = {207951.0, 1550050.0, 2049.6, 850.14};
  s.link_source = "bench";
  s.mass = 3391, s.noise_x = 0.068e-3, s.noise_F = 30;
  std::vector<design::Candidate> c;
  for (int i = 0; i < 40; ++i) c.push_back(design::Candidate::parse_decay(std::to_string(2.0 + 46.0 * i / 39) + "@" + std::to_string(4 + i % 5)));
  for (int i = 0; i < 10; ++i) c.push_back(design::Candidate::parse_forced(std::to_string(2.0 + 3.0 * i) + "@0.5@6"));
  const auto targets = design::parse_targets("T0=1%,k1=5%,k=5%", s);
  for (auto _ : st) benchmark::DoNotOptimize(design::run_design(s, c, targets));
}
BENCHMARK(BM_Design50Candidates)->Unit(benchmark::kMillisecond)->UseRealTime();

// The registry (issue 47): 10 000 fits added in one batch and one at a time, then a list of all
// and a link's trend over them. One fit's JSON, fitted once, stands for every row.
namespace {
std::filesystem::path registry_fit() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("uicfit-bench-registry-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    fit::write_fit(fit::fit_tests({read_measurement(kData / "lat-empty-decay-01.csv")}, {}), d / "fits");
    std::string csv = "file,wagon,position,date\n";
    for (int i = 0; i < 10000; ++i)
      csv += "fits/lat-empty-decay-01.json,318027441233," + std::string(registry::kPositions[i % 4]) + ",20" + std::to_string(10 + i % 17) +
             "-0" + std::to_string(1 + i % 9) + "-1" + std::to_string(i % 10) + "\n";
    std::ofstream(d / "batch.csv") << csv;
    return d;
  }();
  return dir;
}

registry::Registry fresh_registry(const std::string& name) {
  const auto db = registry_fit() / name;
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + ext);
  return registry::Registry::open(db, true);
}

void BM_RegistryAddBatch10000(benchmark::State& st) {
  for (auto _ : st) {
    st.PauseTiming();
    auto R = fresh_registry("batch.db");
    st.ResumeTiming();
    benchmark::DoNotOptimize(R.add_batch(registry_fit() / "batch.csv"));
  }
}
BENCHMARK(BM_RegistryAddBatch10000)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_RegistryAddOneByOne10000(benchmark::State& st) {
  const auto fit = registry_fit() / "fits/lat-empty-decay-01.json";
  for (auto _ : st) {
    st.PauseTiming();
    auto R = fresh_registry("single.db");
    st.ResumeTiming();
    for (int i = 0; i < 10000; ++i) R.add({fit, "318027441233", std::string(registry::kPositions[i % 4]), std::nullopt, "2026-11-03", std::nullopt, std::nullopt});
  }
}
BENCHMARK(BM_RegistryAddOneByOne10000)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

void BM_RegistryListAndTrend10000(benchmark::State& st) {
  static auto R = [] {
    auto r = fresh_registry("query.db");
    r.add_batch(registry_fit() / "batch.csv");
    return r;
  }();
  for (auto _ : st) {
    if (st.range(0) == 0) benchmark::DoNotOptimize(R.list(registry::Filter{}));
    else benchmark::DoNotOptimize(R.trend("318027441233", "2R", "lateral"));
  }
}
BENCHMARK(BM_RegistryListAndTrend10000)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
}  // namespace
