/* The compiled contact step of one analytic PegInHole pair: the geometry of PegInHole.hits
 * (skills/contact/peg_hole.py) and the penalty/Coulomb force law of ContactModel.step (model.py),
 * branch for branch and in the same order, so the results equal the pure-Python path's (which stays
 * the reference) up to floating-point reassociation.
 *
 * One PegHoleKernel holds one pair's constant geometry (what PegInHole._build_profiles computes, handed
 * over by PegInHole._kernel_args), its two part frames, the cached hole frame, the force-law
 * coefficients of the current held part (configure), the friction anchors in one fixed slot per contact
 * key and the contact records of the last two steps (two buffers, so a ContactResult of the previous
 * step can still read its records while this step writes the other one). A step allocates nothing:
 * the 4x4 poses and the wrench are read and written in place through the buffer protocol.
 *
 * Record layout (REC doubles per contact, world axes):
 *   0-2 point, 3-5 normal (pushing the HELD part out), 6 depth, 7 key slot, 8 source index,
 *   9 scale, 10 mu_scale, 11 normal force, 12-14 friction, 15 sliding (1.0 or 0.0).
 * Key slots: peg_vertex i, then hole_vertex i, then face i, then the ring samples j of peg ring i and of
 * hole edge i, then the press-fit points j (PegInHole.kernel_keys). Source indices: the hole features
 * (bottom, wall, chamfer, top_face, outer_wall, base, underside), then the peg's (tip_face,
 * peg_chamfer, peg_side, peg_top), then the press fit: PegInHole.kernel_sources.
 */

/* No fused multiply-add: Python's float arithmetic rounds every product, and so must this. */
#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#ifndef KERNEL_SOURCE_SHA256
#define KERNEL_SOURCE_SHA256 ""  /* built without setup.py: reads as stale in skills.contact.compiled */
#endif

#define EPS 1e-12
#define REC 16
#define MAX_HOLE_SEG 8
#define MAX_PEG_SEG 4
#define MAX_STATIONS 4
#define N_HOLE_FEATURES 7
#define MAX_RING 16
#define MAX_PRESS 8
#define PRESS_SOURCE (N_HOLE_FEATURES + 4)  /* after the hole's features and the peg's four */

/* hole profile features and peg profile segments, as in peg_hole.py */
enum { BOTTOM, WALL, CHAMFER, TOP, OUTER, BASE, UNDERSIDE };
enum { TIP, PEG_CHAMFER, SIDE, PEG_TOP };

typedef struct { double ax, ay, dx, dy, inv; } Segment;

typedef struct { int seg; double depth, qx, qy; } Hit;  /* seg < 0: no hit (None in Python) */

typedef struct {
    PyObject_HEAD
    /* geometry (SI units, hole frame (rho, z) and peg frame (rho', s)) */
    double R, H, ch, r, cp, L, r_tip, top_face_width, under_wall, block_rho, block_z, face_scale;
    int through;
    int n_hseg, hlabel[MAX_HOLE_SEG];
    Segment hseg[MAX_HOLE_SEG];
    int n_pseg;
    Segment pseg[MAX_PEG_SEG];
    int n_pst, n_hst, n_face;
    double pst_s[MAX_STATIONS], pst_r[MAX_STATIONS], hst_z[MAX_STATIONS], hst_r[MAX_STATIONS];
    double *face_c, *face_s;
    /* interference: how much wider than the bore each peg ring is, how much narrower than the peg each hole
     * edge (0: none), the samples of a ring overlapping all round, and the press fit's points and stiffness */
    double peg_sq[MAX_STATIONS], hole_sq[MAX_STATIONS], interference, fit, Kc, ring_scale;
    int n_ring, n_press, ring_key0, press_key0;
    double ring_c[MAX_RING], ring_s[MAX_RING], press_c[MAX_PRESS], press_s[MAX_PRESS];
    double Tpf[16], Thf[16];                  /* T_peg_part_frame, T_hole_part_frame */
    /* the hole frame, cached while T_world_hole_part keeps its bytes (PegInHole._hole_frame) */
    int hole_valid;
    double hole_key[16], Thw[16], Twh[16];
    /* force law of the current held part */
    int configured, peg_held;
    double K, C, mu, KT, CT;
    /* friction anchors: slot -> stretch, this step's set and the last one's */
    int n_keys, acur;
    double *anchor[2];
    unsigned char *has[2];
    /* records: two step buffers (exported) and one scratch buffer for hits() */
    int max_contacts, buf;
    double *rows;
    Py_ssize_t shape[3], strides[3];  /* of the exported step buffers */
    void *block;
} Kernel;

/* --- geometry ---------------------------------------------------------------------------------- */

static Hit nearest(const Segment *segs, int n, double x, double y)
{
    int best_i = -1;
    double best_d2 = INFINITY, best_x = 0.0, best_y = 0.0;
    for (int i = 0; i < n; i++) {
        const Segment *g = &segs[i];
        double t = ((x - g->ax) * g->dx + (y - g->ay) * g->dy) * g->inv;
        t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
        double qx = g->ax + t * g->dx, qy = g->ay + t * g->dy;
        double ex = x - qx, ey = y - qy;
        double d2 = ex * ex + ey * ey;
        if (d2 < best_d2) {
            best_i = i; best_d2 = d2; best_x = qx; best_y = qy;
        }
    }
    Hit h = {best_i < 0 ? n - 1 : best_i, sqrt(best_d2), best_x, best_y};  /* -1 indexes the last in Python */
    return h;
}

static const Hit NO_HIT = {-1, 0.0, 0.0, 0.0};

/* PegInHole._hole_sdf: for (rho, z) inside the hole's solid, (feature, depth, closest rho, closest z) */
static Hit hole_sdf(const Kernel *k, double rho, double z)
{
    double R = k->R, H = k->H, ch = k->ch;
    if (z >= 0.0 || rho >= k->block_rho || z <= k->block_z)
        return NO_HIT;
    if (z >= -H) {
        double free_r = z <= -ch ? R : R + (z + ch);
        if (rho <= free_r)
            return NO_HIT;
        double d = rho - R;
        if (z <= -ch - d && d <= z + H + k->under_wall && d <= k->block_rho - rho) {
            Hit h = {WALL, d, R, z};
            return h;
        }
    }
    else if (k->through) {
        return NO_HIT;
    }
    else {
        double d = rho < R ? -H - z : hypot(rho - R, z + H);
        if (d <= z + H + k->top_face_width && d <= k->block_rho - rho) {
            Hit h = {BOTTOM, d, rho < R ? rho : R, -H};
            return h;
        }
    }
    Hit h = nearest(k->hseg, k->n_hseg, rho, z);
    h.seg = k->hlabel[h.seg];
    return h;
}

