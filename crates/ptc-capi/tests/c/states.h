/* The states the C and C++ programs evaluate the controller at (the Rust test uses the same). */
#define PTC_TEST_STATES 50
static void ptc_test_state(int k, double *t, double q[2], double dq[2]) {
  *t = 0.41 * k; /* 0 .. 20.09 s: before and after the switch at 19 s, and past tau */
  q[0] = 0.03 * k - 0.2;
  q[1] = 0.001 * (k % 7) - 0.003;
  dq[0] = 0.05 - 0.002 * k;
  dq[1] = 0.0005 * (k % 5);
}
