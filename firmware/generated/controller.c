/*
 * controller.c: exported by snake-export 0.1.0; do not edit, re-export.
 * genome sha256 82075f594cd555c05282016897a2eea430632cef2ca2fb1dacaef2d2b67fe558 (key 64, 3 nodes, 36 connections)
 * NEAT config sha256 33eaa873582e29f8c91f135cd4c46736b16b007cb51f5ae85c9194040b3a0e3c
 * task config sha256 b65e5c7c99604a9148135de22b5aa3d2481fee8b1cb781e580d58dff0728cd25
 * tool snake-export 0.1.0
 * command snake-export ../models/nav/best.pkl --fold-when-affine -o generated/controller.c
 *
 * Network: 27 inputs, 2 outputs, 3 nodes, 36 connections.
 * Evaluation is table-driven (one record per node, one source pointer and one weight per
 * connection, in neat-python's order, each node's list padded to a multiple of four with
 * zero weights on a zero source): 8 bytes a connection against about 16 for straight-line
 * Thumb-2 code. The node values live in one static array (snake_v) so the table can
 * address them directly: snake_net_eval is not reentrant.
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


enum {
    SNAKE_ACT_IDENTITY = 0,
    SNAKE_ACT_RELU,
    SNAKE_ACT_COUNT
};

enum {
    SNAKE_AGG_SUM = 0,
    SNAKE_AGG_COUNT
};

typedef struct {
    uint16_t first;  /* index of the node's first connection slot */
    uint16_t count;  /* connections into the node */
    uint16_t quads;  /* slots of the node / 4: its connections and the zero padding after them */
    uint8_t act;
    uint8_t agg;
    float bias;
    float response;
} snake_node_t;

#define SNAKE_NODES 3
#define SNAKE_CONNECTIONS 36
#define SNAKE_SLOTS 40

/* The network's inputs, then each node's value (node n at SNAKE_NET_INPUTS + n). */
static float snake_v[SNAKE_NET_INPUTS + SNAKE_NODES];

/* The source of every padding slot: 0 * 0 adds +0, which leaves a running sum from +0 as
 * it was (it is never -0), so the padding keeps the twin's bits. */
static const float snake_zero = 0.0f;

/* Nodes in evaluation order. */
static const snake_node_t snake_nodes[SNAKE_NODES] = {
    { 0u, 16u, 4u, SNAKE_ACT_IDENTITY, SNAKE_AGG_SUM, 1.55086303f, 1.0f }, /* node 0 */
    { 16u, 1u, 1u, SNAKE_ACT_RELU, SNAKE_AGG_SUM, -0.201262593f, 1.0f }, /* node 13 */
    { 20u, 19u, 5u, SNAKE_ACT_IDENTITY, SNAKE_AGG_SUM, 0.0908489078f, 1.0f }, /* node 1 */
};

static const float *const snake_source[SNAKE_SLOTS] = {
    &snake_v[1], &snake_v[2], &snake_v[4], &snake_v[5], &snake_v[6], &snake_v[10], &snake_v[11], &snake_v[12],
    &snake_v[13], &snake_v[14], &snake_v[15], &snake_v[18], &snake_v[20], &snake_v[21], &snake_v[24], &snake_v[25],
    &snake_v[22], &snake_zero, &snake_zero, &snake_zero, &snake_v[0], &snake_v[2], &snake_v[3], &snake_v[4],
    &snake_v[5], &snake_v[6], &snake_v[9], &snake_v[10], &snake_v[11], &snake_v[12], &snake_v[13], &snake_v[15],
    &snake_v[16], &snake_v[17], &snake_v[19], &snake_v[23], &snake_v[24], &snake_v[26], &snake_v[28], &snake_zero,
};

static const float snake_weight[SNAKE_SLOTS] = {
    0.781055748f, 0.137756586f, 2.2432158f, -0.932708502f, -0.0644452348f, 0.490149707f,
    -0.820418596f, -1.13043439f, 0.113194674f, -0.374395013f, 0.21402365f, -0.366215318f,
    -0.50570488f, 0.135007039f, -0.761518538f, 0.718392789f, 1.33562064f, 0.0f,
    0.0f, 0.0f, 0.43822214f, 1.00144172f, 0.627470076f, 0.0263717268f,
    -0.0231903773f, 2.34226775f, 0.179534018f, 0.19118464f, 0.184921354f, -0.284965873f,
    -0.483990937f, -0.174041301f, -0.0903297067f, -0.627763212f, -1.04540765f, -0.552347898f,
    -1.7850486f, -0.866610825f, -0.986377001f, 0.0f,
};

static const int16_t snake_output_index[SNAKE_NET_OUTPUTS] = { 27, 29 };

static float snake_activate(uint8_t act, float z)
{
    switch (act) {
    case SNAKE_ACT_IDENTITY:
        return z;
    default: /* not reached: the node table holds only the codes above */
    case SNAKE_ACT_RELU:
        return z > 0.0f ? z : 0.0f;
    }
}

/* The network's two loops: snake_dot, the sum of *source * weight over a node's slots from +0 in slot order (neat-python's connection order), four slots a pass; snake_copy_quads, the inputs into the value array four at a time. */
#if defined(__GNUC__) && defined(__ARM_ARCH_7EM__) && defined(__ARM_FP) && (__ARM_FP & 4)
/* Cortex-M4F: VMLA.F32 rounds the product before it adds (it is not fused), so it gives the
 * bits of s = s + x * w; GCC never emits it under -ffp-contract=off. A pass is 12
 * instructions: four source pointers in one LDM, four weights in one VLDM, four VLDR, four
 * VMLA and the loop's two. */