/* PegInHole._peg_sdf: for (rho, s) inside the peg, (segment, depth, closest rho, closest s) */
static Hit peg_sdf(const Kernel *k, double rho, double s)
{
    if (s <= 0.0 || s >= k->L)
        return NO_HIT;
    double radius = s < k->cp ? k->r_tip + s : k->r;
    if (rho >= radius)
        return NO_HIT;
    double d = radius - rho;
    if (s - k->cp > d && d <= k->L - s) {
        Hit h = {SIDE, d, radius, s};
        return h;
    }
    return nearest(k->pseg, k->n_pseg, rho, s);
}

static inline void put(double *row, double x, double y, double z, double nx, double ny, double nz,
                       double depth, int key, int source, double scale)
{
    row[0] = x; row[1] = y; row[2] = z; row[3] = nx; row[4] = ny; row[5] = nz;
    row[6] = depth; row[7] = (double)key; row[8] = (double)source; row[9] = scale; row[10] = 1.0;
}

/* peg_hole._emit: a hit given in the hole frame, moved into world axes by W (T_world_hole) */
static inline void emit(double *row, const double *W, double x, double y, double z, double nx, double ny,
                        double nz, double depth, int key, int source, double scale)
{
    put(row, W[0] * x + W[1] * y + W[2] * z + W[3], W[4] * x + W[5] * y + W[6] * z + W[7],
        W[8] * x + W[9] * y + W[10] * z + W[11],
        W[0] * nx + W[1] * ny + W[2] * nz, W[4] * nx + W[5] * ny + W[6] * nz, W[8] * nx + W[9] * ny + W[10] * nz,
        depth, key, source, scale);
}

/* A point (X, Y, Z) of the peg inside the hole's solid, pushed out to the surface point hole_sdf found:
 * the normal points from the point to it, in the meridian plane (X, Y)/rho (x when on the axis). */
static inline void emit_hole_hit(double *row, const double *W, double X, double Y, double Z, double rho, Hit h,
                                 int key, double scale)
{
    double dr = (h.qx - rho) / h.depth;
    double ex = 1.0, ey = 0.0;
    if (rho > 1e-12) {
        ex = X / rho;
        ey = Y / rho;
    }
    emit(row, W, X, Y, Z, dr * ex, dr * ey, (h.qy - Z) / h.depth, h.depth, key, h.seg, scale);
}

static void matmul4(const double *A, const double *B, double *out)
{
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            out[4 * i + j] = A[4 * i] * B[j] + A[4 * i + 1] * B[4 + j] + A[4 * i + 2] * B[8 + j]
                             + A[4 * i + 3] * B[12 + j];
}

/* PegInHole._hole_frame: T_hole_world and T_world_hole, recomputed when the hole part's pose changes */
static void hole_frame(Kernel *k, const double *T_world_hole_part)
{
    if (k->hole_valid && memcmp(k->hole_key, T_world_hole_part, sizeof k->hole_key) == 0)
        return;
    double *W = k->Twh, *I = k->Thw;
    matmul4(T_world_hole_part, k->Thf, W);
    for (int i = 0; i < 3; i++) {  /* frames.invert: R^T and -R^T t */
        for (int j = 0; j < 3; j++)
            I[4 * i + j] = W[4 * j + i];
        I[4 * i + 3] = (-W[i]) * W[3] + (-W[4 + i]) * W[7] + (-W[8 + i]) * W[11];
    }
    I[12] = I[13] = I[14] = 0.0;
    I[15] = 1.0;
    memcpy(k->hole_key, T_world_hole_part, sizeof k->hole_key);
    k->hole_valid = 1;
}

/* PegInHole._peg_ring_point: a point of peg ring i inside the hole's solid, taken as a ring's extreme point is */
static int peg_ring_point(const Kernel *k, int i, double X, double Y, double Z, Hit *hit, double *rho_out)
{
    double rho = hypot(X, Y);
    Hit h = hole_sdf(k, rho, Z);
    if (h.seg < 0 || h.depth <= EPS
        || ((h.seg == BOTTOM || h.seg == TOP || h.seg == BASE || h.seg == UNDERSIDE) && !(i == 0 && h.seg == TOP)))
        return 0;
    *hit = h;
    *rho_out = rho;
    return 1;
}

/* PegInHole._peg_ring_samples: peg ring i (centre c, radius rs, unit extreme direction w) sampled round b */
static int peg_ring_samples(const Kernel *k, double *out, int n, const double *W, int i, double cx, double cy,
                            double cz, double rs, double wx, double wy, double wz, double bx, double by, double bz)
{
    double vx = by * wz - bz * wy, vy = bz * wx - bx * wz, vz = bx * wy - by * wx;  /* b x w */
    int key0 = k->ring_key0 + i * k->n_ring;
    for (int j = 0; j < k->n_ring; j++) {
        double c = k->ring_c[j], s = k->ring_s[j];
        double X = cx + rs * (c * wx + s * vx), Y = cy + rs * (c * wy + s * vy), Z = cz + rs * (c * wz + s * vz);
        Hit h;
        double rho;
        if (!peg_ring_point(k, i, X, Y, Z, &h, &rho))
            continue;
        emit_hole_hit(out + REC * n++, W, X, Y, Z, rho, h, key0 + j, k->ring_scale);
    }
    return n;
}

/* PegInHole._hole_ring_point: a point (vx, vy, zv) of a hole edge inside the peg: its feature, depth, normal */
static int hole_ring_point(const Kernel *k, double vx, double vy, double zv, double px, double py, double pz,
                           double bx, double by, double bz, double ux, double uy, int *sg_out, double *depth_out,
                           double *normal)
{
    double r = k->r, cp = k->cp, L = k->L;
    double ax = vx - px, ay = vy - py, az = zv - pz;
    double s = ax * bx + ay * by + az * bz;
    double qx = ax - s * bx, qy = ay - s * by, qz = az - s * bz;
    double rho = sqrt(qx * qx + qy * qy + qz * qz);
    double depth = r - rho;
    int sg;
    double cr, cs;
    if (depth > EPS && s - cp > depth && depth <= L - s) {
        sg = SIDE; cr = r; cs = s;
    }
    else {
        Hit h = peg_sdf(k, rho, s);
        if (h.seg < 0 || h.seg == TIP || h.seg == PEG_TOP || h.depth <= EPS)
            return 0;
        sg = h.seg; depth = h.depth; cr = h.qx; cs = h.qy;
    }
    double ex = ux, ey = uy, ez = 0.0;
    if (rho > 1e-12) {
        ex = qx / rho;
        ey = qy / rho;
        ez = qz / rho;
    }
    double sx = px + cs * bx + cr * ex, sy = py + cs * by + cr * ey, sz = pz + cs * bz + cr * ez;
    *sg_out = sg;
    *depth_out = depth;
    normal[0] = (vx - sx) / depth;
    normal[1] = (vy - sy) / depth;
    normal[2] = (zv - sz) / depth;
    return 1;
}

