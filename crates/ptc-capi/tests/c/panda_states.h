/* The Panda states the C and C++ programs evaluate the controllers of panda-obstacle at (the Rust
   test uses the same), with its start and goal poses. */
#include <math.h>

static const double panda_q0[7] = {-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785};
static const double panda_goal[7] = {0.9, 0.2, 0.1, -1.9, 0.1, 2.2, 0.6};

/* The Panda states (the Rust test uses the same): along the straight line from q0 to the goal,
   perturbed, some with joint 4 near its limit, t from 0 to 2.47 s (before and after the switch
   at 1.9 s and tau = 2 s). */
#define PANDA_STATES 20
static void panda_state(int k, double *t, double q[7], double dq[7]) {
  *t = 0.13 * k;
  for (int i = 0; i < 7; i++) {
    double s = k / 19.0;
    q[i] = panda_q0[i] + s * (panda_goal[i] - panda_q0[i]) + 0.01 * ((k + i) % 3 - 1);
    dq[i] = 0.2 * sin(0.7 * k + i);
  }
  if (k % 5 == 4) q[3] = -0.15 + 0.01 * (k / 5); /* near joint 4's upper limit, -0.0698 rad */
}
