// pyomo-robocop: a persistent Ipopt AMPL driver ("the server").
//
//   robocop-ipopt-server MODEL.nl RESULT_FD
//
// Reads MODEL.nl once through the AMPL Solver Library (Ipopt's AmplTNLP, as the ipopt executable does), then
// solves it again and again: each request on stdin brings Ipopt's options and new *values* -- the start point,
// the variable and row bounds, the dual start and the bound multipliers' start -- and each reply on RESULT_FD
// carries the status, the iteration count, the objective and the solution (x, row duals, bound multipliers).
// The structure of the model (its expressions) never changes: a model whose structure changes gets a new
// server (pyomo_robocop/solve/server.py).  Ipopt's own output of a solve travels with its reply; what ASL
// prints itself goes to stdout/stderr (the caller points them at a file), flushed before every reply.
//
// Signs and conventions are those of the .nl and .sol files, so the caller exchanges exactly what it would
// write to and read from those files: the dual start is the .nl "d" segment (AMPL's sign: Ipopt's
// lambda = -sign * pi0, sign = -1 for maximisation), the bound multipliers the suffixes ipopt_zL_in/_out and
// ipopt_zU_in/_out, the duals returned those of the .sol file.  A NaN in the start point or the dual start means
// "no value" (as an entry missing from the .nl's "x"/"d" segments); a NaN bound multiplier means "no value".
//
// Request (native byte order):  u32 magic 'RBCQ', u32 kind (1 solve, 2 quit), u64 length of the options text,
//   the options text (as an Ipopt options file), u32 flags (1: dual start, 2: zL start, 4: zU start),
//   f64 x0[n], xl[n], xu[n], gl[m], gu[m], then pi0[m], zl[n], zu[n] as the flags say.
// Reply:  u32 magic 'RBCA', i32 application status, i32 solver return (-1: no solution reported),
//   i32 iterations, f64 objective, u64 length of Ipopt's output, that output, then (when solver return >= 0)
//   f64 x[n], duals[m], zl[n], zu[n].
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "AmplTNLP.hpp"
#include "IpIpoptApplication.hpp"
#include "IpJournalist.hpp"
#include "IpSolveStatistics.hpp"

#include "asl_pfgh.h"

namespace
{
const uint32_t REQUEST_MAGIC = 0x51434252u;  // "RBCQ"
const uint32_t REPLY_MAGIC = 0x41434252u;    // "RBCA"

bool read_all(int fd, void* buf, size_t size)
{
   char* p = static_cast<char*>(buf);
   while (size > 0)
   {
      ssize_t got = read(fd, p, size);
      if (got <= 0)
         return false;
      p += got;
      size -= static_cast<size_t>(got);
   }
   return true;
}

bool write_all(int fd, const void* buf, size_t size)
{
   const char* p = static_cast<const char*>(buf);
   while (size > 0)
   {
      ssize_t put = write(fd, p, size);
      if (put <= 0)
         return false;
      p += put;
      size -= static_cast<size_t>(put);
   }
   return true;
}
}  // namespace

namespace Ipopt
{
// AmplTNLP whose bounds, start point and multipliers' start come from the request, and whose solution is kept
// for the reply instead of being written to a .sol file.
class ServerTNLP : public AmplTNLP
{
public:
   using AmplTNLP::AmplTNLP;

   std::vector<double> zl_in, zu_in;  // empty: no value given (Ipopt's default 1.0)
   bool solved = false;
   int solver_return = -1;
   double objective = NAN;
   std::vector<double> x, duals, zl, zu;

   // AmplTNLP's obj_sign_ (private there), computed as it computes it: -1 when objtype[0] is nonzero -- also
   // for a file without objectives, whose objtype[0] ASL leaves nonzero (the .sol route's signs then follow)
   double sign()
   {
      ASL_pfgh* asl = AmplSolverObject();
      return objtype[0] != 0 ? -1.0 : 1.0;
   }

   virtual bool get_starting_point(Index n, bool init_x, Number* x0, bool init_z, Number* z_L, Number* z_U,
                                   Index m, bool init_lambda, Number* lambda)
   {
      if (!AmplTNLP::get_starting_point(n, init_x, x0, false, z_L, z_U, m, init_lambda, lambda))
         return false;
      if (init_z)
      {
         double s = sign();
         for (Index i = 0; i < n; i++)
         {
            double lo = zl_in.empty() ? NAN : zl_in[i], up = zu_in.empty() ? NAN : zu_in[i];
            z_L[i] = std::isnan(lo) ? 1.0 : s * lo;
            z_U[i] = std::isnan(up) ? 1.0 : -s * up;
         }
      }
      return true;
   }

   virtual void finalize_solution(SolverReturn status, Index n, const Number* xs, const Number* z_L,
                                  const Number* z_U, Index m, const Number* g, const Number* lambda,
                                  Number obj_value, const IpoptData* ip_data, IpoptCalculatedQuantities* ip_cq)
   {
      // the .sol file's conventions (AmplTNLP::finalize_solution)
      double s = sign();
      x.assign(xs, xs + n);
      zl.resize(n);
      zu.resize(n);
      duals.resize(m);
      for (Index i = 0; i < n; i++)
      {
         zl[i] = s * z_L[i];
         zu[i] = -s * z_U[i];
      }
      for (Index i = 0; i < m; i++)
         duals[i] = -s * lambda[i];
      objective = obj_value;
      solver_return = static_cast<int>(status);
      solved = true;
   }
};
}  // namespace Ipopt

using namespace Ipopt;

