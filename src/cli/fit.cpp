// uicfit fit: identify (k, k1, T0, c) from rig tests.
#include <iostream>

#include "cli/common.hpp"
#include "common/param_spec.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "fit/batch.hpp"
#include "fit/fit.hpp"
#include "friction/element.hpp"
#include "fit/load_law.hpp"
#include "fit/result_json.hpp"

namespace uicfit::cli {

namespace {
struct FitCli {
  std::vector<std::string> paths, fix, bound, start, candidates;
  std::string out = "fits", zero_shift = "fit", loss = "none", name, intervals = "wald", element = "coulomb";
  bool joint = false, no_drift = false, quiet = false, load_law = false, free_exponents = false, compare_elements = false;
  int threads = 0, starts = 8, max_iterations = 200;
};

// The fit's options as typed; a misspelt element is refused before any record is read.
fit::FitOptions fit_options(const FitCli& c) {
  fit::FitOptions o;
  o.zero_shift = fit::parse_zero_shift(c.zero_shift);
  o.fit_drift = !c.no_drift;
  o.loss = c.loss;
  fit::validate_loss(c.loss);
  for (const auto& s : c.fix) fit::parse_fix(s, o);
  for (const auto& s : c.bound) fit::parse_bound(s, o);
  for (const auto& s : c.start) fit::parse_start(s, o);
  o.threads = c.threads;
  o.starts = c.starts;
  o.max_iterations = c.max_iterations;
  o.profile = c.intervals == "profile";
  o.compare_elements = c.compare_elements;
  if (c.element != "auto") Element::parse(c.element);
  o.element = c.element;
  o.candidates = c.candidates;
  return o;
}

// One fit's summary line, its profile intervals (to the estimate's precision: the standard
// error's two digits) and its warnings.
void print_fit(const fit::FitResult& r, const FitCli& c) {
  std::cout << fit::one_line_summary(r) << "\n";
  if (c.intervals == "profile")
    for (const auto& p : r.params)
      if (p.profiled) {
        const double se = p.std_error.value_or(NAN);
        auto side = [se](const std::optional<double>& v) { return v ? num::rounded_like(*v, se) : std::string("unbounded"); };
        std::cout << "    profile 95 % " << p.name << ": [" << side(p.profile_lo) << ", " << side(p.profile_hi) << "] " << p.unit
                  << (p.ci95 ? "  (Wald [" + num::rounded_like((*p.ci95)[0], se) + ", " + num::rounded_like((*p.ci95)[1], se) + "] " + p.unit + ")" : "")
                  << "\n";
      }
  for (const auto& pc : r.profiled_combinations) {
    auto side = [](const std::optional<double>& v) { return v ? num::plain(*v * 1e3, 4) : std::string("unbounded"); };
    std::cout << "    profile 95 % " << pc.name << ": [" << side(pc.lo) << ", " << side(pc.hi) << "] mm\n";
  }
  if (!c.quiet)
    for (const auto& w : r.warnings) std::cout << "    warning: " << w << "\n";
}

int run_load_law(const FitCli& c, const fit::FitOptions& o, const std::vector<Measurement>& ms) {
  fit::LawOptions lo;
  lo.fit = o;
  lo.free_exponents = c.free_exponents;
  std::cerr << "fitting the load law of " << ms.size() << " records as " << c.name << " (each record's own fit first) ...\n";
  fit::LoadLawResult L = fit::fit_load_law(ms, lo);
  L.name = c.name;
  fit::write_load_law(L, c.out);
  std::cout << fit::load_law_summary(L);
  return L.converged ? kExitOk : kExitFailed;
}

int run_fit(const FitCli& c) {
  fit::FitOptions o = fit_options(c);
  int rc = kExitOk;
  std::vector<Measurement> ms;
  for (const auto& p : c.paths) {
    try {
      for (auto& m : read_tests(p)) ms.push_back(std::move(m));  // a sidecar's [[windows]]: one test each
    } catch (const Error& e) {
      std::cerr << "uicfit: error: " << e.what() << "\n";
      rc = kExitFailed;
      if (c.joint) return rc;  // a joint fit needs every test
    }
  }
  auto report = [&](const fit::FitResult& r) {
    fit::write_fit(r, c.out);
    print_fit(r, c);
    if (!r.converged) rc = kExitFailed;
  };
  if (c.load_law) {
    if (c.name.empty()) throw Error("--load-law needs --name NAME for the output file");
    if (rc != kExitOk) return rc;  // a law needs every record
    return run_load_law(c, o, ms);
  }
  if (c.joint) {
    if (c.name.empty()) throw Error("--joint needs --name NAME for the output file");
    o.name = c.name;
    std::cerr << "fitting " << ms.size() << " tests jointly as " << c.name << " ...\n";
    report(fit::fit_tests(ms, o));
    return rc;
  }
  if (ms.size() == 1) {
    o.name = c.name;  // empty: the record's name
    try {
      report(fit::fit_tests(ms, o));
    } catch (const Error& e) {
      std::cerr << "uicfit: error: " << ms[0].name << ": " << e.what() << "\n";
      rc = kExitFailed;
    }
    return rc;
  }
  if (!c.name.empty()) throw Error("--name " + c.name + ": several records are fitted one by one under their own names; --joint fits them as one");
  // Several records: one fit per core, reported and written in input order as they finish.
  fit::fit_batch(ms, o, [&](const fit::BatchItem& b) {
    std::cerr << "[" << b.index + 1 << "/" << ms.size() << "] " << ms[b.index].name << "\n";
    if (b.result) return report(*b.result);
    std::cerr << "uicfit: error: " << ms[b.index].name << ": " << b.error << "\n";
    rc = kExitFailed;
  });
  return rc;
}
}  // namespace

void add_fit(CLI::App& app, Action& run) {
  auto c = std::make_shared<FitCli>();
  auto* sub = app.add_subcommand(
      "fit",
      "Fit the UIC link parameters k [N/m], k1 [N/m], T0 [N], c [N s/m] to decay or forced rig\n"
      "tests. Start values come from the record (slip and stick half periods, amplitude drop,\n"
      "final damping); Levenberg-Marquardt runs from several starts in parallel and keeps the\n"
      "best. Writes DIR/<test>.json and DIR/<test>.toml and prints one line per fit.");
  sub->add_option("paths", c->paths, "recordings (CSV or TOML sidecar)")->required();
  sub->add_option("--out", c->out, "output folder [default: fits]");
  sub->add_flag("--joint", c->joint, "fit all tests together: shared k, k1, T0, c; per-test x0, offset, release");
  sub->add_option("--name", c->name, "output name of a joint fit, a load law or a fit of one record (default: the record's name)");
  sub->add_flag("--load-law", c->load_law,
                "fit the link's load law to records of one link at two or more vertical loads N (each record's\n"
                "vertical_load, else its rig mass x g): p = p_ref (N / N_ref)^alpha for k, k1, T0, c, alpha = 1 for\n"
                "k and T0 (pendulum and Coulomb laws), free for k1 and c; a likelihood-ratio test against each\n"
                "record's own fit; writes DIR/NAME.json (kind load-law) with mu and the pendulum length");
  sub->add_flag("--free-exponents", c->free_exponents, "with --load-law: free the exponents of k and T0 too");
  sub->add_option("--zero-shift", c->zero_shift,
                  "sensor zero: fit (nuisance offset, default) | final-mean (offset = mean of the final\n"
                  "oscillation) | none (data already in element coordinates)")
      ->check(CLI::IsMember({"fit", "final-mean", "none"}));
  sub->add_flag("--no-drift", c->no_drift, "do not fit a linear sensor drift [m/s]");
  sub->add_option("--loss", c->loss,
                  "robust loss: none | huber:DELTA | cauchy:DELTA (DELTA in noise sigmas; per sample by iteratively\n"
                  "reweighted least squares, standard errors from Huber's sandwich; the reported RMS is the plain one)");
  sub->add_option("--fix", c->fix, "fix a parameter of the fit's element, NAME=VALUE in SI, e.g. c=0 or, with --element progressive, x_p=0.5 (repeatable)");
  sub->add_option("--bound", c->bound, "bound a parameter, NAME=LO:HI in SI, e.g. T0=1000:5000 (repeatable)");
  sub->add_option("--start", c->start, "override a start value, NAME=VALUE in SI, e.g. k=2e5 (repeatable)");
  sub->add_option("--threads", c->threads,
                  "threads: for the multi-start of one record, or one fit per thread for several [default: all cores]");
  sub->add_option("--starts", c->starts, "number of starts [default: 8, at most 12]");
  sub->add_option("--max-iterations", c->max_iterations, "iteration limit per start; a fit stopped there is not converged");
  sub->add_flag("--quiet", c->quiet, "do not print warnings under the summary lines");
  sub->add_option("--intervals", c->intervals,
                  "95 % intervals: wald (from the Jacobian at the optimum) or profile (also the profile likelihood\n"
                  "of each parameter, the others re-optimised; one-sided or unbounded where the data do not bound it)")
      ->check(CLI::IsMember({"wald", "profile"}));
  sub->add_flag("--compare-elements", c->compare_elements,
                "decays: refit the records with the richer link elements (sliders:2, two-level, progressive) and choose by BIC, with the\n"
                "likelihood ratio against coulomb (model_selection in the JSON; a warning when one beats coulomb's BIC by\n"
                "more than 10); the result stays coulomb's");
  sub->add_option("--element", c->element,
                  "link element to fit: " + element_names() + " | auto [default: coulomb]. auto fits coulomb, sliders:2,\n"
                  "two-level, progressive and iwan (or the --candidates) and keeps the smallest BIC among the converged\n"
                  "(likelihood ratio against coulomb; model_selection in the JSON). Decays and forced tests; --intervals profile\n"
                  "profiles the element's parameters;\n"
                  "--fix, --bound and --start name the element's parameters (not with auto).\n"
                  "The wagon carries every element (regen writes its keys)");
  sub->add_option("--candidates", c->candidates,
                  "with --element auto: the elements compared, comma-separated (coulomb is always among them), e.g.\n"
                  "sliders:2,iwan,clearance; the default leaves out clearance (a play is compared where it is named)")
      ->delimiter(',');
  sub->callback([c, &run] { run = [c] { return run_fit(*c); }; });
}

}  // namespace uicfit::cli