/* PegInHole._hole_ring_samples: hole edge i sampled round the hole axis from the direction u */
static int hole_ring_samples(const Kernel *k, double *out, int n, const double *W, int i, double ux, double uy,
                             double zv, double px, double py, double pz, double bx, double by, double bz)
{
    double rv = k->hst_r[i];
    int key0 = k->ring_key0 + (k->n_pst + i) * k->n_ring;
    for (int j = 0; j < k->n_ring; j++) {
        double c = k->ring_c[j], s = k->ring_s[j];
        double dx = c * ux - s * uy, dy = s * ux + c * uy;
        double vx = rv * dx, vy = rv * dy;
        int sg;
        double depth, nrm[3];
        if (!hole_ring_point(k, vx, vy, zv, px, py, pz, bx, by, bz, dx, dy, &sg, &depth, nrm))
            continue;
        emit(out + REC * n++, W, vx, vy, zv, nrm[0], nrm[1], nrm[2], depth, key0 + j, N_HOLE_FEATURES + sg,
             k->ring_scale);
    }
    return n;
}

/* PegInHole._press_fit: radial points round the bore at the middle of the engaged side, sharing the squeeze */
static int press_fit(const Kernel *k, double *out, int n, const double *W, double px, double py, double pz,
                     double bx, double by, double bz)
{
    double cp = k->cp, L = k->L, R = k->R;
    double s_lo = (-k->H - pz) / bz, s_hi = (-k->ch - pz) / bz;
    s_lo = s_lo < cp ? cp : s_lo;
    s_hi = s_hi > L ? L : s_hi;
    if (s_hi <= s_lo)
        return n;
    double sm = 0.5 * (s_lo + s_hi);
    double cx = px + sm * bx, cy = py + sm * by, cz = pz + sm * bz;
    if (hypot(cx, cy) >= R)
        return n;  /* the peg's axis is not inside the bore there */
    double depth = k->fit * k->interference * (s_hi - s_lo) / (k->n_press * k->Kc);
    for (int j = 0; j < k->n_press; j++) {
        double c = k->press_c[j], s = k->press_s[j];
        emit(out + REC * n++, W, cx + R * c, cy + R * s, cz, -c, -s, 0.0, depth, k->press_key0 + j, PRESS_SOURCE,
             1.0);
    }
    return n;
}

