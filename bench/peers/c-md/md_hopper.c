/* The paper's MD hopper (SPEC section 3) as a plain single-file C program:
 * the reference for discflow's `md-hopper-flow` benchmark.
 *
 * N = 2048 discs of diameter 1 and mass 1 in the hopper of height L = 83,
 * angle 0.4325, a round obstacle of diameter 9.296 at H = 12, guard walls
 * x = +-L/2 above the top, spring eps / d^2 with normal damping b = 0.5 between
 * discs, the mirror-image law (2 eps / d^2, 2 b) against fixed objects,
 * gravity 1e-4, velocity Verlet. A disc with y < 0 goes to y + L, keeping x
 * and its velocity.
 *
 * Neighbours: a cell list of side >= 1 + skin builds a half Verlet list
 * (partners j > i within 1 + skin, skin 0.3), rebuilt when a disc has moved
 * half a skin since the last build or any disc was reinjected. At each build
 * every fixed object gets the short list of discs within half a skin of
 * touching it, so the other discs test no fixed object until the next build.
 *
 * Usage: md_hopper [WARMUP_TIME [TIMED_STEPS [REPEAT]]]
 *   warms up for WARMUP_TIME time units at dt = 0.1 (default 3000: the
 *   lattice collapses into a flowing pile), then times REPEAT runs of
 *   TIMED_STEPS steps at dt = 0.01 (default 3 x 20000), as
 *   `discflow bench --system md-hopper-flow --repeat 3 --threads 1` does.
 *   Prints particle-steps per second of each timed run.
 *
 * Build: cc -O3 -o md_hopper md_hopper.c -lm
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define N 2048
#define L 83.0
#define THETA 0.4325
#define OBST_D 9.296
#define OBST_H 12.0
#define GRAV 1e-4
#define K 1.0
#define B 0.5
#define SKIN 0.3
#define RC (1.0 + SKIN)
#define MAXNB 32
#define NSEG 4

static double x[N], y[N], vx[N], vy[N], ax[N], ay[N];
static double x0r[N], y0r[N]; /* positions at the last build */
static int nb_start[N + 1], nb[N * MAXNB];
static int near[NSEG + 1][N], near_n[NSEG + 1];
static long egress;

/* walls: two hopper segments, two guard walls from (+-L/2, L) upward */
static double sx0[NSEG], sy0[NSEG], sx1[NSEG], sy1[NSEG];

