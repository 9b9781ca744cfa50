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
// A request whose structure is that of the last solve -- the same options among those Ipopt's AlgorithmBuilder
// reads only when it builds the algorithm (BUILD_OPTIONS), and the same pattern of fixed variables, equality rows
// and finite bounds -- is solved by ReOptimizeTNLP: the algorithm objects (and MUMPS's instance) of the last solve
// are kept, everything the TNLP gives (spaces, bounds, scaling, start point) is read again, as OptimizeTNLP
// reads it, so the solve is the one a fresh process makes (tests/test_persistent.py compares them bit for bit).
// Any other request, and the first after a solve that ended in an exception or an error outside the algorithm,
// gets OptimizeTNLP (objects built anew).  With ROBOCOP_SERVER_TRACE naming a file, each request appends a line
// to it before the reply: "optimize" or "reoptimize", the CPU seconds of the request (from its header to the
// reply) and of the (Re)OptimizeTNLP call in it.
//
// Reply:  u32 magic 'RBCA', i32 application status, i32 solver return (-1: no solution reported),
//   i32 iterations, f64 objective, u64 length of Ipopt's output, that output, then (when solver return >= 0)
//   f64 x[n], duals[m], zl[n], zu[n].
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <string>
#include <set>
#include <vector>
#include <malloc.h>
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

// Options that AlgorithmBuilder::BuildIpoptObjects/BuildBasicAlgorithm (IpAlgBuilder.cpp) and
// IpoptApplication::Initialize/OptimizeNLP read only when the algorithm is built: which objects exist.  Every
// other option is read again by the objects' Initialize at each (re)optimisation.  Also with the prefix "resto.".
const std::set<std::string> BUILD_OPTIONS = {
   "fixed_mu_oracle", "hessian_approximation", "inexact_algorithm", "limited_memory_aug_solver",
   "limited_memory_max_history", "limited_memory_update_type", "line_search_method", "linear_solver",
   "linear_system_scaling", "mehrotra_algorithm", "mu_oracle", "mu_strategy", "nlp_scaling_method",
   "replace_bounds", "wsmp_iterative"};

// The next token of an options text as Ipopt's OptionsList::readnexttoken reads it (whitespace separated,
// '#' to the end of the line a comment, "..." a token with spaces); false at the end.
bool next_token(const std::string& text, size_t& at, std::string& token)
{
   token.clear();
   while (at < text.size() && (std::isspace(static_cast<unsigned char>(text[at])) || text[at] == '#'))
   {
      if (text[at] == '#')
         while (at < text.size() && text[at] != '\n')
            at++;
      else
         at++;
   }
   if (at >= text.size())
      return false;
   bool quoted = text[at] == '"';
   if (quoted)
      at++;
   while (at < text.size() && (quoted || !std::isspace(static_cast<unsigned char>(text[at]))))
   {
      if (quoted && text[at] == '"')
      {
         at++;
         break;
      }
      token += static_cast<char>(std::tolower(static_cast<unsigned char>(text[at])));
      at++;
   }
   return true;
}

