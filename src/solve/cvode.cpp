#include "solve/cvode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/LU>

#include <cstdlib>
#include <sstream>

namespace uicfit::solve {

namespace {
struct ContextDeleter { void operator()(SUNContext c) const { SUNContext_Free(&c); } };
struct VectorDeleter { void operator()(N_Vector v) const { N_VDestroy(v); } };
struct MatrixDeleter { void operator()(SUNMatrix m) const { SUNMatDestroy(m); } };
struct LinSolDeleter { void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); } };
struct MemDeleter { void operator()(void* m) const { CVodeFree(&m); } };

// The Newton matrix M = I - gamma J that CVODE assembles in a dense SUNMatrix, factorised by
// Eigen's partial-pivoting LU. SUNDIALS' own dense LU and solve are scalar column loops; for the
// wagon's 20 to 24 states they were a fifth of a run (issue #17's profile), Eigen's vectorised
// kernels take a fraction of that. A SUNLinearSolver of the direct kind, so that CVODE's
// Jacobian reuse and M's updates stay CVODE's.
struct EigenLu {
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  Eigen::VectorXd rhs;  // b, copied first: CVODE may solve in place (x == b)
  explicit EigenLu(Eigen::Index n) : lu(n), rhs(n) {}

  static EigenLu& of(SUNLinearSolver S) { return *static_cast<EigenLu*>(S->content); }
  static SUNLinearSolver_Type type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
  static SUNLinearSolver_ID id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
  static int setup(SUNLinearSolver S, SUNMatrix A) {
    const sunindextype n = SM_COLUMNS_D(A);
    EigenLu& me = of(S);
    me.lu.compute(Eigen::Map<const Eigen::MatrixXd>(SM_DATA_D(A), n, n));
    // A zero pivot is recoverable for CVODE (it retries with a smaller step), as with
    // SUNDIALS' dense solver.
    const auto d = me.lu.matrixLU().diagonal();
    for (Eigen::Index i = 0; i < d.size(); ++i)
      if (d[i] == 0.0) return SUNLS_LUFACT_FAIL;
    return SUNLS_SUCCESS;
  }
  static int solve(SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, realtype) {
    EigenLu& me = of(S);
    const Eigen::Index n = me.rhs.size();
    Eigen::Map<Eigen::VectorXd> xm(N_VGetArrayPointer(x), n);
    me.rhs = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(b), n);
    xm = me.lu.solve(me.rhs);
    return SUNLS_SUCCESS;
  }
  static int free(SUNLinearSolver S) {
    delete &of(S);
    S->content = nullptr;
    SUNLinSolFreeEmpty(S);
    return 0;
  }
};

SUNLinearSolver eigen_lu_solver(size_t n, SUNContext ctx) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  S->content = new EigenLu(static_cast<Eigen::Index>(n));
  S->ops->gettype = &EigenLu::type;
  S->ops->getid = &EigenLu::id;
  S->ops->setup = &EigenLu::setup;
  S->ops->solve = &EigenLu::solve;
  S->ops->free = &EigenLu::free;
  return S;
}
}  // namespace

struct Cvode::Impl {
  size_t n, nroots;
  Rhs rhs;
  Roots roots;
  std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter> ctx;
  std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter> y;
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter> A;
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinSolDeleter> LS;
  std::unique_ptr<void, MemDeleter> mem;
  bool initialised = false;
  std::string last_message;  // CVODE's own error text
  std::string callback_error;  // an exception thrown by a user callback

