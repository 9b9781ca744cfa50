/* pyomo-robocop: the AMPL imported function robocop_delta(tick), the relaxation
 * value that follows Ipopt's barrier parameter inside one run.
 *
 * It returns the double robocop_delta_value that the ipopt executable built by
 * scripts/provision_ipopt.sh publishes (robocop_tnlp.hpp: that driver applies
 * PyRoboCOP's compladapt = 1 rule at the reference's evaluation events, its
 * parameters coming from the environment variable ROBOCOP_DELTA_RULE).  tick
 * is a variable pinned to 0: it only keeps Pyomo's writer from folding the call
 * into a constant; the derivatives are 0 (the value is a constant of each
 * evaluation, as in the reference).
 *
 * In a process without that variable (another executable, or Pyomo evaluating
 * the expression in Python), or without a configured rule, the call fails:
 * ASL reports the message; callers that ignore it (Pyomo does) get NaN.
 */
#include <dlfcn.h>
#include <math.h>
#include <stddef.h>

/* plain C library calls, not funcadd.h's redirections through AmplExports */
#define No_AE_redefs
#include "funcadd.h"

static real robocop_delta(arglist *al)
{
    static const double *published = NULL;
    static int looked_up = 0;
    int i;

    if (!looked_up) {
        published = (const double *)dlsym(RTLD_DEFAULT, "robocop_delta_value");
        looked_up = 1;
    }
    if (published == NULL) {
        al->Errmsg = "robocop_delta: this process does not publish a relaxation value (needs the ipopt "
                     "executable built by pyomo-robocop's scripts/provision_ipopt.sh)";
        return NAN;
    }
    if (isnan(*published)) {
        al->Errmsg = "robocop_delta: no rule configured (the environment variable ROBOCOP_DELTA_RULE is unset)";
        return NAN;
    }
    if (al->derivs)
        for (i = 0; i < al->nr; i++)
            al->derivs[i] = 0.0;
    if (al->hes)
        for (i = 0; i < al->nr * (al->nr + 1) / 2; i++)
            al->hes[i] = 0.0;
    return *published;
}

void funcadd(AmplExports *ae)
{
    (*ae->Addfunc)("robocop_delta", (rfunc)robocop_delta, FUNCADD_REAL_VALUED, 1, NULL, ae);
}
