// Ipopt TNLP for a dense QP (reference solver for the tests; no part of the library).
#include "ipopt_qp.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <cmath>
#include <vector>
#include <limits>

namespace alma::wbc::test {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

using Ipopt::Index;
using Ipopt::Number;

class QpNlp : public Ipopt::TNLP {
 public:
  QpNlp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
        const Eigen::MatrixXd& C, const Eigen::VectorXd& lb, const Eigen::VectorXd& ub, IpoptQpResult& out)
      : H_(H), g_(g), A_(A), b_(b), C_(C), lb_(lb), ub_(ub), out_(out) {}

  int n() const { return static_cast<int>(g_.size()); }
  int meq() const { return static_cast<int>(A_.rows()); }
  int min() const { return static_cast<int>(C_.rows()); }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = this->n();
    m = meq() + min();
    nnz_jac_g = m * n;
    nnz_h_lag = n * (n + 1) / 2;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -2e19;
      x_u[i] = 2e19;
    }
    for (int j = 0; j < meq(); ++j) g_l[j] = g_u[j] = b_(j);
    for (int i = 0; i < min(); ++i) {
      g_l[meq() + i] = std::isfinite(lb_(i)) ? lb_(i) : -2e19;
      g_u[meq() + i] = std::isfinite(ub_(i)) ? ub_(i) : 2e19;
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = 0.0;
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    obj = 0.5 * xv.dot(H_ * xv) + g_.dot(xv);
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::Map<Eigen::VectorXd>(grad, n) = H_ * xv + g_;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* gv) override {
    Eigen::Map<const Eigen::VectorXd> xv(x, n);
    for (int j = 0; j < meq(); ++j) gv[j] = A_.row(j).dot(xv);
    for (int i = 0; i < min(); ++i) gv[meq() + i] = C_.row(i).dot(xv);
    return true;
  }
  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* iRow, Index* jCol, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < m; ++r) {
      for (Index c = 0; c < n; ++c, ++k) {
        if (values == nullptr) {
          iRow[k] = r;
          jCol[k] = c;
        } else {
          values[k] = r < meq() ? A_(r, c) : C_(r - meq(), c);
        }
      }
    }
    return true;
  }
  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* iRow,
              Index* jCol, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < n; ++r) {
      for (Index c = 0; c <= r; ++c, ++k) {
        if (values == nullptr) {
          iRow[k] = r;
          jCol[k] = c;
        } else {
          values[k] = obj_factor * H_(r, c);
        }
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    out_.x = Eigen::Map<const Eigen::VectorXd>(x, n);
    out_.objective = obj_value;
    out_.ok = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
  }

 private:
  const Eigen::MatrixXd& H_;
  const Eigen::VectorXd& g_;
  const Eigen::MatrixXd& A_;
  const Eigen::VectorXd& b_;
  const Eigen::MatrixXd& C_;
  const Eigen::VectorXd& lb_;
  const Eigen::VectorXd& ub_;
  IpoptQpResult& out_;
};

}  // namespace

IpoptQpResult SolveWithIpopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                             const Eigen::VectorXd& b, const Eigen::MatrixXd& C, const Eigen::VectorXd& lb,
                             const Eigen::VectorXd& ub, double tol) {
  IpoptQpResult out;
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new QpNlp(H, g, A, b, C, lb, ub, out);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", tol);
  app->Options()->SetNumericValue("constr_viol_tol", tol);
  app->Options()->SetNumericValue("dual_inf_tol", tol);
  app->Options()->SetNumericValue("compl_inf_tol", tol);
  app->Options()->SetIntegerValue("max_iter", 3000);
  app->Options()->SetNumericValue("acceptable_tol", 1e-9);
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  if (app->Initialize() != Ipopt::Solve_Succeeded) return out;
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  out.status = static_cast<int>(st);
  out.ok = out.ok && (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level);
  return out;
}

// Reference: the same hierarchy as a sequence of Ipopt problems in x (and the level's slacks), with the
// higher levels' equality results and inequality slacks as explicit constraints.
Eigen::VectorXd SolveHierarchyWithIpopt(const HierarchicalQp& hqp, bool* ok) {
  if (ok != nullptr) *ok = true;
  const int n = hqp.n();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd Aeq_hi(0, n), C_hi(0, n);
  Eigen::VectorXd d_hi(0);
  int max_priority = 0;
  for (int i = 0; i < hqp.num_tasks(); ++i) max_priority = std::max(max_priority, hqp.task(i).spec().priority);
  for (int p = 0; p <= max_priority; ++p) {
    std::vector<int> ids;
    int s = 0, h = 0, m = 0;
    for (int i = 0; i < hqp.num_tasks(); ++i) {
      if (hqp.task(i).spec().priority != p) continue;
      ids.push_back(i);
      (hqp.task(i).spec().hard_inequalities ? h : s) += hqp.task(i).m_in();
      m += hqp.task(i).m_eq();
    }
    if (ids.empty()) continue;
    const int nv = n + s;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nv, nv);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(nv);
    const int meq = static_cast<int>(Aeq_hi.rows());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(meq, nv);
    A.leftCols(n) = Aeq_hi;
    const Eigen::VectorXd b = Aeq_hi * x;  // keep the higher equality results
    const int nin = s + h + static_cast<int>(C_hi.rows());
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(nin, nv);
    Eigen::VectorXd lb = Eigen::VectorXd::Constant(nin, -kInf), ub(nin);
    int row = 0, slack = 0;
    for (int id : ids) {
      const HqpTask& t = hqp.task(id);
      H.topLeftCorner(n, n) += t.weight * t.A().transpose() * t.A();
      g.head(n) -= t.weight * t.A().transpose() * t.b();
      C.block(row, 0, t.m_in(), n) = t.C();
      ub.segment(row, t.m_in()) = t.d();
      if (!t.spec().hard_inequalities) {
        for (int i = 0; i < t.m_in(); ++i) {
          C(row + i, n + slack + i) = -1.0;
          H(n + slack + i, n + slack + i) = t.weight;
        }
        slack += t.m_in();
      }
      row += t.m_in();
    }
    C.block(row, 0, C_hi.rows(), n) = C_hi;
    ub.segment(row, C_hi.rows()) = d_hi;
    const IpoptQpResult ref = SolveWithIpopt(H, g, A, b, C, lb, ub, 1e-12);
    if (!ref.ok && ok != nullptr) *ok = false;
    x = ref.x.head(n);
    for (int id : ids) {  // inherit equalities and inequalities with their slacks
      const HqpTask& t = hqp.task(id);
      Aeq_hi.conservativeResize(Aeq_hi.rows() + t.m_eq(), n);
      Aeq_hi.bottomRows(t.m_eq()) = t.A();
      const Eigen::VectorXd cx = t.C() * x;
      Eigen::VectorXd bound = t.d();
      if (!t.spec().hard_inequalities) bound = bound.cwiseMax(cx);
      C_hi.conservativeResize(C_hi.rows() + t.m_in(), n);
      C_hi.bottomRows(t.m_in()) = t.C();
      d_hi.conservativeResize(d_hi.size() + t.m_in());
      d_hi.tail(t.m_in()) = bound + Eigen::VectorXd::Constant(t.m_in(), 1e-9);
    }
  }
  return x;
}

}  // namespace alma::wbc::test
