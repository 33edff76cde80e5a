/*
 * controller.c: exported by snake-export 0.1.0; do not edit, re-export.
 * genome sha256 33e71eaf1bc78253bb87a56d18c7fd5e60a535f432b1356f7e7186972ae61b9e (key 362, 2 nodes, 35 connections)
 * NEAT config sha256 913ba39355bf17556b482d7e0f9410cf240195c261363b271f705b81b0929e9b
 * task config sha256 b65e5c7c99604a9148135de22b5aa3d2481fee8b1cb781e580d58dff0728cd25
 * tool snake-export 0.1.0
 * command snake-export ../models/nav/best.pkl --fold-when-affine -o generated/controller.c
 *
 * Network: 27 inputs, 2 outputs, 2 nodes, 35 connections, folded to y = A x + c.
 * Evaluation is the folded affine form: the genome is affine (identity nodes, sum
 * aggregation), so its nodes compose into one 2 x 27 matrix and an offset, evaluated
 * as running float32 sums from the offset, in input order.
 * Build with -ffp-contract=off: contracting a * b + c into an FMA changes the float32
 * result, and controller_twin.py computes exactly what this does.
 */
#include "controller.h"

typedef union {
    float f;
    uint32_t u;
} snake_f32_bits;

/* 2^k for -126 <= k <= 127, built from the exponent bits. */
static float snake_pow2(int32_t k)
{
    snake_f32_bits b;
    b.u = (uint32_t)(k + 127) << 23;
    return b.f;
}

/* exp(x), NaN passed through: x = k ln2 + r, |r| <= ln2/2, degree-7 Taylor polynomial; 0 below -87, exp(88) above 88. */
static float snake_expf(float x)
{
    float t, kf, r, p;
    int32_t k;
    if (x != x) {
        return x;
    }
    if (x > 88.0f) {
        x = 88.0f;
    }
    if (x < -87.0f) {
        return 0.0f;
    }
    t = x * 1.44269502f;
    k = (int32_t)(t + (t >= 0.0f ? 0.5f : -0.5f));
    kf = (float)k;
    r = x - kf * 0.693145752f;
    r = r - kf * 1.42860677e-06f;
    p = 0.000198412701f;
    p = p * r + 0.00138888892f;
    p = p * r + 0.00833333377f;
    p = p * r + 0.0416666679f;
    p = p * r + 0.166666672f;
    p = p * r + 0.5f;
    p = p * r + 1.0f;
    p = p * r + 1.0f;
    return p * snake_pow2(k);
}

/* tanh(x): odd polynomial below 0.25, 1 - 2 / (exp(2|x|) + 1) up to 9, 1 beyond. */
static float snake_tanhf(float x)
{
    float a = x < 0.0f ? -x : x;
    float y, z, q, e;
    if (a > 9.0f) {
        y = 1.0f;
    } else if (a < 0.25f) {
        z = a * a;
        q = 0.0218694881f;
        q = q * z + -0.0539682545f;
        q = q * z + 0.13333334f;
        q = q * z + -0.333333343f;
        y = a + (a * z) * q;
    } else {
        e = snake_expf(a + a);
        y = 1.0f - 2.0f / (e + 1.0f);
    }
    return x < 0.0f ? -y : y;
}

/* sin(x) for |x| <= 300: x = k pi/2 + r in three exact parts, polynomials on |r| <= pi/4. */
static float snake_sinf(float x)
{
    float t, kf, r, z, p;
    int32_t k;
    if (x != x || x > 300.0f || x < -300.0f) {
        return x - x; /* NaN for NaN and infinities; outside the domain */
    }
    t = x * 0.636619747f;
    k = (int32_t)(t + (t >= 0.0f ? 0.5f : -0.5f));
    kf = (float)k;
    r = x - kf * 1.57080078f;
    r = r - kf * -4.45358455e-06f;
    r = r - kf * -8.70551631e-10f;
    z = r * r;
    if ((k & 1) == 0) {
        p = 2.75573188e-06f;
        p = p * z + -0.000198412701f;
        p = p * z + 0.00833333377f;
        p = p * z + -0.166666672f;
        p = r + (r * z) * p;
    } else {
        p = 2.48015876e-05f;
        p = p * z + -0.00138888892f;
        p = p * z + 0.0416666679f;
        p = p * z + -0.5f;
        p = 1.0f + z * p;
    }
    return (k & 2) == 0 ? p : -p;
}


/* y = A x + c, the network composed in float64 and rounded once to float32; stored input
 * by input (row i: the weights of input i to each output), so one load of an input serves
 * every output. */
