// A computed-torque controller of two_puma's arms, written against the generated C interface as
// a C++ (ros2_control, whole-body) controller would be: every cycle it evaluates H, C and G and
// commands tau = H qdd* + C + G for the arm joints, while the platform rides its suspension on
// the paper's road. The plant is the same model, integrated with RK4 from forward dynamics.
//
//   computed_torque            the control loop at 1 kHz: prints the tracking error over 2 s
//   computed_torque check      reads states (q, qd, road, road_rate per line) from standard input
//                              and prints H, C and G of each, for comparison with golden data

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "two_puma.h"

namespace {

constexpr int N = TWO_PUMA_DOF;
constexpr int R = TWO_PUMA_CORNERS;

// Every C call returns TWO_PUMA_OK; anything else is a bug of this program (a null pointer).
void check(int32_t status, const char *what) {
    if (status != TWO_PUMA_OK) {
        std::fprintf(stderr, "%s failed with %d\n", what, static_cast<int>(status));
        std::exit(2);
    }
}

// The paper's road (Table 1) under each corner at time t, and its rate.
void road(double t, double h[R], double hd[R]) {
    const double amplitude[R] = {0.09, 0.08, 0.12, 0.16};
    const double side[R] = {1.0, 1.0, -1.0, -1.0};
    const double k = 2.0 * M_PI / 0.6, v = 2.0;
    for (int i = 0; i < R; ++i) {
        h[i] = amplitude[i] * std::sin(k * (v * t + side[i]));
        hd[i] = amplitude[i] * k * v * std::cos(k * (v * t + side[i]));
    }
}

// The arm joints' reference: q2 = 0.15 sin 8t, q3 = 0.2 sin 4t for both arms (the paper's
// section 9), with its rates and accelerations.
void reference(double t, double q[N], double qd[N], double qdd[N]) {
    for (int i = 0; i < N; ++i) q[i] = qd[i] = qdd[i] = 0.0;
    for (int arm : {6, 9}) {
        q[arm + 1] = 0.15 * std::sin(8 * t);
        qd[arm + 1] = 1.2 * std::cos(8 * t);
        qdd[arm + 1] = -9.6 * std::sin(8 * t);
        q[arm + 2] = 0.2 * std::sin(4 * t);
        qd[arm + 2] = 0.8 * std::cos(4 * t);
        qdd[arm + 2] = -3.2 * std::sin(4 * t);
    }
}

// Solves the 6 x 6 system a x = b in place (Gaussian elimination with partial pivoting).
void solve6(double a[6][6], double b[6]) {
    for (int k = 0; k < 6; ++k) {
        int pivot = k;
        for (int i = k + 1; i < 6; ++i) {
            if (std::fabs(a[i][k]) > std::fabs(a[pivot][k])) pivot = i;
        }
        for (int j = 0; j < 6; ++j) std::swap(a[k][j], a[pivot][j]);
        std::swap(b[k], b[pivot]);
        for (int i = k + 1; i < 6; ++i) {
            const double f = a[i][k] / a[k][k];
            for (int j = k; j < 6; ++j) a[i][j] -= f * a[k][j];
            b[i] -= f * b[k];
        }
    }
    for (int k = 5; k >= 0; --k) {
        for (int j = k + 1; j < 6; ++j) b[k] -= a[k][j] * b[j];
        b[k] /= a[k][k];
    }
}

// The arm torques of the computed-torque law on a floating platform: the arms' wanted
// accelerations a* = qdd_ref + Kp e + Kd e', the platform's acceleration from its own rows
// (no force on it: H_bb qdd_b = -C_b - G_b - H_ba a*), then tau_a = H_ab qdd_b + H_aa a* + C_a + G_a.
void control(const two_puma_params &p, double t, const double q[N], const double qd[N],
             double tau[N]) {
    double q_ref[N], qd_ref[N], qdd_ref[N], h_road[R], hd_road[R];
    reference(t, q_ref, qd_ref, qdd_ref);
    road(t, h_road, hd_road);
    double h[N * N], c[N], g[N];
    check(two_puma_dynamics_terms(&p, q, qd, h_road, hd_road, h, c, g), "dynamics_terms");
    double qdd[N];
    for (int i = 6; i < N; ++i) {
        qdd[i] = qdd_ref[i] + 400.0 * (q_ref[i] - q[i]) + 40.0 * (qd_ref[i] - qd[i]);
    }
    double hbb[6][6], rhs[6];
    for (int i = 0; i < 6; ++i) {
        rhs[i] = -c[i] - g[i];
        for (int j = 0; j < 6; ++j) hbb[i][j] = h[i * N + j];
        for (int j = 6; j < N; ++j) rhs[i] -= h[i * N + j] * qdd[j];
    }
    solve6(hbb, rhs);
    for (int i = 0; i < 6; ++i) qdd[i] = rhs[i];
    for (int i = 0; i < N; ++i) {
        tau[i] = 0.0;
        if (i < 6) continue;
        double s = c[i] + g[i];
        for (int j = 0; j < N; ++j) s += h[i * N + j] * qdd[j];
        tau[i] = s;
    }
}

// One RK4 step of the closed loop (the controller held over the step, as a real one is).
void step(const two_puma_params &p, double t, double dt, double q[N], double qd[N]) {
    double tau[N], h_road[R], hd_road[R];
    control(p, t, q, qd, tau);
    auto derivative = [&](double time, const double *x, const double *v, double *a) {
        road(time, h_road, hd_road);
        check(two_puma_forward_dynamics(&p, x, v, tau, h_road, hd_road, a), "forward_dynamics");
    };
    double k1q[N], k1v[N], k2q[N], k2v[N], k3q[N], k3v[N], k4q[N], k4v[N], xq[N], xv[N];
    for (int i = 0; i < N; ++i) k1q[i] = qd[i];
    derivative(t, q, qd, k1v);
    for (int i = 0; i < N; ++i) { xq[i] = q[i] + 0.5 * dt * k1q[i]; xv[i] = qd[i] + 0.5 * dt * k1v[i]; }
    for (int i = 0; i < N; ++i) k2q[i] = xv[i];
    derivative(t + 0.5 * dt, xq, xv, k2v);
    for (int i = 0; i < N; ++i) { xq[i] = q[i] + 0.5 * dt * k2q[i]; xv[i] = qd[i] + 0.5 * dt * k2v[i]; }
    for (int i = 0; i < N; ++i) k3q[i] = xv[i];
    derivative(t + 0.5 * dt, xq, xv, k3v);
    for (int i = 0; i < N; ++i) { xq[i] = q[i] + dt * k3q[i]; xv[i] = qd[i] + dt * k3v[i]; }
    for (int i = 0; i < N; ++i) k4q[i] = xv[i];
    derivative(t + dt, xq, xv, k4v);
    for (int i = 0; i < N; ++i) {
        q[i] += dt / 6.0 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]);
        qd[i] += dt / 6.0 * (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]);
    }
}