// The build-time options an options text sets, as "name value;" in the text's order.
std::string build_options(const std::string& text)
{
   std::string key, name, value;
   size_t at = 0;
   while (next_token(text, at, name) && next_token(text, at, value))
   {
      std::string base = name.compare(0, 6, "resto.") == 0 ? name.substr(6) : name;
      if (BUILD_OPTIONS.count(base))
         key += name + " " + value + ";";
   }
   return key;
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

// Per variable and then per row, which bounds are finite (as TNLPAdapter tells them, with the options'
// nlp_lower_bound_inf and nlp_upper_bound_inf) and whether they are equal: what decides the dimensions of
// Ipopt's spaces (TNLPAdapter::GetSpaces), with the fixed variables removed as parameters.
std::vector<char> bound_pattern(ServerTNLP& tnlp, OptionsList& options)
{
   ASL_pfgh* asl = tnlp.AmplSolverObject();
   const int n = n_var, m = n_con;
   double lower_inf = -1e19, upper_inf = 1e19;
   options.GetNumericValue("nlp_lower_bound_inf", lower_inf, "");
   options.GetNumericValue("nlp_upper_bound_inf", upper_inf, "");
   std::vector<char> pattern(static_cast<size_t>(n + m));
   for (int i = 0; i < n + m; i++)
   {
      double lo = i < n ? LUv[2 * i] : LUrhs[2 * (i - n)], up = i < n ? LUv[2 * i + 1] : LUrhs[2 * (i - n) + 1];
      pattern[i] = static_cast<char>((lo > lower_inf) | (up < upper_inf) << 1 | (lo == up) << 2);
   }
   return pattern;
}

// What decides whether a request may keep the last solve's algorithm objects (the file's header comment).
struct Structure
{
   std::string options;      // build_options of the options text
   std::vector<char> bounds;  // bound_pattern
   bool operator==(const Structure& other) const
   {
      return options == other.options && bounds == other.bounds;
   }
};

// Whether a solve that ended so leaves objects another solve may start from: the algorithm's own ends (also its
// failures: those are steps that failed, not objects left half made).  Not after an exception, an invalid option
// or problem, a NaN at the start, no memory.
bool objects_reusable(ApplicationReturnStatus status)
{
   switch (status)
   {
      case Solve_Succeeded: case Solved_To_Acceptable_Level: case Infeasible_Problem_Detected:
      case Search_Direction_Becomes_Too_Small: case Diverging_Iterates: case User_Requested_Stop:
      case Feasible_Point_Found: case Maximum_Iterations_Exceeded: case Restoration_Failed:
      case Maximum_CpuTime_Exceeded:
         return true;
      default:
         return false;
   }
}

// The process's CPU seconds (user and system), for the trace.
double cpu_seconds()
{
   timespec t;
   clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
   return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// What one request leaves for the next: the structure of the last solve and whether its objects may be kept;
// with a trace, where this request's CPU time went.
struct Session
{
   Structure last;
   bool reusable = false;
   bool reoptimised = false;
   std::FILE* trace = NULL;  // ROBOCOP_SERVER_TRACE: per request "optimize|reoptimize CPU_REQUEST CPU_SOLVE"
   double began = 0.0, in_solve = 0.0;
};

// Solve one request whose values are in place: the options text read, then ReOptimizeTNLP when the structure is
// the last solve's and its objects may be kept, OptimizeTNLP otherwise.
ApplicationReturnStatus solve(IpoptApplication& app, ServerTNLP& tnlp, const std::string& text, Session& session,
                              int& iterations)
{
   tnlp.solved = false;
   tnlp.objective = NAN;
   app.Options()->clear();
   std::istringstream options(text);
   ApplicationReturnStatus status = app.Initialize(options);
   session.reoptimised = false;
   if (status != Solve_Succeeded)
   {
      session.reusable = false;
      return status;
   }
   Structure now = {build_options(text), bound_pattern(tnlp, *app.Options())};
   session.reoptimised = session.reusable && now == session.last;
   double start = session.trace ? cpu_seconds() : 0.0;
   SmartPtr<TNLP> base = &tnlp;
   status = session.reoptimised ? app.ReOptimizeTNLP(base) : app.OptimizeTNLP(base);
   if (session.trace)
      session.in_solve = cpu_seconds() - start;
   session.reusable = objects_reusable(status);
   session.last.options.swap(now.options);
   session.last.bounds.swap(now.bounds);
   SmartPtr<SolveStatistics> stats = app.Statistics();
   if (IsValid(stats))
      iterations = stats->IterationCount();
   return status;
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
   // Keep the memory a solve frees for the next one: without this glibc gives the top of the heap back after
   // each solve (and MUMPS's larger work arrays are fresh mappings), and the next solve takes it again page by
   // page (brk, page faults: ~5 % of a small re-solve).  32 MB is the largest threshold glibc takes.
   mallopt(M_MMAP_THRESHOLD, 32 << 20);
   mallopt(M_TRIM_THRESHOLD, 256 << 20);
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
   Session session;
   const char* trace_path = getenv("ROBOCOP_SERVER_TRACE");  // (ASL's getenv: asl.h defines it so)
   session.trace = trace_path && *trace_path ? std::fopen(trace_path, "a") : NULL;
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
      if (session.trace)
         session.began = cpu_seconds();
      std::string text(static_cast<size_t>(length), '\0');
      uint32_t flags;
      if (!read_all(0, &text[0], text.size()) || !read_all(0, &flags, sizeof flags) || !read_values(*tnlp, flags))
         return 4;
      log.str("");
      int iterations = -1;
      ApplicationReturnStatus status = solve(*app, *tnlp, text, session, iterations);
      if (session.trace)  // before the reply: whoever reads the reply finds the line
      {
         fprintf(session.trace, "%s %.6f %.6f\n", session.reoptimised ? "reoptimize" : "optimize",
                 cpu_seconds() - session.began, session.in_solve);
         std::fflush(session.trace);
      }
      if (!reply(out, *tnlp, static_cast<int>(status), iterations, log.str()))
         return 5;
   }
}
