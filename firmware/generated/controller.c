/*
 * controller.c: exported by snake-export 0.1.0; do not edit, re-export.
 * genome sha256 ec8fc45d7f20e22e2c9148bafa8e4b550e1d2040545f9a89fb46c3c729b50c32 (key 826, 44 nodes, 4799 connections)
 * NEAT config sha256 a4dbc5610274931c7b8bee0c827ecc8401efe361bfdd87336be89a79537d5958
 * task config sha256 4047634e181bbcd987d26c4a9b8f454a2c0cce6e826aeff06ef33999fec17cbb
 * tool snake-export 0.1.0
 * command snake-export ../models/paper/best.pkl --fold-affine -o generated/controller.c
 *
 * Network: 120 inputs, 2 outputs, 44 nodes, 4799 connections, folded to y = A x + c.
 * Evaluation is table-driven (one record per node, one source index and one weight per
 * connection, in neat-python's order): 6 bytes a connection against about 16 for
 * straight-line Thumb-2 code. Build with -ffp-contract=off: contracting a * b + c into an
 * FMA changes the float32 result, and controller_twin.py computes exactly what this does.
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


/* y = A x + c, the network composed in float64 and rounded once to float32. */
static const float snake_a[SNAKE_NET_OUTPUTS][SNAKE_NET_INPUTS] = {
    {
        -617.545166f, -147.717529f, 86.8679657f, 10.1993837f, -187.602615f, -1373.17175f,
        375.751343f, -613.045776f, -589.550964f, 784.747925f, -17.5836964f, -143.550919f,
        445.395782f, -31.0668736f, 542.621765f, 187.096252f, 309.839417f, -153.961945f,
        -891.5354f, 68.4038467f, 97.4803162f, -502.690216f, 743.706726f, -595.733704f,
        218.4711f, 42.3942146f, 201.436966f, 308.971893f, 319.768341f, -94.8644028f,
        -183.702057f, 408.349945f, -645.356445f, -431.28833f, 641.52478f, -472.08075f,
        583.70813f, 7.15841246f, 3.53414726f, -530.000244f, -795.032654f, 263.053131f,
        627.359436f, 300.270691f, 594.174744f, 1204.89661f, 42.1012306f, 612.15387f,
        -315.524658f, 205.591797f, 383.264557f, 49.1096764f, 116.340248f, -145.361969f,
        230.536057f, 473.216644f, -365.553436f, 840.741394f, -190.350082f, 77.9908142f,
        129.852142f, -472.588531f, 135.439972f, 103.876099f, 180.915421f, -151.973053f,
        209.270935f, 775.534851f, 53.9640388f, 755.037537f, -146.560654f, 349.749847f,
        217.824249f, -252.978149f, 341.820953f, -111.663109f, -180.363297f, -56.2481155f,
        -86.3489914f, -624.792236f, 1141.3905f, 918.909363f, 452.405304f, 325.478943f,
        257.155212f, 61.3033638f, -436.561768f, -690.852112f, -130.906204f, -226.070236f,
        -224.785217f, 123.493256f, -931.466492f, 267.934998f, 354.639404f, -680.400085f,
        263.553925f, -21.1315079f, 527.772705f, 58.6198425f, -354.022919f, 260.160706f,
        -85.5786438f, 18.3434753f, -75.9540634f, 943.286865f, 342.033325f, 495.105438f,
        336.132477f, -704.27417f, -381.663635f, 201.984726f, 160.669235f, -327.389526f,
        263.321655f, 466.753754f, 187.881454f, 334.907776f, 147.988556f, -100.719933f,
    },
    {
        607.0354f, -181.773788f, 327.548004f, -619.249939f, -83.4295425f, 1978.41125f,
        -231.944122f, 967.246521f, 951.400818f, 829.743042f, -1228.52942f, 860.280457f,
        638.21405f, 128.32785f, -319.898285f, 44.47369f, 79.3483353f, 1158.37524f,
        1223.93823f, -388.716858f, 249.324158f, 1134.26941f, -297.825897f, -94.0694962f,
        164.030411f, -755.5177f, -211.188843f, -556.232666f, -707.374573f, -468.992767f,
        1932.1261f, 74.0439606f, 631.821228f, -205.817123f, 215.401245f, 519.836731f,
        -506.882996f, 676.512939f, -250.350464f, 98.7974167f, 1149.599f, -341.69339f,
        609.410156f, -377.895416f, -482.525513f, -852.654297f, 105.145317f, -794.547241f,
        41.3338127f, -510.989746f, -815.421082f, -747.8927f, 144.21402f, -694.070251f,
        1217.61829f, -300.108276f, 1042.99854f, -1490.84253f, 737.577698f, -323.665588f,
        228.883713f, 1171.26819f, 351.998871f, -423.320587f, 500.222168f, 241.77417f,
        152.204041f, -233.550323f, 1116.32617f, -692.632812f, -146.978333f, -165.939758f,
        -90.781456f, 742.258606f, -209.897125f, 1147.74585f, 616.76416f, -145.690201f,
        -455.770264f, 452.24054f, -2045.50317f, -501.096771f, -782.85022f, -900.873535f,
        481.138275f, -635.570984f, 233.303802f, 242.033554f, -1094.63403f, -692.572083f,
        611.664551f, 262.612823f, 472.911163f, -134.567444f, -857.028625f, 711.245544f,
        -118.511772f, -723.856995f, -882.874756f, -14.9751673f, 368.7323f, 196.082413f,
        811.245117f, -414.648529f, -807.916748f, -522.658142f, -447.86084f, 392.825348f,
        -330.72345f, 49.0313988f, -168.758835f, -493.318817f, -545.96582f, 552.178162f,
        -986.006958f, -232.88652f, -107.887344f, -443.4133f, 287.65271f, -273.021057f,
    },
};