/* PegInHole.hits: the pair's contacts into out (REC doubles each), normals pushing the PEG out. */
static int peg_hole_hits(Kernel *k, const double *Tpeg, const double *Thole, double *out)
{
    hole_frame(k, Thole);
    double A[16], M[16];
    matmul4(k->Thw, Tpeg, A);
    matmul4(A, k->Tpf, M);
    const double *W = k->Twh;
    const double px = M[3], py = M[7], pz = M[11];
    const double bx = -M[2], by = -M[6], bz = -M[10];  /* from the tip into the peg body */
    const double L = k->L, r = k->r, R = k->R, H = k->H, ch = k->ch;
    int n = 0;
    if (bz > 0.0) {  /* tip first into the hole: the bounding cylinder's lowest point is on the tip rim */
        double reach = r * sqrt(fmax(0.0, 1.0 - bz * bz));
        double lowest = pz - reach;
        if (lowest > 0.0)
            return 0;
        double t = (reach - pz) / bz;
        t = t < L ? t : L;  /* Python's min(L, t) and max(n0, n1), NaN included */
        double n0 = hypot(px, py), n1 = hypot(px + t * bx, py + t * by);
        if ((k->through || lowest > -H) && (n1 > n0 ? n1 : n0) + r <= R)
            return 0;  /* clear inside the bore */
    }
    else if (pz - r > 0.0 && pz + L * bz - r > 0.0) {
        return 0;  /* the whole peg is above the mouth plane */
    }
    const double r00 = W[0], r01 = W[1], r02 = W[2], tx = W[3];
    const double r10 = W[4], r11 = W[5], r12 = W[6], ty = W[7];
    const double r20 = W[8], r21 = W[9], r22 = W[10], tz = W[11];
    double tb = hypot(bx, by);
    double fbx = 1.0, fby = 0.0;
    if (tb > 1e-12) {
        fbx = -bx / tb;
        fby = -by / tb;
    }
    const int peg_key0 = 0, hole_key0 = k->n_pst, face_key0 = k->n_pst + k->n_hst;

    /* 1) peg vertex rings against the hole's wall and chamfer */
    const double under = k->under_wall, outer = k->block_rho;
    for (int i = 0; i < k->n_pst; i++) {
        double s = k->pst_s[i], rs = k->pst_r[i];
        double cx = px + s * bx, cy = py + s * by, cz = pz + s * bz;
        if (cz - rs > 0.0)
            continue;
        double nn = hypot(cx, cy);
        if (nn + rs <= R)
            continue;  /* within the bore radius: at most on the bottom, which the face samples carry */
        double ux = fbx, uy = fby;
        if (nn > 1e-12) {
            ux = cx / nn;
            uy = cy / nn;
        }
        double ub = ux * bx + uy * by;
        double wx = ux - ub * bx, wy = uy - ub * by, wz = -ub * bz;
        double wn = sqrt(wx * wx + wy * wy + wz * wz);
        double X = cx + rs * wx / wn, Y = cy + rs * wy / wn, Z = cz + rs * wz / wn;
        if (k->peg_sq[i] > 0.0) {  /* wider than the bore: sampled round it when its opposite point is inside too */
            double ex = wx / wn, ey = wy / wn, ez = wz / wn, orho;
            Hit oh;
            if (peg_ring_point(k, i, cx - rs * ex, cy - rs * ey, cz - rs * ez, &oh, &orho)) {
                n = peg_ring_samples(k, out, n, W, i, cx, cy, cz, rs, ex, ey, ez, bx, by, bz);
                continue;
            }
        }
        double rho = hypot(X, Y);
        double d = rho - R;
        if (d > EPS && -H < Z && Z <= -ch - d && d <= Z + H + under && d <= outer - rho) {
            double nx = -X / rho, ny = -Y / rho;  /* in the wall (_hole_sdf's first case, inline) */
            put(out + REC * n++, r00 * X + r01 * Y + r02 * Z + tx, r10 * X + r11 * Y + r12 * Z + ty,
                r20 * X + r21 * Y + r22 * Z + tz, r00 * nx + r01 * ny, r10 * nx + r11 * ny, r20 * nx + r21 * ny,
                d, peg_key0 + i, WALL, 1.0);
            continue;
        }
        Hit h = hole_sdf(k, rho, Z);
        /* the tip ring's extreme point also carries a tip face resting on the top face */
        if (h.seg < 0 || h.depth <= EPS
            || ((h.seg == BOTTOM || h.seg == TOP || h.seg == BASE || h.seg == UNDERSIDE)
                && !(i == 0 && h.seg == TOP)))
            continue;
        emit_hole_hit(out + REC * n++, W, X, Y, Z, rho, h, peg_key0 + i, 1.0);
    }

    /* 2) hole vertex rings against the peg's chamfer and side */
    if (fabs(bz) > 1e-9) {
        double r_cut = r / fabs(bz), cp = k->cp;
        for (int i = 0; i < k->n_hst; i++) {
            double zv = k->hst_z[i], rv = k->hst_r[i];
            double t = (zv - pz) / bz;
            if (t < 0.0 || t > L)
                continue;
            double cx = px + t * bx, cy = py + t * by;
            double nn = hypot(cx, cy);
            if (rv - nn >= r_cut)
                continue;  /* the edge is outside the peg's section at its height */
            double ux = fbx, uy = fby;
            if (nn > 1e-12) {
                ux = cx / nn;
                uy = cy / nn;
            }
            double vx = rv * ux, vy = rv * uy;
            if (k->hole_sq[i] > 0.0) {  /* narrower than the peg: sampled round it when inside the peg all round */
                int osg;
                double odepth, onormal[3];
                if (hole_ring_point(k, -vx, -vy, zv, px, py, pz, bx, by, bz, -ux, -uy, &osg, &odepth, onormal)) {
                    n = hole_ring_samples(k, out, n, W, i, ux, uy, zv, px, py, pz, bx, by, bz);
                    continue;
                }
            }
            double ax = vx - px, ay = vy - py, az = zv - pz;
            double s = ax * bx + ay * by + az * bz;
            double qx = ax - s * bx, qy = ay - s * by, qz = az - s * bz;
            double rho = sqrt(qx * qx + qy * qy + qz * qz);
            double depth = r - rho;
            int sg;
            double cr, cs;
            if (depth > EPS && s - cp > depth && depth <= L - s) {
                sg = SIDE; cr = r; cs = s;  /* in the peg's side (_peg_sdf, inline) */
            }
            else {
                Hit h = peg_sdf(k, rho, s);
                if (h.seg < 0 || h.seg == TIP || h.seg == PEG_TOP || h.depth <= EPS)
                    continue;
                sg = h.seg; depth = h.depth; cr = h.qx; cs = h.qy;
            }
            double ex = ux, ey = uy, ez = 0.0;
            if (rho > 1e-12) {
                ex = qx / rho;
                ey = qy / rho;
                ez = qz / rho;
            }
            double sx = px + cs * bx + cr * ex, sy = py + cs * by + cr * ey, sz = pz + cs * bz + cr * ez;
            emit(out + REC * n++, W, vx, vy, zv, (vx - sx) / depth, (vy - sy) / depth, (zv - sz) / depth, depth,
                 hole_key0 + i, N_HOLE_FEATURES + sg, 1.0);
        }
    }

    /* 3) the tip face against the bottom, sampled around the tip rim */
    double rt = k->r_tip;
    double lowest = pz - rt * sqrt(fmax(0.0, 1.0 - bz * bz));
    if (!k->through && lowest < -H + 1e-3) {
        double e1x = M[0], e1y = M[4], e1z = M[8], e2x = M[1], e2y = M[5], e2z = M[9];
        double scale = k->face_scale, floor_z = -H - 0.5 * k->top_face_width;
        double Pw0 = r00 * px + r01 * py + r02 * pz + tx, Pw1 = r10 * px + r11 * py + r12 * pz + ty,
               Pw2 = r20 * px + r21 * py + r22 * pz + tz;
        double E10 = r00 * e1x + r01 * e1y + r02 * e1z, E11 = r10 * e1x + r11 * e1y + r12 * e1z,
               E12 = r20 * e1x + r21 * e1y + r22 * e1z;
        double E20 = r00 * e2x + r01 * e2y + r02 * e2z, E21 = r10 * e2x + r11 * e2y + r12 * e2z,
               E22 = r20 * e2x + r21 * e2y + r22 * e2z;
        for (int i = 0; i < k->n_face; i++) {
            double cr = rt * k->face_c[i], sr = rt * k->face_s[i];
            double Z = pz + cr * e1z + sr * e2z;
            if (Z >= -H)
                continue;  /* this rim point is above the bottom */
            double X = px + cr * e1x + sr * e2x, Y = py + cr * e1y + sr * e2y;
            double rho = hypot(X, Y);
            if (rho < R && Z > floor_z) {  /* in the bore's footprint, nearer the bottom than the base */
                double depth = -H - Z;
                if (depth > EPS)
                    put(out + REC * n++, Pw0 + cr * E10 + sr * E20, Pw1 + cr * E11 + sr * E21,
                        Pw2 + cr * E12 + sr * E22, r02, r12, r22, depth, face_key0 + i, BOTTOM, scale);
                continue;
            }
            Hit h = hole_sdf(k, rho, Z);
            if (h.seg < 0 || (h.seg != BOTTOM && h.seg != BASE) || h.depth <= EPS)
                continue;
            emit_hole_hit(out + REC * n++, W, X, Y, Z, rho, h, face_key0 + i, scale);
        }
    }

    /* 4) the press fit: the peg's side engaged in the bore wall, squeezed by its interference all round */
    if (k->interference > 0.0 && bz > 0.0)
        n = press_fit(k, out, n, W, px, py, pz, bx, by, bz);
    return n;
}

/* --- force law (ContactModel.step, one batch whose keys are unique) ------------------------------ */