static float snake_dot(const float *const *src, const float *w, uint16_t quads)
{
    float s = 0.0f;
    uint32_t n = quads;
    if (n > 0u) {
        __asm__("1:\n\t"
                "ldmia %[src]!, {r4, r5, r6, r7}\n\t"
                "vldmia %[w]!, {s8-s11}\n\t"
                "vldr s12, [r4]\n\t"
                "vmla.f32 %[s], s12, s8\n\t"
                "vldr s13, [r5]\n\t"
                "vmla.f32 %[s], s13, s9\n\t"
                "vldr s14, [r6]\n\t"
                "vmla.f32 %[s], s14, s10\n\t"
                "vldr s15, [r7]\n\t"
                "vmla.f32 %[s], s15, s11\n\t"
                "subs %[n], %[n], #1\n\t"
                "bne 1b"
                : [s] "+t"(s), [src] "+r"(src), [w] "+r"(w), [n] "+r"(n)
                :
                : "r4", "r5", "r6", "r7", "s8", "s9", "s10", "s11", "s12", "s13", "s14", "s15", "cc", "memory");
    }
    return s;
}

/* quads (> 0) groups of four floats: one LDM and one STM a group (volatile: its only
 * effect is the stores). */
static void snake_copy_quads(float *dst, const float *src, uint32_t quads)
{
    __asm__ __volatile__("1:\n\t"
                         "ldmia %[src]!, {r4, r5, r6, r7}\n\t"
                         "stmia %[dst]!, {r4, r5, r6, r7}\n\t"
                         "subs %[n], %[n], #1\n\t"
                         "bne 1b"
                         : [dst] "+r"(dst), [src] "+r"(src), [n] "+r"(quads)
                         :
                         : "r4", "r5", "r6", "r7", "cc", "memory");
}
#else
static float snake_dot(const float *const *src, const float *w, uint16_t quads)
{
    float s = 0.0f;
    for (; quads > 0u; quads--) {
        s = s + *src[0] * w[0];
        s = s + *src[1] * w[1];
        s = s + *src[2] * w[2];
        s = s + *src[3] * w[3];
        src += 4;
        w += 4;
    }
    return s;
}

static void snake_copy_quads(float *dst, const float *src, uint32_t quads)
{
    for (; quads > 0u; quads--) {
        dst[0] = src[0];
        dst[1] = src[1];
        dst[2] = src[2];
        dst[3] = src[3];
        dst += 4;
        src += 4;
    }
}
#endif

/* The weighted sum of the sum and mean aggregations. */
static float snake_weighted_sum(const snake_node_t *node)
{
    return snake_dot(&snake_source[node->first], &snake_weight[node->first], node->quads);
}

static float snake_aggregate(const snake_node_t *node)
{
    switch (node->agg) {
    default: /* not reached: the node table holds only the codes above */
    case SNAKE_AGG_SUM:
        return snake_weighted_sum(node);
    }
}

void snake_net_eval(const snake_net_in_t in[], float out[])
{
    uint16_t i;
    snake_copy_quads(snake_v, in, SNAKE_NET_INPUTS / 4u);
    snake_v[24] = in[24];
    snake_v[25] = in[25];
    snake_v[26] = in[26];
    for (i = 0u; i < SNAKE_NODES; i++) {
        const snake_node_t *node = &snake_nodes[i];
        float t = node->response * snake_aggregate(node);
        t = node->bias + t;
        snake_v[SNAKE_NET_INPUTS + i] = snake_activate(node->act, t);
    }
    for (i = 0u; i < SNAKE_NET_OUTPUTS; i++) {
        out[i] = snake_output_index[i] >= 0 ? snake_v[snake_output_index[i]] : 0.0f;
    }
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
#define SNAKE_HALF_PI 1.57079637f/* i * delta for joint i (0 = head); the wave runs head to tail. */
static const float snake_joint_phase[SNAKE_JOINTS] = { 0.0f, 0.52359879f, 1.04719758f, 1.57079637f, 2.09439516f, 2.61799383f, 3.14159274f, 3.66519141f };

void snake_ctrl_init(snake_ctrl_t *ctrl)
{
    ctrl->theta = 0.0f;
    ctrl->omega = 0.0f;
    ctrl->phi0 = 0.0f;
}

void snake_ctrl_inputs(const uint16_t ranges_mm[SNAKE_RANGES], const snake_goal_t *goal, snake_net_in_t in[SNAKE_NET_INPUTS])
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
    d = goal->distance_mm < SNAKE_GOAL_RANGE_MM ? goal->distance_mm : (uint16_t)SNAKE_GOAL_RANGE_MM;
    in[SNAKE_SECTORS] = snake_sinf(b);
    in[SNAKE_SECTORS + 1u] = snake_sinf(b + SNAKE_HALF_PI); /* cos */
    in[SNAKE_SECTORS + 2u] = (float)d * SNAKE_GOAL_SCALE;
}

void snake_ctrl_step(snake_ctrl_t *ctrl, const uint16_t ranges_mm[SNAKE_RANGES], int16_t heading,
                     const snake_goal_t *goal, int16_t servo[SNAKE_JOINTS])
{
    snake_net_in_t in[SNAKE_NET_INPUTS];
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