static const float snake_c[SNAKE_NET_OUTPUTS] = { 49.6643028f, 193.317245f };

void snake_net_eval(const float in[], float out[])
{
    uint16_t i, j;
    for (j = 0u; j < SNAKE_NET_OUTPUTS; j++) {
        float s = snake_c[j];
        for (i = 0u; i < SNAKE_NET_INPUTS; i++) {
            s = s + snake_a[j][i] * in[i];
        }
        out[j] = s;
    }
}

/* Gait and deployment contract, from the training config (alpha 0.6, delta 0.523599, phi0 on all). */
#define SNAKE_MAX_RANGE_MM 5000u
#define SNAKE_INPUT_SCALE 0.000199999995f    /* 1 / max range, per mm */
#define SNAKE_MAP_A 0.5f
#define SNAKE_MAP_B 2.0f
#define SNAKE_MAP_TAU 3.0f
#define SNAKE_HEADING_LSB 9.99999975e-05f
#define SNAKE_HEAD_MAX 0.785398185f    /* rad: 45.0 degrees */
#define SNAKE_HEAD_OVERRIDE 1.0f
#define SNAKE_ALPHA 0.600000024f
#define SNAKE_DT 0.0833333358f
#define SNAKE_TWO_PI 6.28318548f
#define SNAKE_OFFSET_SCALE 0.300000012f
#define SNAKE_SERVO_PER_RAD 10000.0f
#define SNAKE_SERVO_LIMIT 7853

/* i * delta for joint i (0 = head); the wave runs head to tail. */
static const float snake_joint_phase[SNAKE_JOINTS] = { 0.0f, 0.52359879f, 1.04719758f, 1.57079637f, 2.09439516f, 2.61799383f, 3.14159274f, 3.66519141f };

void snake_ctrl_init(snake_ctrl_t *ctrl)
{
    ctrl->theta = 0.0f;
    ctrl->omega = 0.0f;
    ctrl->phi0 = 0.0f;
}

void snake_ctrl_inputs(const uint16_t ranges_mm[SNAKE_RANGES], float in[SNAKE_NET_INPUTS])
{
    uint16_t i;
    for (i = 0u; i < SNAKE_RANGES; i++) {
        uint16_t mm = ranges_mm[i] < SNAKE_MAX_RANGE_MM ? ranges_mm[i] : (uint16_t)SNAKE_MAX_RANGE_MM;
        in[i] = 1.0f - (float)mm * SNAKE_INPUT_SCALE;
    }
}

void snake_ctrl_step(snake_ctrl_t *ctrl, const uint16_t ranges_mm[SNAKE_RANGES], int16_t heading,
                     int16_t servo[SNAKE_JOINTS])
{
    float in[SNAKE_NET_INPUTS];
    float out[SNAKE_NET_OUTPUTS];
    float omega, phi0, h, offset, target, q;
    int32_t counts;
    uint16_t i;
    snake_ctrl_inputs(ranges_mm, in);
    snake_net_eval(in, out);
    for (i = 0u; i < SNAKE_NET_OUTPUTS; i++) {
        if (out[i] != out[i]) {
            out[i] = 0.0f; /* a NaN output steers straight at the base speed, never into the servos */
        }
    }
    omega = SNAKE_MAP_A + SNAKE_MAP_B * (1.0f / (1.0f + snake_expf(-(out[0] / SNAKE_MAP_TAU))));
    phi0 = snake_tanhf(out[1] / SNAKE_MAP_TAU);
    h = (float)heading * SNAKE_HEADING_LSB;
    if (h > SNAKE_HEAD_MAX) {
        phi0 = SNAKE_HEAD_OVERRIDE;
    } else if (h < -SNAKE_HEAD_MAX) {
        phi0 = -SNAKE_HEAD_OVERRIDE;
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