static void force_law(Kernel *k, double *rows, int n, const double *T_held, const double *tw, double dt,
                      double *wrench)
{
    const double ox = T_held[3], oy = T_held[7], oz = T_held[11];
    const double vx = tw[0], vy = tw[1], vz = tw[2], wx = tw[3], wy = tw[4], wz = tw[5];
    const double K = k->K, C = k->C, mu = k->mu, KT = k->KT, CT = k->CT;
    double fx = wrench[0], fy = wrench[1], fz = wrench[2], tx = wrench[3], ty = wrench[4], tz = wrench[5];
    const int now = k->acur ^ 1;
    const double *old = k->anchor[k->acur];
    const unsigned char *had = k->has[k->acur];
    double *anchors = k->anchor[now];
    unsigned char *has = k->has[now];
    memset(has, 0, (size_t)k->n_keys);  /* contacts that ended this step forget their anchors */
    for (int i = 0; i < n; i++) {
        double *h = rows + REC * i;
        if (!k->peg_held) {  /* model._held_hole: the normals push the held hole out */
            h[3] = -h[3];
            h[4] = -h[4];
            h[5] = -h[5];
        }
        double px = h[0], py = h[1], pz = h[2], nx = h[3], ny = h[4], nz = h[5], depth = h[6];
        int key = (int)h[7];
        double scale = h[9], mu_scale = h[10];
        double rx = px - ox, ry = py - oy, rz = pz - oz;
        /* velocity of the held part's material point at the contact */
        double ux = vx + wy * rz - wz * ry, uy = vy + wz * rx - wx * rz, uz = vz + wx * ry - wy * rx;
        double vn = ux * nx + uy * ny + uz * nz;
        double fn = scale * (K * depth - C * vn);
        if (fn <= 0.0) {
            h[11] = h[12] = h[13] = h[14] = h[15] = 0.0;
            continue;
        }
        ux = ux - vn * nx;  /* tangential velocity */
        uy = uy - vn * ny;
        uz = uz - vn * nz;
        double dx, dy, dz;
        if (!had[key]) {
            dx = ux * dt;
            dy = uy * dt;
            dz = uz * dt;
        }
        else {
            const double *a = old + 3 * key;
            double ax = a[0], ay = a[1], az = a[2];
            double dn = ax * nx + ay * ny + az * nz;  /* keep the anchor in the current tangent plane */
            dx = ax - dn * nx + ux * dt;
            dy = ay - dn * ny + uy * dt;
            dz = az - dn * nz + uz * dt;
        }
        double kt = scale * KT, ct = (int)h[8] == PRESS_SOURCE ? 0.0 : scale * CT;  /* model._press_coefficients */
        double gx = -kt * dx - ct * ux, gy = -kt * dy - ct * uy, gz = -kt * dz - ct * uz;
        double limit = mu * mu_scale * fn;
        double mag = sqrt(gx * gx + gy * gy + gz * gz);
        int sliding = mag > limit;
        if (sliding) {
            double f = limit / mag;
            gx = gx * f;
            gy = gy * f;
            gz = gz * f;
            dx = -gx / kt;  /* the anchor is dragged along */
            dy = -gy / kt;
            dz = -gz / kt;
        }
        anchors[3 * key] = dx;
        anchors[3 * key + 1] = dy;
        anchors[3 * key + 2] = dz;
        has[key] = 1;
        double Fx = fn * nx + gx, Fy = fn * ny + gy, Fz = fn * nz + gz;
        fx = fx + Fx;
        fy = fy + Fy;
        fz = fz + Fz;
        tx = tx + ry * Fz - rz * Fy;
        ty = ty + rz * Fx - rx * Fz;
        tz = tz + rx * Fy - ry * Fx;
        h[11] = fn; h[12] = gx; h[13] = gy; h[14] = gz; h[15] = sliding ? 1.0 : 0.0;
    }
    k->acur = now;
    wrench[0] = fx; wrench[1] = fy; wrench[2] = fz; wrench[3] = tx; wrench[4] = ty; wrench[5] = tz;
}

/* --- argument checks --------------------------------------------------------------------------- */

static int is_float64(const Py_buffer *v)
{
    const char *f = v->format ? v->format : "B";
    if (v->itemsize != 8)
        return 0;
    if (*f == '@' || *f == '=' || (*f == '<' && PY_LITTLE_ENDIAN) || (*f == '>' && !PY_LITTLE_ENDIAN))
        f++;
    return f[0] == 'd' && f[1] == '\0';
}

static const char *buffer_shape(const Py_buffer *v, char *text, size_t size)
{
    if (v->ndim == 1)
        PyOS_snprintf(text, size, "(%zd,)", v->shape[0]);
    else if (v->ndim == 2)
        PyOS_snprintf(text, size, "(%zd, %zd)", v->shape[0], v->shape[1]);
    else
        PyOS_snprintf(text, size, "%d dimensions", v->ndim);
    return text;
}

/* A float64, C-contiguous, aligned array of the given shape (n1 = 0: 1-D), read in place. */
static int get_array(PyObject *obj, const char *name, Py_ssize_t n0, Py_ssize_t n1, int writable, Py_buffer *v)
{
    const char *what = n1 ? "4x4 float64 array" : "float64 array of 6";
    if (PyObject_GetBuffer(obj, v, writable ? PyBUF_RECORDS : PyBUF_RECORDS_RO) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s must be a %s%s (got %.100s)", name, writable ? "writable " : "",
                     what, Py_TYPE(obj)->tp_name);
        return -1;
    }
    char text[64];
    if (!is_float64(v)) {
        PyErr_Format(PyExc_TypeError, "%s must be float64 (got buffer format '%s')", name,
                     v->format ? v->format : "B");
    }
    else if (v->ndim != (n1 ? 2 : 1) || v->shape[0] != n0 || (n1 && v->shape[1] != n1)) {
        PyErr_Format(PyExc_ValueError, "%s must be a %s (got shape %s)", name, what,
                     buffer_shape(v, text, sizeof text));
    }
    else if (!PyBuffer_IsContiguous(v, 'C')) {
        PyErr_Format(PyExc_ValueError, "%s must be C-contiguous (use numpy.ascontiguousarray)", name);
    }
    else if (((uintptr_t)v->buf) % sizeof(double) != 0) {
        PyErr_Format(PyExc_ValueError, "%s must be aligned to 8 bytes", name);
    }
    else {
        return 0;
    }
    PyBuffer_Release(v);
    return -1;
}

static int get_twist(PyObject *obj, double *tw)
{
    if (PyList_CheckExact(obj) || PyTuple_CheckExact(obj)) {
        if (PySequence_Fast_GET_SIZE(obj) != 6) {
            PyErr_Format(PyExc_ValueError, "twist must have 6 entries (v, w), got %zd", PySequence_Fast_GET_SIZE(obj));
            return -1;
        }
        PyObject **items = PySequence_Fast_ITEMS(obj);
        for (int i = 0; i < 6; i++) {
            tw[i] = PyFloat_CheckExact(items[i]) ? PyFloat_AS_DOUBLE(items[i]) : PyFloat_AsDouble(items[i]);
            if (tw[i] == -1.0 && PyErr_Occurred()) {
                PyErr_Format(PyExc_TypeError, "twist[%d] must be a float (got %.100s)", i, Py_TYPE(items[i])->tp_name);
                return -1;
            }
        }
        return 0;
    }
    Py_buffer v;
    if (get_array(obj, "twist", 6, 0, 0, &v) < 0)
        return -1;
    memcpy(tw, v.buf, 6 * sizeof(double));
    PyBuffer_Release(&v);
    return 0;
}

static int get_float(PyObject *obj, const char *name, double *out)
{
    *out = PyFloat_CheckExact(obj) ? PyFloat_AS_DOUBLE(obj) : PyFloat_AsDouble(obj);
    if (*out == -1.0 && PyErr_Occurred()) {
        PyErr_Format(PyExc_TypeError, "%s must be a float (got %.100s)", name, Py_TYPE(obj)->tp_name);
        return -1;
    }
    return 0;
}