/* the cell list */
static int *cell_head, *cell_next;
static int ncx, ncy, ncell_cap;
static double gx0, gy0, gcell;

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double uniform(void) {
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return ((z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
static double normal(void) {
    return sqrt(-2.0 * log(uniform())) * cos(2.0 * M_PI * uniform());
}

/* centre-to-surface distance from (px, py) to wall w, and the unit normal */
static double wall_dist(int w, double px, double py, double *nx, double *ny) {
    double ex = sx1[w] - sx0[w], ey = sy1[w] - sy0[w];
    double t = ((px - sx0[w]) * ex + (py - sy0[w]) * ey) / (ex * ex + ey * ey);
    if (t < 0.0) t = 0.0;
    if (t > 1.0) t = 1.0;
    double dx = px - (sx0[w] + t * ex), dy = py - (sy0[w] + t * ey);
    double s = sqrt(dx * dx + dy * dy);
    *nx = dx / s;
    *ny = dy / s;
    return s;
}
static double obst_dist(double px, double py, double *nx, double *ny) {
    double dx = px, dy = py - OBST_H, r = sqrt(dx * dx + dy * dy);
    *nx = dx / r;
    *ny = dy / r;
    return r - 0.5 * OBST_D;
}
static double object_dist(int o, double px, double py, double *nx, double *ny) {
    return o < NSEG ? wall_dist(o, px, py, nx, ny) : obst_dist(px, py, nx, ny);
}

static void build(void) {
    double ymin = 0.0, ymax = 0.0;
    for (int i = 0; i < N; i++) {
        if (y[i] < ymin) ymin = y[i];
        if (y[i] > ymax) ymax = y[i];
    }
    gcell = RC;
    gx0 = -0.5 * L - 2.0;
    gy0 = ymin - 1.0;
    ncx = (int)((L + 4.0) / gcell) + 1;
    ncy = (int)((ymax - gy0 + 1.0) / gcell) + 1;
    if (ncx * ncy > ncell_cap) {
        ncell_cap = 2 * ncx * ncy;
        cell_head = realloc(cell_head, sizeof(int) * ncell_cap);
    }
    for (int c = 0; c < ncx * ncy; c++) cell_head[c] = -1;
    int *cell_of = malloc(sizeof(int) * N);
    for (int i = N - 1; i >= 0; i--) {
        int cx = (int)((x[i] - gx0) / gcell), cy = (int)((y[i] - gy0) / gcell);
        if (cx < 0) cx = 0;
        if (cx >= ncx) cx = ncx - 1;
        if (cy < 0) cy = 0;
        if (cy >= ncy) cy = ncy - 1;
        int c = cy * ncx + cx;
        cell_of[i] = c;
        cell_next[i] = cell_head[c];
        cell_head[c] = i;
    }
    int m = 0;
    for (int i = 0; i < N; i++) {
        nb_start[i] = m;
        int cx = cell_of[i] % ncx, cy = cell_of[i] / ncx;
        for (int ddy = -1; ddy <= 1; ddy++) {
            int yy = cy + ddy;
            if (yy < 0 || yy >= ncy) continue;
            for (int ddx = -1; ddx <= 1; ddx++) {
                int xx = cx + ddx;
                if (xx < 0 || xx >= ncx) continue;
                for (int j = cell_head[yy * ncx + xx]; j >= 0; j = cell_next[j]) {
                    if (j <= i) continue;
                    double dx = x[i] - x[j], dy = y[i] - y[j];
                    if (dx * dx + dy * dy < RC * RC) {
                        if (m >= N * MAXNB) {
                            fprintf(stderr, "neighbour list full\n");
                            exit(1);
                        }
                        nb[m++] = j;
                    }
                }
            }
        }
    }
    nb_start[N] = m;
    free(cell_of);
    for (int o = 0; o <= NSEG; o++) {
        near_n[o] = 0;
        for (int i = 0; i < N; i++) {
            double nx, ny;
            if (object_dist(o, x[i], y[i], &nx, &ny) < 0.5 + 0.5 * SKIN) near[o][near_n[o]++] = i;
        }
    }
    memcpy(x0r, x, sizeof x);
    memcpy(y0r, y, sizeof y);
}

static void forces(void) {
    for (int i = 0; i < N; i++) {
        ax[i] = 0.0;
        ay[i] = -GRAV;
    }
    for (int i = 0; i < N; i++) {
        double xi = x[i], yi = y[i], vxi = vx[i], vyi = vy[i], fxi = 0.0, fyi = 0.0;
        for (int k = nb_start[i]; k < nb_start[i + 1]; k++) {
            int j = nb[k];
            double dx = xi - x[j], dy = yi - y[j], r2 = dx * dx + dy * dy;
            if (r2 < 1.0) {
                double r = sqrt(r2), nx = dx / r, ny = dy / r;
                double vn = (vxi - vx[j]) * nx + (vyi - vy[j]) * ny;
                double f = K * (1.0 - r) - B * vn;
                fxi += f * nx;
                fyi += f * ny;
                ax[j] -= f * nx;
                ay[j] -= f * ny;
            }
        }
        ax[i] += fxi;
        ay[i] += fyi;
    }
    for (int o = 0; o <= NSEG; o++) {
        for (int k = 0; k < near_n[o]; k++) {
            int i = near[o][k];
            double nx, ny, s = object_dist(o, x[i], y[i], &nx, &ny);
            if (s < 0.5) {
                double vn = vx[i] * nx + vy[i] * ny;
                double f = 2.0 * K * (0.5 - s) - 2.0 * B * vn;
                ax[i] += f * nx;
                ay[i] += f * ny;
            }
        }
    }
}

static void step(double dt) {
    int rebuild = 0;
    double lim = 0.25 * SKIN * SKIN;
    for (int i = 0; i < N; i++) {
        vx[i] += 0.5 * dt * ax[i];
        vy[i] += 0.5 * dt * ay[i];
        x[i] += dt * vx[i];
        y[i] += dt * vy[i];
        if (y[i] < 0.0) {
            y[i] += L;
            egress++;
            rebuild = 1;
        }
        double dx = x[i] - x0r[i], dy = y[i] - y0r[i];
        if (dx * dx + dy * dy > lim) rebuild = 1;
    }
    if (rebuild) build();
    forces();
    for (int i = 0; i < N; i++) {
        vx[i] += 0.5 * dt * ax[i];
        vy[i] += 0.5 * dt * ay[i];
    }
}

static void place(void) {
    double w = L - 2.0 * L * tan(THETA);
    sx0[0] = -0.5 * w, sy0[0] = 0.0, sx1[0] = -0.5 * L, sy1[0] = L;
    sx0[1] = 0.5 * w, sy0[1] = 0.0, sx1[1] = 0.5 * L, sy1[1] = L;
    sx0[2] = -0.5 * L, sy0[2] = L, sx1[2] = -0.5 * L, sy1[2] = 1e12;
    sx0[3] = 0.5 * L, sy0[3] = L, sx1[3] = 0.5 * L, sy1[3] = 1e12;
    /* a square lattice of spacing 1.1 filled from the top border down */
    int n = 0;
    for (double py = L - 0.55; py > 0.5 && n < N; py -= 1.1) {
        for (double px = -0.5 * L + 0.55; px < 0.5 * L && n < N; px += 1.1) {
            double nx, ny, ok = 1;
            for (int o = 0; o <= NSEG; o++)
                if (object_dist(o, px, py, &nx, &ny) < 0.5) ok = 0;
            /* inside the hopper: between the two walls */
            double half = 0.5 * w + py * tan(THETA);
            if (fabs(px) > half) ok = 0;
            if (!ok) continue;
            x[n] = px, y[n] = py;
            vx[n] = 0.01 * normal(), vy[n] = 0.01 * normal();
            n++;
        }
    }
    if (n < N) {
        fprintf(stderr, "only %d lattice sites\n", n);
        exit(1);
    }
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    double warm_time = argc > 1 ? atof(argv[1]) : 3000.0;
    long steps = argc > 2 ? atol(argv[2]) : 20000;
    int repeat = argc > 3 ? atoi(argv[3]) : 3;
    cell_next = malloc(sizeof(int) * N);
    place();
    build();
    forces();
    long warm_steps = (long)(warm_time / 0.1 + 0.5);
    for (long s = 0; s < warm_steps; s++) step(0.1);
    forces(); /* the accelerations are the same at any dt: a fresh start */
    for (int r = 0; r < repeat; r++) {
        long e0 = egress;
        double t0 = now();
        for (long s = 0; s < steps; s++) step(0.01);
        double t = now() - t0;
        printf("c-md-hopper: %.2f M particle-steps/s (%ld steps of %d discs in %.3f s; "
               "%ld egress, %.4f per time unit)\n",
               N * (double)steps / t / 1e6, steps, N, t, egress - e0,
               (egress - e0) / (steps * 0.01));
    }
    return 0;
}