namespace
{
// Put a request's values into the ASL arrays AmplTNLP reads them from; false on a short read.
bool read_values(ServerTNLP& tnlp, uint32_t flags)
{
   ASL_pfgh* asl = tnlp.AmplSolverObject();
   const int n = n_var, m = n_con;
   std::vector<double> buf(static_cast<size_t>(3 * n + 2 * m));
   if (!read_all(0, buf.data(), buf.size() * sizeof(double)))
      return false;
   const double *x0 = buf.data(), *xl = x0 + n, *xu = xl + n, *gl = xu + n, *gu = gl + m;
   for (int i = 0; i < n; i++)
   {
      havex0[i] = !std::isnan(x0[i]);
      X0[i] = havex0[i] ? x0[i] : 0.0;
      LUv[2 * i] = xl[i];
      LUv[2 * i + 1] = xu[i];
   }
   for (int i = 0; i < m; i++)
   {
      LUrhs[2 * i] = gl[i];
      LUrhs[2 * i + 1] = gu[i];
   }
   std::vector<double> pi(static_cast<size_t>(m), NAN);
   if ((flags & 1) && !read_all(0, pi.data(), pi.size() * sizeof(double)))
      return false;
   for (int i = 0; i < m; i++)
   {
      havepi0[i] = !std::isnan(pi[i]);
      pi0[i] = havepi0[i] ? pi[i] : 0.0;
   }
   tnlp.zl_in.clear();
   tnlp.zu_in.clear();
   if (flags & 2)
   {
      tnlp.zl_in.resize(static_cast<size_t>(n));
      if (!read_all(0, tnlp.zl_in.data(), tnlp.zl_in.size() * sizeof(double)))
         return false;
   }
   if (flags & 4)
   {
      tnlp.zu_in.resize(static_cast<size_t>(n));
      if (!read_all(0, tnlp.zu_in.data(), tnlp.zu_in.size() * sizeof(double)))
         return false;
   }
   return true;
}

bool reply(int fd, ServerTNLP& tnlp, int app_status, int iterations, const std::string& log)
{
   uint32_t magic = REPLY_MAGIC;
   int32_t head[3] = {app_status, tnlp.solved ? tnlp.solver_return : -1, iterations};
   double objective = tnlp.objective;
   uint64_t length = log.size();
   std::fflush(stdout);
   std::fflush(stderr);
   if (!write_all(fd, &magic, sizeof magic) || !write_all(fd, head, sizeof head) ||
       !write_all(fd, &objective, sizeof objective) || !write_all(fd, &length, sizeof length) ||
       !write_all(fd, log.data(), log.size()))
      return false;
   if (!tnlp.solved)
      return true;
   return write_all(fd, tnlp.x.data(), tnlp.x.size() * sizeof(double)) &&
          write_all(fd, tnlp.duals.data(), tnlp.duals.size() * sizeof(double)) &&
          write_all(fd, tnlp.zl.data(), tnlp.zl.size() * sizeof(double)) &&
          write_all(fd, tnlp.zu.data(), tnlp.zu.size() * sizeof(double));
}
}  // namespace

int main(int argc, char** argv)
{
   if (argc != 3)
   {
      std::fputs("usage: robocop-ipopt-server MODEL.nl RESULT_FD\n", stderr);
      return 2;
   }
   const int out = std::atoi(argv[2]);
   SmartPtr<IpoptApplication> app = IpoptApplicationFactory();
   app->RethrowNonIpoptException(false);
   if (app->Initialize("") != Solve_Succeeded)
      return 3;
   // Ipopt's console output goes into this buffer, sent with each reply (what ASL itself prints goes to
   // stdout/stderr, which the caller points at a file)
   std::ostringstream log;
   app->Jnlst()->DeleteAllJournals();
   SmartPtr<StreamJournal> console = new StreamJournal("console", J_ITERSUMMARY);
   console->SetOutputStream(&log);
   app->Jnlst()->AddJournal(GetRawPtr(console));
   SmartPtr<AmplSuffixHandler> suffixes = new AmplSuffixHandler();
   char* args[] = {argv[0], argv[1], const_cast<char*>("-AMPL"), NULL};
   char** argp = args;
   SmartPtr<ServerTNLP> tnlp = new ServerTNLP(ConstPtr(app->Jnlst()), app->Options(), argp, suffixes);
   SmartPtr<TNLP> base = GetRawPtr(tnlp);
   std::fflush(stdout);
   for (;;)
   {
      uint32_t head[2];
      uint64_t length;
      if (!read_all(0, head, sizeof head))
         return 0;  // the caller closed the pipe: stop quietly
      if (head[0] != REQUEST_MAGIC)
         return 4;
      if (head[1] == 2)
         return 0;
      if (!read_all(0, &length, sizeof length))
         return 4;
      std::string text(static_cast<size_t>(length), '\0');
      uint32_t flags;
      if (!read_all(0, &text[0], text.size()) || !read_all(0, &flags, sizeof flags) || !read_values(*tnlp, flags))
         return 4;
      tnlp->solved = false;
      tnlp->objective = NAN;
      app->Options()->clear();
      std::istringstream options(text);
      log.str("");
      ApplicationReturnStatus status = app->Initialize(options);
      int iterations = -1;
      if (status == Solve_Succeeded)
      {
         status = app->OptimizeTNLP(base);
         SmartPtr<SolveStatistics> stats = app->Statistics();
         if (IsValid(stats))
            iterations = stats->IterationCount();
      }
      if (!reply(out, *tnlp, static_cast<int>(status), iterations, log.str()))
         return 5;
   }
}