/* A sequence of at most `max_n` rows of `width` floats into out (row-major); returns the row count. */
static int get_rows(PyObject *obj, const char *name, int width, int max_n, double *out)
{
    PyObject *seq = PySequence_Fast(obj, "");
    if (seq == NULL) {
        PyErr_Format(PyExc_TypeError, "%s must be a sequence of %d-tuples of floats", name, width);
        return -1;
    }
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    if (n > max_n) {
        PyErr_Format(PyExc_ValueError, "%s: at most %d entries (got %zd)", name, max_n, n);
        Py_DECREF(seq);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *row = PySequence_Fast(PySequence_Fast_GET_ITEM(seq, i), "");
        if (row == NULL || PySequence_Fast_GET_SIZE(row) != width) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "%s[%zd] must be %d floats", name, i, width);
            Py_XDECREF(row);
            Py_DECREF(seq);
            return -1;
        }
        for (int j = 0; j < width; j++) {
            double x = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(row, j));
            if (x == -1.0 && PyErr_Occurred()) {
                PyErr_Clear();
                PyErr_Format(PyExc_TypeError, "%s[%zd][%d] must be a float", name, i, j);
                Py_DECREF(row);
                Py_DECREF(seq);
                return -1;
            }
            out[width * i + j] = x;
        }
        Py_DECREF(row);
    }
    Py_DECREF(seq);
    return (int)n;
}

/* A non-empty polyline's segments, (ax, ay, dx, dy, 1/|d|²) rows, into out; returns the count (-1: error set). */
static int get_segments(PyObject *obj, const char *name, int max_n, Segment *out)
{
    double buf[MAX_HOLE_SEG * 5];
    int n = get_rows(obj, name, 5, max_n, buf);
    if (n == 0)
        PyErr_Format(PyExc_ValueError, "%s must not be empty", name);
    if (n < 1)
        return -1;
    for (int i = 0; i < n; i++) {
        Segment g = {buf[5 * i], buf[5 * i + 1], buf[5 * i + 2], buf[5 * i + 3], buf[5 * i + 4]};
        out[i] = g;
    }
    return n;
}

/* --- the type ---------------------------------------------------------------------------------- */

static void Kernel_dealloc(Kernel *self)
{
    PyMem_Free(self->block);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int Kernel_init(Kernel *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"hole_radius", "hole_depth", "hole_chamfer", "peg_radius", "peg_chamfer", "peg_length",
                            "r_tip", "top_face_width", "under_wall", "block", "through", "hole_segments",
                            "hole_labels", "peg_segments", "peg_stations", "hole_stations", "face_dirs",
                            "face_scale", "ring_dirs", "ring_scale", "press_dirs", "fit_stiffness",
                            "contact_stiffness", "T_peg_part_frame", "T_hole_part_frame", NULL};
    PyObject *block, *hsegs, *hlabels, *psegs, *pst, *hst, *dirs, *rdirs, *pdirs, *Tpf, *Thf;
    int through;
    if (self->block != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "PegHoleKernel is already initialised");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kw, "$dddddddddOpOOOOOOdOdOddOO:PegHoleKernel", names, &self->R, &self->H,
                                     &self->ch, &self->r, &self->cp, &self->L, &self->r_tip, &self->top_face_width,
                                     &self->under_wall, &block, &through, &hsegs, &hlabels, &psegs, &pst, &hst,
                                     &dirs, &self->face_scale, &rdirs, &self->ring_scale, &pdirs, &self->fit,
                                     &self->Kc, &Tpf, &Thf))
        return -1;
    self->through = through;
    const char *positive[] = {"hole_radius", "hole_depth", "peg_radius", "peg_length", "top_face_width",
                              "fit_stiffness", "contact_stiffness"};
    double values[] = {self->R, self->H, self->r, self->L, self->top_face_width, self->fit, self->Kc};
    for (int i = 0; i < 7; i++)
        if (!(values[i] > 0.0)) {
            PyErr_Format(PyExc_ValueError, "%s must be > 0", positive[i]);
            return -1;
        }
    double st[MAX_STATIONS * 2];
    if (!PyTuple_Check(block) || !PyArg_ParseTuple(block, "dd", &self->block_rho, &self->block_z)) {
        PyErr_Clear();
        PyErr_SetString(PyExc_TypeError, "block must be a (rho, z) tuple of floats: the ring block's outer corner");
        return -1;
    }
    int n = get_segments(hsegs, "hole_segments", MAX_HOLE_SEG, self->hseg);
    if (n < 0)
        return -1;
    self->n_hseg = n;
    PyObject *labels = PySequence_Fast(hlabels, "hole_labels must be a sequence of ints");
    if (labels == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(labels) != n) {
        PyErr_Format(PyExc_ValueError, "hole_labels must have one label per hole segment (%d)", n);
        Py_DECREF(labels);
        return -1;
    }
    for (int i = 0; i < n; i++) {
        long label = PyLong_AsLong(PySequence_Fast_GET_ITEM(labels, i));
        if (label < 0 || label >= N_HOLE_FEATURES) {
            PyErr_Clear();
            PyErr_Format(PyExc_ValueError, "hole_labels[%d] must be a hole feature index in [0, %d)", i,
                         N_HOLE_FEATURES);
            Py_DECREF(labels);
            return -1;
        }
        self->hlabel[i] = (int)label;
    }
    Py_DECREF(labels);
    if ((n = get_segments(psegs, "peg_segments", MAX_PEG_SEG, self->pseg)) < 0)
        return -1;
    self->n_pseg = n;
    if ((n = get_rows(pst, "peg_stations", 2, MAX_STATIONS, st)) < 0)
        return -1;
    self->n_pst = n;
    for (int i = 0; i < n; i++) {
        self->pst_s[i] = st[2 * i];
        self->pst_r[i] = st[2 * i + 1];
    }
    if ((n = get_rows(hst, "hole_stations", 2, MAX_STATIONS, st)) < 0)
        return -1;
    self->n_hst = n;
    for (int i = 0; i < n; i++) {
        self->hst_z[i] = st[2 * i];
        self->hst_r[i] = st[2 * i + 1];
    }
    double ring[MAX_RING * 2];
    if ((n = get_rows(rdirs, "ring_dirs", 2, MAX_RING, ring)) < 0)
        return -1;
    if (n < 1) {
        PyErr_SetString(PyExc_ValueError, "ring_dirs must not be empty");
        return -1;
    }
    self->n_ring = n;
    for (int i = 0; i < n; i++) {
        self->ring_c[i] = ring[2 * i];
        self->ring_s[i] = ring[2 * i + 1];
    }
    if ((n = get_rows(pdirs, "press_dirs", 2, MAX_PRESS, ring)) < 0)
        return -1;
    if (n < 1) {
        PyErr_SetString(PyExc_ValueError, "press_dirs must not be empty");
        return -1;
    }
    self->n_press = n;
    for (int i = 0; i < n; i++) {
        self->press_c[i] = ring[2 * i];
        self->press_s[i] = ring[2 * i + 1];
    }
    /* PegInHole._build_profiles' interference: max(0.0, rs - R), max(0.0, r - rv), max(0.0, r - R) */
    for (int i = 0; i < self->n_pst; i++)
        self->peg_sq[i] = self->pst_r[i] - self->R > 0.0 ? self->pst_r[i] - self->R : 0.0;
    for (int i = 0; i < self->n_hst; i++)
        self->hole_sq[i] = self->r - self->hst_r[i] > 0.0 ? self->r - self->hst_r[i] : 0.0;
    self->interference = self->r - self->R > 0.0 ? self->r - self->R : 0.0;
    Py_ssize_t n_face = PyObject_Length(dirs);
    if (n_face < 1 || n_face > 1 << 16) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "face_dirs must be a sequence of 1 to 65536 (cos, sin) pairs");
        return -1;
    }
    Py_buffer vp, vh;
    if (get_array(Tpf, "T_peg_part_frame", 4, 4, 0, &vp) < 0)
        return -1;
    memcpy(self->Tpf, vp.buf, sizeof self->Tpf);
    PyBuffer_Release(&vp);
    if (get_array(Thf, "T_hole_part_frame", 4, 4, 0, &vh) < 0)
        return -1;
    memcpy(self->Thf, vh.buf, sizeof self->Thf);
    PyBuffer_Release(&vh);

    /* every buffer once, here: the step never allocates */
    self->n_face = (int)n_face;
    self->ring_key0 = self->n_pst + self->n_hst + self->n_face;
    self->press_key0 = self->ring_key0 + (self->n_pst + self->n_hst) * self->n_ring;
    self->n_keys = self->press_key0 + self->n_press;
    self->max_contacts = self->n_keys;  /* each key is emitted at most once a step */
    size_t doubles = 2 * (size_t)n_face + 6 * (size_t)self->n_keys + 3 * (size_t)REC * self->max_contacts;
    self->block = PyMem_Calloc(1, doubles * sizeof(double) + 2 * (size_t)self->n_keys);
    if (self->block == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    double *p = self->block;
    self->face_c = p;
    self->face_s = p + n_face;
    self->anchor[0] = p + 2 * n_face;
    self->anchor[1] = self->anchor[0] + 3 * self->n_keys;
    self->rows = self->anchor[1] + 3 * self->n_keys;
    self->has[0] = (unsigned char *)(self->rows + 3 * (size_t)REC * self->max_contacts);
    self->has[1] = self->has[0] + self->n_keys;
    double *fd = PyMem_Malloc(2 * (size_t)n_face * sizeof(double));
    if (fd == NULL || get_rows(dirs, "face_dirs", 2, (int)n_face, fd) < 0) {
        if (fd == NULL)
            PyErr_NoMemory();
        PyMem_Free(fd);
        PyMem_Free(self->block);  /* a failed init leaves the kernel unusable, as before it */
        self->block = NULL;
        return -1;
    }
    for (int i = 0; i < n_face; i++) {
        self->face_c[i] = fd[2 * i];
        self->face_s[i] = fd[2 * i + 1];
    }
    PyMem_Free(fd);
    self->shape[0] = 2;
    self->shape[1] = self->max_contacts;
    self->shape[2] = REC;
    self->strides[0] = (Py_ssize_t)REC * self->max_contacts * (Py_ssize_t)sizeof(double);
    self->strides[1] = REC * (Py_ssize_t)sizeof(double);
    self->strides[2] = sizeof(double);
    self->buf = 1;  /* the first step writes buffer 0 */
    return 0;
}

