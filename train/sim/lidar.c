/* AnalyticLidar.scan of lidar.py in C: the same double operations in the same order, so
 * the same ranges to the bit (tests/test_native.py). numpy's minimum and maximum propagate
 * NaN (a ray along a wall face from on it: 0 * inf); so do np_min and np_max here.
 * lidar.py defines MM_PER_M, LIDAR_MAX_VALID_MM and LIDAR_NO_RETURN from the contract. */
#include <math.h>
#include <stdint.h>

static double np_min(double a, double b)
{
    if (a != a) {
        return a;
    }
    if (b != b) {
        return b;
    }
    return b < a ? b : a;
}

static double np_max(double a, double b)
{
    if (a != a) {
        return a;
    }
    if (b != b) {
        return b;
    }
    return b > a ? b : a;
}

/* Distance to the perimeter along (dx, dy): from inside the corridor the inner face met
 * first; from anywhere else the slab test against each wall rectangle. */
static double walls(double x, double y, double dx, double dy, const double *corridor, const double *rects, int n_rects)
{
    const double x0 = corridor[0], x1 = corridor[1], y0 = corridor[2], y1 = corridor[3];
    double best = INFINITY;
    int j;
    if (x0 < x && x < x1 && y0 < y && y < y1) {
        double tx = INFINITY, ty = INFINITY;
        if (dx > 0.0) {
            tx = (x1 - x) / dx;
        } else if (dx < 0.0) {
            tx = (x0 - x) / dx;
        }
        if (dy > 0.0) {
            ty = (y1 - y) / dy;
        } else if (dy < 0.0) {
            ty = (y0 - y) / dy;
        }
        return np_min(tx, ty);
    }
    for (j = 0; j < n_rects; j++) {
        const double *r = rects + 4 * j; /* xmin, ymin, xmax, ymax */
        const double inv_x = 1.0 / dx, inv_y = 1.0 / dy;
        const double tx0 = inv_x * (r[0] - x), tx1 = inv_x * (r[2] - x);
        const double ty0 = inv_y * (r[1] - y), ty1 = inv_y * (r[3] - y);
        double tnear = np_max(np_min(tx0, tx1), np_min(ty0, ty1));
        const double tfar = np_min(np_max(tx0, tx1), np_max(ty0, ty1));
        if (tnear > tfar || tnear < 0.0) {
            tnear = INFINITY;
        }
        best = j == 0 ? tnear : np_min(best, tnear);
    }
    return best;
}

/* Ranges of n rays from (x, y): ray k points along (ca[k], sa[k]) turned by the head's yaw
 * (cy, sy); circles are (x, y, r) triples; beyond max_range is INFINITY. */
void lidar_scan(int n, const double *ca, const double *sa, double x, double y, double cy, double sy,
                int n_circles, const double *circles, int n_rects, const double *rects, const double *corridor,
                double max_range, double *out);

/* The ranges plus noise (NULL: none), quantised as contract.ranges_to_mm does: rint to
 * millimetres, LIDAR_NO_RETURN where not finite, beyond max_range or LIDAR_MAX_VALID_MM, and a
 * range that noise pushes below zero reads 0 mm. */
void lidar_scan_mm(int n, const double *ca, const double *sa, double x, double y, double cy, double sy,
                   int n_circles, const double *circles, int n_rects, const double *rects, const double *corridor,
                   double max_range, const double *noise, uint16_t *mm_out)
{
    double ranges[n > 0 ? n : 1];
    int k;
    lidar_scan(n, ca, sa, x, y, cy, sy, n_circles, circles, n_rects, rects, corridor, max_range, ranges);
    for (k = 0; k < n; k++) {
        const double r = noise ? ranges[k] + noise[k] : ranges[k];
        const double mm = fmax(rint(r * MM_PER_M), 0.0);
        mm_out[k] = (isfinite(r) && r <= max_range && mm <= LIDAR_MAX_VALID_MM) ? (uint16_t)mm : (uint16_t)LIDAR_NO_RETURN;
    }
}

void lidar_scan(int n, const double *ca, const double *sa, double x, double y, double cy, double sy,
                int n_circles, const double *circles, int n_rects, const double *rects, const double *corridor,
                double max_range, double *out)
{
    double ox[n_circles > 0 ? n_circles : 1], oy[n_circles > 0 ? n_circles : 1], rr[n_circles > 0 ? n_circles : 1];
    int k, j, near = 0;
    for (j = 0; j < n_circles; j++) {
        const double cx = circles[3 * j] - x, cyy = circles[3 * j + 1] - y;
        if (hypot(cx, cyy) - circles[3 * j + 2] < max_range) {
            ox[near] = cx;
            oy[near] = cyy;
            rr[near] = circles[3 * j + 2];
            near++;
        }
    }
    for (k = 0; k < n; k++) {
        const double dx = ca[k] * cy - sa[k] * sy;
        const double dy = sa[k] * cy + ca[k] * sy;
        double best = walls(x, y, dx, dy, corridor, rects, n_rects);
        if (near > 0) {
            double tmin = INFINITY;
            for (j = 0; j < near; j++) {
                /* o + t d meets |p - c| = r at t^2 - 2 t (d.w) + |w|^2 - r^2 = 0, w = c - o */
                const double b = dx * ox[j] + dy * oy[j];
                const double disc = b * b - (ox[j] * ox[j] + oy[j] * oy[j] - rr[j] * rr[j]);
                double t = b - sqrt(disc > 0.0 ? disc : 0.0);
                if (disc < 0.0 || t < 0.0) {
                    t = INFINITY;
                }
                tmin = j == 0 ? t : np_min(tmin, t);
            }
            best = np_min(best, tmin);
        }
        out[k] = best > max_range ? INFINITY : best;
    }
}
