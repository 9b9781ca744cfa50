// pyomo-robocop: the AMPL driver's TNLP, with a relaxation value that follows
// Ipopt's barrier parameter inside one run (PyRoboCOP's compladapt = 1).
//
// Included first into a copy of Ipopt's ampl_ipopt.cpp whose one
// "new AmplTNLP(" the provisioning script turns into "new RobocopAmplTNLP(".
// Without the environment variable ROBOCOP_DELTA_RULE this TNLP is AmplTNLP.
// With ROBOCOP_DELTA_RULE="scale floor start mu0 on_objective":
//
//   * the intermediate callback stores Ipopt's barrier parameter mu;
//   * every constraint, Jacobian and Hessian evaluation (and, if on_objective
//     is 1, every objective-value evaluation) first sets
//         delta <- scale * max(floor, min(delta, mu)),
//     delta starting at `start`, mu at `mu0` before the first callback --
//     the reference's rule, applied at the same events as its callbacks;
//   * the value is published in the exported double robocop_delta_value,
//     which the AMPL function robocop_delta() of robocop_asl.so returns, so
//     the .nl rows and objective see it;
//   * whenever delta changed since ASL last evaluated at the current point,
//     the evaluation is passed on as one at a new point, so ASL recomputes
//     its values with the current delta;
//   * with ROBOCOP_DELTA_LOG naming a file, each change is appended to it as
//     "iteration mu delta".
#ifndef ROBOCOP_TNLP_HPP
#define ROBOCOP_TNLP_HPP

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "AmplTNLP.hpp"

extern "C" {
// the relaxation value of the last update; NaN while no rule is configured
double robocop_delta_value = NAN;
// mu and iteration number of the last intermediate callback; -1 before the first
double robocop_ipopt_mu = -1.0;
int robocop_ipopt_iter = -1;
}

namespace Ipopt
{
class RobocopAmplTNLP : public AmplTNLP
{
public:
   using AmplTNLP::AmplTNLP;

   virtual bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value)
   {
      return AmplTNLP::eval_f(n, x, sync(new_x, on_objective_), obj_value);
   }

   virtual bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f)
   {
      return AmplTNLP::eval_grad_f(n, x, sync(new_x, false), grad_f);
   }

   virtual bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g)
   {
      return AmplTNLP::eval_g(n, x, sync(new_x, true), m, g);
   }

   virtual bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow,
                           Index* jCol, Number* values)
   {
      if (values)
         new_x = sync(new_x, true);
      return AmplTNLP::eval_jac_g(n, x, new_x, m, nele_jac, iRow, jCol, values);
   }

   virtual bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m, const Number* lambda,
                       bool new_lambda, Index nele_hess, Index* iRow, Index* jCol, Number* values)
   {
      if (values)
         new_x = sync(new_x, true);
      return AmplTNLP::eval_h(n, x, new_x, obj_factor, m, lambda, new_lambda, nele_hess, iRow, jCol, values);
   }

   virtual bool intermediate_callback(AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                                      Number inf_du, Number mu, Number d_norm, Number regularization_size,
                                      Number alpha_du, Number alpha_pr, Index ls_trials,
                                      const IpoptData* ip_data, IpoptCalculatedQuantities* ip_cq)
   {
      robocop_ipopt_mu = mu;
      robocop_ipopt_iter = iter;
      return AmplTNLP::intermediate_callback(mode, iter, obj_value, inf_pr, inf_du, mu, d_norm,
                                             regularization_size, alpha_du, alpha_pr, ls_trials, ip_data,
                                             ip_cq);
   }

private:
   bool configured_ = false;
   bool active_ = false;
   bool on_objective_ = false;
   bool logged_ = false;
   double scale_ = 1.0, floor_ = 0.0, mu0_ = 0.1;
   double evaluated_with_ = NAN;  // delta when ASL last got the current point
   std::FILE* log_ = NULL;

   void configure()
   {
      configured_ = true;
      const char* rule = std::getenv("ROBOCOP_DELTA_RULE");
      double start = 1.0;
      int on_objective = 0;
      if (!rule || !*rule)
         return;
      if (std::sscanf(rule, "%lf %lf %lf %lf %d", &scale_, &floor_, &start, &mu0_, &on_objective) != 5 ||
          !(scale_ > 0) || !(floor_ >= 0) || !(start >= 0) || !(mu0_ > 0))
      {
         // on stdout, where Ipopt's own messages go (the caller reads that log)
         std::printf("\nERROR: ROBOCOP_DELTA_RULE=\"%s\" is not \"scale floor start mu0 on_objective\" "
                     "with scale > 0, floor >= 0, start >= 0, mu0 > 0\n", rule);
         std::fflush(stdout);
         std::exit(2);
      }
      active_ = true;
      on_objective_ = on_objective != 0;
      robocop_delta_value = start;
      const char* path = std::getenv("ROBOCOP_DELTA_LOG");
      if (path && *path)
         log_ = std::fopen(path, "a");
   }

   // Apply the rule if this evaluation is an update event; return the new_x to pass on.
   bool sync(bool new_x, bool event)
   {
      if (!configured_)
         configure();
      if (!active_)
         return new_x;
      if (event)
      {
         double mu = robocop_ipopt_mu < 0 ? mu0_ : robocop_ipopt_mu;
         double value = scale_ * std::fmax(floor_, std::fmin(robocop_delta_value, mu));
         if (log_ && (value != robocop_delta_value || !logged_))
         {
            logged_ = true;
            std::fprintf(log_, "%d %.17g %.17g\n", robocop_ipopt_iter, mu, value);
            std::fflush(log_);
         }
         robocop_delta_value = value;
      }
      if (new_x || robocop_delta_value != evaluated_with_)
      {
         evaluated_with_ = robocop_delta_value;
         return true;
      }
      return false;
   }
};
}  // namespace Ipopt

#endif