static int check_ready(const Kernel *self)
{
    if (self->block == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "PegHoleKernel is not initialised (its __init__ failed or was not called)");
        return -1;
    }
    return 0;
}

static PyObject *Kernel_configure(Kernel *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"peg_held", "stiffness", "damping", "mu", "tangential_stiffness", "tangential_damping",
                            NULL};
    int peg_held;
    double K, C, mu, KT, CT;
    if (check_ready(self) < 0)
        return NULL;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "pddddd:configure", names, &peg_held, &K, &C, &mu, &KT, &CT))
        return NULL;
    const char *field = !(K > 0.0) ? "stiffness" : !(C >= 0.0) ? "damping" : !(mu >= 0.0) ? "mu"
                      : !(KT > 0.0) ? "tangential_stiffness" : !(CT >= 0.0) ? "tangential_damping" : NULL;
    if (field != NULL) {
        PyErr_Format(PyExc_ValueError, "%s must be %s", field,
                     strcmp(field, "stiffness") == 0 || strcmp(field, "tangential_stiffness") == 0 ? "> 0" : ">= 0");
        return NULL;
    }
    self->peg_held = peg_held;
    self->K = K; self->C = C; self->mu = mu; self->KT = KT; self->CT = CT;
    self->Kc = K;  /* the press fit's contact depth is its force over this stiffness (PegInHole.contact_stiffness) */
    self->configured = 1;
    Py_RETURN_NONE;
}

static PyObject *Kernel_reset(Kernel *self, PyObject *Py_UNUSED(ignored))
{
    if (check_ready(self) < 0)
        return NULL;
    memset(self->has[0], 0, 2 * (size_t)self->n_keys);
    Py_RETURN_NONE;
}

/* step(T_world_peg_part, T_world_hole_part, twist, dt, wrench) -> number of contacts */
static PyObject *Kernel_step(Kernel *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError,
                     "step(T_world_peg_part, T_world_hole_part, twist, dt, wrench) takes 5 arguments (%zd given)", nargs);
        return NULL;
    }
    if (check_ready(self) < 0)
        return NULL;
    if (!self->configured) {
        PyErr_SetString(PyExc_RuntimeError, "step: configure() was not called (which part is held, the coefficients)");
        return NULL;
    }
    Py_buffer vp, vh, vw;
    double tw[6], dt;
    if (get_array(args[0], "T_world_peg_part", 4, 4, 0, &vp) < 0)
        return NULL;
    if (get_array(args[1], "T_world_hole_part", 4, 4, 0, &vh) < 0) {
        PyBuffer_Release(&vp);
        return NULL;
    }
    if (get_twist(args[2], tw) < 0 || get_float(args[3], "dt", &dt) < 0
        || get_array(args[4], "wrench", 6, 0, 1, &vw) < 0) {
        PyBuffer_Release(&vp);
        PyBuffer_Release(&vh);
        return NULL;
    }
    const double *Tpeg = vp.buf, *Thole = vh.buf;
    int b = self->buf ^ 1;
    double *rows = self->rows + (size_t)b * REC * self->max_contacts;
    int n = peg_hole_hits(self, Tpeg, Thole, rows);
    force_law(self, rows, n, self->peg_held ? Tpeg : Thole, tw, dt, vw.buf);
    self->buf = b;
    PyBuffer_Release(&vp);
    PyBuffer_Release(&vh);
    PyBuffer_Release(&vw);
    return PyLong_FromLong(n);
}