int run_loop(const two_puma_params &p) {
    double q[N] = {0.0}, qd[N] = {0.0};
    q[2] = 0.55;  // near the static equilibrium of the platform
    qd[0] = 2.0;  // driving at the paper's speed
    double q_ref[N], qd_ref[N], qdd_ref[N];
    reference(0.0, q_ref, qd_ref, qdd_ref);
    for (int i = 6; i < N; ++i) { q[i] = q_ref[i]; qd[i] = qd_ref[i]; }
    const double dt = 1e-3;
    double worst = 0.0;
    for (int k = 0; k < 2000; ++k) {
        step(p, k * dt, dt, q, qd);
        reference((k + 1) * dt, q_ref, qd_ref, qdd_ref);
        for (int i = 6; i < N; ++i) worst = std::fmax(worst, std::fabs(q[i] - q_ref[i]));
    }
    std::printf("tracking error over 2 s: %.3e rad (platform pitch at the end %.4f rad)\n",
                worst, q[5]);
    // The torque is held over each millisecond, as a real controller's is: the error left is
    // that hold's, a millirad with these gains (the law itself cancels the dynamics exactly).
    return worst < 5e-3 ? 0 : 1;
}

// For each line of standard input (q, qd, road, road_rate: N + N + R + R numbers), one line of
// H (row-major), C and G.
int run_check(const two_puma_params &p) {
    std::vector<double> x(2 * N + 2 * R);
    while (true) {
        for (double &v : x) {
            if (!(std::cin >> v)) return 0;
        }
        const double *q = x.data(), *qd = q + N, *h_road = qd + N, *hd_road = h_road + R;
        double h[N * N], c[N], g[N];
        check(two_puma_mass_matrix(&p, q, h), "mass_matrix");
        check(two_puma_velocity_terms(&p, q, qd, hd_road, c), "velocity_terms");
        check(two_puma_gravity_terms(&p, q, h_road, g), "gravity_terms");
        for (double v : h) std::printf("%.17g ", v);
        for (double v : c) std::printf("%.17g ", v);
        for (double v : g) std::printf("%.17g ", v);
        std::printf("\n");
    }
}

}  // namespace

int main(int argc, char **argv) {
    two_puma_params p;
    check(two_puma_params_default(&p), "params_default");
    // A null pointer is refused, not dereferenced.
    if (two_puma_mass_matrix(&p, nullptr, nullptr) != TWO_PUMA_INVALID_POINTER) return 3;
    if (argc > 1 && std::string(argv[1]) == "check") return run_check(p);
    return run_loop(p);
}