static const float snake_a[SNAKE_NET_INPUTS][SNAKE_NET_OUTPUTS] = {
    { 0.0f, 0.308315963f }, /* input 0 */
    { 0.297577739f, 0.0f }, /* input 1 */
    { 0.598819792f, 0.937436402f }, /* input 2 */
    { 0.0f, 0.115774266f }, /* input 3 */
    { 1.82177794f, 0.302131712f }, /* input 4 */
    { -0.459032685f, 0.251858413f }, /* input 5 */
    { -0.353032589f, 1.93681812f }, /* input 6 */
    { 0.0f, 0.0f }, /* input 7 */
    { 0.0f, 0.0f }, /* input 8 */
    { 0.0f, -0.171559542f }, /* input 9 */
    { 0.296463013f, 0.159432262f }, /* input 10 */
    { -0.85355109f, 0.816965163f }, /* input 11 */
    { -1.19986141f, -0.271538049f }, /* input 12 */
    { 0.2416531f, -0.202671885f }, /* input 13 */
    { -0.240377426f, 0.0f }, /* input 14 */
    { -0.00528676575f, -0.427697569f }, /* input 15 */
    { 0.0f, -0.373627633f }, /* input 16 */
    { 0.0f, -0.0915667564f }, /* input 17 */
    { -0.0654298663f, 0.0f }, /* input 18 */
    { 0.0f, -1.08772492f }, /* input 19 */
    { -0.609100282f, 0.0f }, /* input 20 */
    { -0.00307417521f, 0.0f }, /* input 21 */
    { 0.0f, -0.986377001f }, /* input 22 */
    { 0.0f, 0.108237967f }, /* input 23 */
    { -0.292754084f, -1.84513271f }, /* input 24 */
    { 0.810804844f, 0.0f }, /* input 25 */
    { 0.0f, -0.894509614f }, /* input 26 */
};

static const float snake_c[SNAKE_NET_OUTPUTS] = { 1.08832037f, 0.085101068f };

/* Each output is a running float32 sum from its offset, in input order (the twin's order);
 * the outputs' sums advance together, eight inputs a pass, the last 3 written out. */
void snake_net_eval(const float in[], float out[])
{
    float s0 = snake_c[0];
    float s1 = snake_c[1];
    uint16_t i;
    for (i = 0u; i < SNAKE_NET_INPUTS / 8u; i++) {
        const float *a = snake_a[8u * i];
        const float *x = &in[8u * i];
        s0 = s0 + a[0] * x[0];
        s1 = s1 + a[1] * x[0];
        s0 = s0 + a[2] * x[1];
        s1 = s1 + a[3] * x[1];
        s0 = s0 + a[4] * x[2];
        s1 = s1 + a[5] * x[2];
        s0 = s0 + a[6] * x[3];
        s1 = s1 + a[7] * x[3];
        s0 = s0 + a[8] * x[4];
        s1 = s1 + a[9] * x[4];
        s0 = s0 + a[10] * x[5];
        s1 = s1 + a[11] * x[5];
        s0 = s0 + a[12] * x[6];
        s1 = s1 + a[13] * x[6];
        s0 = s0 + a[14] * x[7];
        s1 = s1 + a[15] * x[7];
    }
    s0 = s0 + snake_a[24][0] * in[24];
    s1 = s1 + snake_a[24][1] * in[24];
    s0 = s0 + snake_a[25][0] * in[25];
    s1 = s1 + snake_a[25][1] * in[25];
    s0 = s0 + snake_a[26][0] * in[26];
    s1 = s1 + snake_a[26][1] * in[26];
    out[0] = s0;
    out[1] = s1;
}

/* Gait and deployment contract, from the training config (alpha 0.45, delta 0.523599, phi0 on all; input set nav). */
#define SNAKE_PROXIMITY_RANGE_MM 1500u
#define SNAKE_INPUT_SCALE 0.00066666666f    /* 1 / proximity range, per mm */
#define SNAKE_MAP_A 1.10000002f
#define SNAKE_MAP_B 2.0f
#define SNAKE_MAP_TAU 1.0f
#define SNAKE_HEADING_LSB 9.99999975e-05f
#define SNAKE_HEAD_MAX 3.14159274f    /* rad: 180.0 degrees */
#define SNAKE_HEAD_OVERRIDE 1.0f
#define SNAKE_ALPHA 0.449999988f
#define SNAKE_DT 0.0833333358f
#define SNAKE_TWO_PI 6.28318548f
#define SNAKE_OFFSET_SCALE 0.200000003f
#define SNAKE_SERVO_PER_RAD 10000.0f
#define SNAKE_SERVO_LIMIT 7853
#define SNAKE_PHI0_SLEW 0.300000012f
#define SNAKE_SECTORS 24u
#define SNAKE_RAYS_PER_SECTOR 5
#define SNAKE_GOAL_RANGE_MM 5000u
#define SNAKE_GOAL_SCALE 0.000199999995f    /* 1 / goal range, per mm */
#define SNAKE_YAW_TO_RAYS 0.00190985936f    /* heading counts to used rays */
#define SNAKE_HALF_PI 1.57079637f

/* i * delta for joint i (0 = head); the wave runs head to tail. */
static const float snake_joint_phase[SNAKE_JOINTS] = { 0.0f, 0.52359879f, 1.04719758f, 1.57079637f, 2.09439516f, 2.61799383f, 3.14159274f, 3.66519141f };