/* hits(T_world_peg_part, T_world_hole_part) -> PegInHole.hits' tuples, with key slots and source indices */
static PyObject *Kernel_hits(Kernel *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_Format(PyExc_TypeError, "hits(T_world_peg_part, T_world_hole_part) takes 2 arguments (%zd given)",
                     nargs);
        return NULL;
    }
    Py_buffer vp, vh;
    if (check_ready(self) < 0 || get_array(args[0], "T_world_peg_part", 4, 4, 0, &vp) < 0)
        return NULL;
    if (get_array(args[1], "T_world_hole_part", 4, 4, 0, &vh) < 0) {
        PyBuffer_Release(&vp);
        return NULL;
    }
    double *rows = self->rows + 2 * (size_t)REC * self->max_contacts;  /* the scratch buffer */
    int n = peg_hole_hits(self, vp.buf, vh.buf, rows);
    PyBuffer_Release(&vp);
    PyBuffer_Release(&vh);
    PyObject *out = PyList_New(n);
    for (int i = 0; out != NULL && i < n; i++) {
        const double *h = rows + REC * i;
        PyObject *t = Py_BuildValue("(dddddddiidd)", h[0], h[1], h[2], h[3], h[4], h[5], h[6], (int)h[7], (int)h[8],
                                    h[9], h[10]);
        if (t == NULL)
            Py_CLEAR(out);
        else
            PyList_SET_ITEM(out, i, t);
    }
    return out;
}

/* anchors() -> {key slot: (dx, dy, dz)}: the friction anchors the next step starts from */
static PyObject *Kernel_anchors(Kernel *self, PyObject *Py_UNUSED(ignored))
{
    if (check_ready(self) < 0)
        return NULL;
    PyObject *out = PyDict_New();
    const double *a = self->anchor[self->acur];
    for (int i = 0; out != NULL && i < self->n_keys; i++) {
        if (!self->has[self->acur][i])
            continue;
        PyObject *key = PyLong_FromLong(i), *value = Py_BuildValue("(ddd)", a[3 * i], a[3 * i + 1], a[3 * i + 2]);
        if (key == NULL || value == NULL || PyDict_SetItem(out, key, value) < 0)
            Py_CLEAR(out);
        Py_XDECREF(key);
        Py_XDECREF(value);
    }
    return out;
}

/* The two step buffers as one read-only (2, max_contacts, REC) float64 array (numpy.asarray(kernel)). */
static int Kernel_getbuffer(Kernel *self, Py_buffer *view, int flags)
{
    static char format[] = "d";
    if (flags & PyBUF_WRITABLE) {
        PyErr_SetString(PyExc_BufferError, "the kernel's record buffers are read-only");
        view->obj = NULL;
        return -1;
    }
    if (self->block == NULL) {
        PyErr_SetString(PyExc_BufferError, "PegHoleKernel is not initialised");
        view->obj = NULL;
        return -1;
    }
    view->buf = self->rows;
    view->obj = (PyObject *)self;
    Py_INCREF(self);
    view->len = 2 * (Py_ssize_t)REC * self->max_contacts * (Py_ssize_t)sizeof(double);
    view->readonly = 1;
    view->itemsize = sizeof(double);
    view->format = (flags & PyBUF_FORMAT) ? format : NULL;
    view->ndim = 3;
    view->shape = (flags & PyBUF_ND) == PyBUF_ND ? self->shape : NULL;  /* fixed after init, live with the kernel */
    view->strides = (flags & PyBUF_STRIDES) == PyBUF_STRIDES ? self->strides : NULL;
    view->suboffsets = NULL;
    view->internal = NULL;
    return 0;
}

static PyObject *Kernel_get_buffer_index(Kernel *self, void *Py_UNUSED(closure))
{
    return PyLong_FromLong(self->buf);
}

static PyObject *Kernel_get_max_contacts(Kernel *self, void *Py_UNUSED(closure))
{
    return PyLong_FromLong(self->max_contacts);
}

static PyObject *Kernel_get_n_keys(Kernel *self, void *Py_UNUSED(closure))
{
    return PyLong_FromLong(self->n_keys);
}

static PyGetSetDef Kernel_getset[] = {
    {"buffer_index", (getter)Kernel_get_buffer_index, NULL, "the record buffer (0 or 1) the last step wrote", NULL},
    {"max_contacts", (getter)Kernel_get_max_contacts, NULL, "rows of each record buffer", NULL},
    {"n_keys", (getter)Kernel_get_n_keys, NULL,
     "friction-anchor slots: peg vertices, hole vertices, face samples, ring samples, press-fit points",
     NULL},
    {NULL},
};

static PyMethodDef Kernel_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Kernel_step, METH_FASTCALL,
     "step(T_world_peg_part, T_world_hole_part, twist, dt, wrench) -> n: the pair's contacts and forces.\n\n"
     "Adds the pair's wrench on the held part (about its origin, world axes) into `wrench` (float64[6]) and\n"
     "writes n records into the buffer `buffer_index` of numpy.asarray(kernel)."},
    {"hits", (PyCFunction)(void (*)(void))Kernel_hits, METH_FASTCALL,
     "hits(T_world_peg_part, T_world_hole_part) -> PegInHole.hits' tuples (key slot and source index as ints)."},
    {"configure", (PyCFunction)(void (*)(void))Kernel_configure, METH_VARARGS | METH_KEYWORDS,
     "configure(peg_held, stiffness, damping, mu, tangential_stiffness, tangential_damping): the held part's "
     "force law."},
    {"reset", (PyCFunction)Kernel_reset, METH_NOARGS, "Forget the friction anchors."},
    {"anchors", (PyCFunction)Kernel_anchors, METH_NOARGS, "{key slot: (dx, dy, dz)}: the current anchors."},
    {NULL},
};

static PyBufferProcs Kernel_as_buffer = {(getbufferproc)Kernel_getbuffer, NULL};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "skills.contact._peg_hole_kernel.PegHoleKernel",
    .tp_doc = "One PegInHole pair's geometry, force law, friction anchors and contact records (see the module).",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Kernel_init,
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_methods = Kernel_methods,
    .tp_getset = Kernel_getset,
    .tp_as_buffer = &Kernel_as_buffer,
};

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "skills.contact._peg_hole_kernel",
    .m_doc = "The compiled contact step of the analytic PegInHole pair (see skills/contact/compiled.py).",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__peg_hole_kernel(void)
{
    if (PyType_Ready(&KernelType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&kernel_module);
    if (m == NULL)
        return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "PegHoleKernel", (PyObject *)&KernelType) < 0
        || PyModule_AddStringConstant(m, "SOURCE_SHA256", KERNEL_SOURCE_SHA256) < 0
        || PyModule_AddIntConstant(m, "RECORD_FIELDS", REC) < 0
        || PyModule_AddIntConstant(m, "HOLE_FEATURES", N_HOLE_FEATURES) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