  static int f(realtype t, N_Vector y, N_Vector yd, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    try {
      self->rhs(t, {N_VGetArrayPointer(y), self->n}, {N_VGetArrayPointer(yd), self->n});
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;  // unrecoverable
    }
    return 0;
  }
  static int g(realtype t, N_Vector y, realtype* gout, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    try {
      self->roots(t, {N_VGetArrayPointer(y), self->n}, {gout, self->nroots});
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
    return 0;
  }
  static void err_handler(int, const char* module, const char* function, char* msg, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    self->last_message = std::string(module) + "/" + function + ": " + msg;
  }
};

void Cvode::check(int flag, const char* call) const {
  if (flag >= 0) return;
  std::ostringstream s;
  // CVodeGetReturnFlagName returns a malloc'd string the caller owns.
  std::unique_ptr<char, decltype(&std::free)> name(CVodeGetReturnFlagName(flag), &std::free);
  s << "CVODE " << call << " failed at t = " << t_ << " s with " << (name ? name.get() : "unknown flag");
  if (!impl_->last_message.empty()) s << " (" << impl_->last_message << ")";
  if (!impl_->callback_error.empty()) s << " (model: " << impl_->callback_error << ")";
  if (impl_->y) {
    auto st = state();
    if (describe_) s << "; state: " << describe_(st);
    else {
      s << "; state: [";
      for (size_t i = 0; i < st.size(); ++i) s << (i ? ", " : "") << st[i];
      s << "]";
    }
  }
  throw NumericalError(s.str());
}

Cvode::Cvode(size_t n, Rhs rhs, size_t nroots, Roots roots, const CvodeOptions& opt)
    : impl_(std::make_unique<Impl>()) {
  impl_->n = n;
  impl_->nroots = nroots;
  impl_->rhs = std::move(rhs);
  impl_->roots = std::move(roots);
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || !ctx) throw NumericalError("SUNContext_Create failed");
  impl_->ctx.reset(ctx);
  impl_->y.reset(N_VNew_Serial(static_cast<sunindextype>(n), ctx));
  if (!impl_->y) throw NumericalError("N_VNew_Serial failed");
  N_VConst(0.0, impl_->y.get());
  impl_->A.reset(SUNDenseMatrix(static_cast<sunindextype>(n), static_cast<sunindextype>(n), ctx));
  if (!impl_->A) throw NumericalError("SUNDenseMatrix failed");
  impl_->LS.reset(eigen_lu_solver(n, ctx));
  if (!impl_->LS) throw NumericalError("SUNLinSolNewEmpty failed");
  impl_->mem.reset(CVodeCreate(opt.stiff ? CV_BDF : CV_ADAMS, ctx));
  if (!impl_->mem) throw NumericalError("CVodeCreate failed");
  void* mem = impl_->mem.get();
  check(CVodeSetErrHandlerFn(mem, &Impl::err_handler, impl_.get()), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem, &Impl::f, 0.0, impl_->y.get()), "CVodeInit");
  check(CVodeSetUserData(mem, impl_.get()), "CVodeSetUserData");
  if (opt.atol_per_state.empty()) {
    check(CVodeSStolerances(mem, opt.rtol, opt.atol), "CVodeSStolerances");
  } else {
    if (opt.atol_per_state.size() != n) throw Error("Cvode: atol_per_state has the wrong size");
    std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter> a(N_VClone(impl_->y.get()));
    if (!a) throw NumericalError("N_VClone failed");
    std::copy(opt.atol_per_state.begin(), opt.atol_per_state.end(), N_VGetArrayPointer(a.get()));
    check(CVodeSVtolerances(mem, opt.rtol, a.get()), "CVodeSVtolerances");  // CVODE keeps its own copy
  }
  check(CVodeSetLinearSolver(mem, impl_->LS.get(), impl_->A.get()), "CVodeSetLinearSolver");
  check(CVodeSetMaxNumSteps(mem, opt.max_steps), "CVodeSetMaxNumSteps");
  if (opt.max_step > 0) check(CVodeSetMaxStep(mem, opt.max_step), "CVodeSetMaxStep");
  if (nroots > 0) check(CVodeRootInit(mem, static_cast<int>(nroots), &Impl::g), "CVodeRootInit");
}

Cvode::~Cvode() = default;

CvodeStats& CvodeStats::operator+=(const CvodeStats& o) {
  steps += o.steps, rhs_evals += o.rhs_evals, jac_evals += o.jac_evals, jac_rhs_evals += o.jac_rhs_evals;
  lin_setups += o.lin_setups, nonlin_iters += o.nonlin_iters, error_test_fails += o.error_test_fails;
  root_evals += o.root_evals, restarts += o.restarts;
  return *this;
}

CvodeStats Cvode::current() const {
  CvodeStats c;
  if (!impl_->initialised) return c;
  void* m = impl_->mem.get();
  check(CVodeGetNumSteps(m, &c.steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(m, &c.rhs_evals), "CVodeGetNumRhsEvals");
  check(CVodeGetNumJacEvals(m, &c.jac_evals), "CVodeGetNumJacEvals");
  check(CVodeGetNumLinRhsEvals(m, &c.jac_rhs_evals), "CVodeGetNumLinRhsEvals");
  check(CVodeGetNumLinSolvSetups(m, &c.lin_setups), "CVodeGetNumLinSolvSetups");
  check(CVodeGetNumNonlinSolvIters(m, &c.nonlin_iters), "CVodeGetNumNonlinSolvIters");
  check(CVodeGetNumErrTestFails(m, &c.error_test_fails), "CVodeGetNumErrTestFails");
  if (impl_->nroots > 0) check(CVodeGetNumGEvals(m, &c.root_evals), "CVodeGetNumGEvals");
  return c;
}

CvodeStats Cvode::stats() const {
  CvodeStats s = done_;
  s += current();
  return s;
}

void Cvode::restart(double t0, std::span<const double> y0) {
  if (y0.size() != impl_->n) throw Error("Cvode::restart: state size mismatch");
  if (impl_->initialised) {
    done_ += current();
    ++done_.restarts;
  }
  std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(impl_->y.get()));
  t_ = t0;
  check(CVodeReInit(impl_->mem.get(), t0, impl_->y.get()), "CVodeReInit");
  impl_->initialised = true;
}

void Cvode::set_root_directions(std::span<const int> dirs) {
  if (dirs.size() != impl_->nroots) throw Error("Cvode::set_root_directions: size mismatch");
  std::vector<int> d(dirs.begin(), dirs.end());
  check(CVodeSetRootDirection(impl_->mem.get(), d.data()), "CVodeSetRootDirection");
}

Cvode::Result Cvode::advance(double t_out) {
  if (!impl_->initialised) throw Error("Cvode::advance before restart()");
  Result r;
  realtype tret = t_;
  impl_->callback_error.clear();
  const int flag = CVode(impl_->mem.get(), t_out, impl_->y.get(), &tret, CV_NORMAL);
  t_ = tret;
  check(flag, "CVode");
  r.t = tret;
  if (flag == CV_ROOT_RETURN) {
    r.root = true;
    r.root_info.assign(impl_->nroots, 0);
    check(CVodeGetRootInfo(impl_->mem.get(), r.root_info.data()), "CVodeGetRootInfo");
  }
  return r;
}

std::span<const double> Cvode::state() const { return {N_VGetArrayPointer(impl_->y.get()), impl_->n}; }

long Cvode::steps() const {
  long n = 0;
  CVodeGetNumSteps(impl_->mem.get(), &n);
  return n;
}

}  // namespace uicfit::solve