void snake_ctrl_init(snake_ctrl_t *ctrl)
{
    ctrl->theta = 0.0f;
    ctrl->omega = 0.0f;
    ctrl->phi0 = 0.0f;
}

void snake_ctrl_inputs(const uint16_t ranges_mm[SNAKE_RANGES], const snake_goal_t *goal, float in[SNAKE_NET_INPUTS])
{
    /* The used rays turned into the body frame: body ray j is head ray j - shift, shift the
     * head's yaw relative to the body in rays; each sector's minimum range as a proximity.
     * Sector k covers body rays k * SNAKE_RAYS_PER_SECTOR - SNAKE_RAYS_PER_SECTOR / 2 on, so
     * the sectors follow each other and one running head-ray index walks them all, wrapping
     * at SNAKE_RANGES: one division for the scan instead of one a ray. */
    float s = (float)goal->head_yaw * SNAKE_YAW_TO_RAYS;
    const int32_t shift = (int32_t)(s + (s >= 0.0f ? 0.5f : -0.5f));
    float b;
    int32_t j, idx = (-(SNAKE_RAYS_PER_SECTOR / 2) - shift) % SNAKE_RANGES;
    uint16_t k, m, d;
    if (idx < 0) {
        idx += SNAKE_RANGES;
    }
    for (k = 0u; k < SNAKE_SECTORS; k++) {
        m = (uint16_t)SNAKE_PROXIMITY_RANGE_MM;
        for (j = 0; j < SNAKE_RAYS_PER_SECTOR; j++) {
            if (ranges_mm[idx] < m) {
                m = ranges_mm[idx];
            }
            if (++idx == SNAKE_RANGES) {
                idx = 0;
            }
        }
        in[k] = 1.0f - (float)m * SNAKE_INPUT_SCALE;
    }
    b = (float)goal->bearing * SNAKE_HEADING_LSB;
    in[SNAKE_SECTORS] = snake_sinf(b);
    in[SNAKE_SECTORS + 1u] = snake_sinf(b + SNAKE_HALF_PI); /* cos */
    d = goal->distance_mm < SNAKE_GOAL_RANGE_MM ? goal->distance_mm : (uint16_t)SNAKE_GOAL_RANGE_MM;
    in[SNAKE_SECTORS + 2u] = (float)d * SNAKE_GOAL_SCALE;
}

void snake_ctrl_step(snake_ctrl_t *ctrl, const uint16_t ranges_mm[SNAKE_RANGES], int16_t heading,
                     const snake_goal_t *goal, int16_t servo[SNAKE_JOINTS])
{
    float in[SNAKE_NET_INPUTS];
    float out[SNAKE_NET_OUTPUTS];
    float omega, phi0, offset, target, q;
    float lo, hi;
    int32_t counts;
    uint16_t i;
    snake_ctrl_inputs(ranges_mm, goal, in);
    snake_net_eval(in, out);
    for (i = 0u; i < SNAKE_NET_OUTPUTS; i++) {
        if (out[i] != out[i]) {
            out[i] = 0.0f; /* a NaN output steers straight at the base speed, never into the servos */
        }
    }
    omega = SNAKE_MAP_A + SNAKE_MAP_B * (1.0f / (1.0f + snake_expf(-(out[0] / SNAKE_MAP_TAU))));
    phi0 = snake_tanhf(out[1] / SNAKE_MAP_TAU);
    (void)heading; /* no head-angle rule in this task */
    lo = ctrl->phi0 - SNAKE_PHI0_SLEW;  /* phi0 changes by at most SNAKE_PHI0_SLEW a step */
    hi = ctrl->phi0 + SNAKE_PHI0_SLEW;
    if (phi0 < lo) {
        phi0 = lo;
    } else if (phi0 > hi) {
        phi0 = hi;
    }
    ctrl->omega = omega;
    ctrl->phi0 = phi0;
    ctrl->theta = ctrl->theta + omega * SNAKE_DT;
    if (ctrl->theta >= SNAKE_TWO_PI) {
        ctrl->theta = ctrl->theta - SNAKE_TWO_PI;
    }
    offset = phi0 * SNAKE_OFFSET_SCALE;
    for (i = 0u; i < SNAKE_JOINTS; i++) {
        target = SNAKE_ALPHA * snake_sinf(ctrl->theta - snake_joint_phase[i]);
        target = target + offset;
        q = target * SNAKE_SERVO_PER_RAD;
        counts = (int32_t)(q + (q >= 0.0f ? 0.5f : -0.5f));
        if (counts > SNAKE_SERVO_LIMIT) {
            counts = SNAKE_SERVO_LIMIT;
        } else if (counts < -SNAKE_SERVO_LIMIT) {
            counts = -SNAKE_SERVO_LIMIT;
        }
        servo[i] = (int16_t)counts;
    }
}
